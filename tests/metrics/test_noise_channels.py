"""The mean metrics' floor against the spread of real reference means.

mean_bias and mean_difference average over pixels and channels. A pixel's R, G and B come from
the same paths, so their noise is correlated (0.92-0.96 on path-traced indirect light; an AO
reference's channels are equal), and a floor that summed the channels' variances as if they
were independent was sqrt(3) too low: a perfect output then failed a bound at 2 floors about a
quarter of the time. The floor now gives a pixel's channel sum the largest standard deviation
its channels' allow, the sum of theirs (exact when fully correlated)."""
from __future__ import annotations

import numpy as np

import scenes
from groundtruth import render as gr
from metrics import noise_floor
from metrics.reduce import stable_mean

SEEDS = 80  # a standard deviation from 80 draws is within ~8 % (one sigma) of the true one


def test_the_mean_floor_is_the_spread_of_real_reference_means():
    """cornell's indirect1.diffuse at 24x24, 8 passes of 8 samples, 80 seeds: the spread of the
    image mean over the seeds against the floor each render states (their mean). Measured
    1.08 (1.04 over 120 seeds; ao-corner's AO 0.97); the independent-channels floor gave
    1.79 (1.72; 1.67). Bound: 0.8-1.25, the spread's own sampling error (8 %) three times
    over; the floor's own estimate is low by a few per cent too (the square root of an
    8-pass variance)."""
    ld = scenes.load("cornell", resolution=(24, 24))
    means, floors = [], []
    for seed in range(SEEDS):
        r = gr.render(ld, gr.settings(ld, "indirect1", spp=64, seed=seed))
        m, v = r.means["indirect1.diffuse"], r.variances["indirect1.diffuse"]
        means.append(stable_mean(m))
        floors.append(noise_floor("mean_difference", m, v))
    ratio = float(np.std(means, ddof=1) / np.mean(floors))
    assert 0.8 <= ratio <= 1.25, ratio


def test_fully_correlated_channels_reach_the_floor_and_independent_ones_stay_under_it(rng):
    """Synthetic references with known noise: channels that share one draw per pixel (a
    path's) have exactly the floor's spread; independent channels have sqrt(sum v) over
    sqrt(sum_p (sum_c sigma)^2) of it (1/sqrt(3) where a pixel's channels are equally noisy).
    4000 draws: a spread's sampling error is 1.1 % (one sigma); the bound is 5 %."""
    truth = rng.uniform(0.2, 2.0, size=(16, 16, 3))
    sigma = rng.uniform(0.05, 0.3, size=truth.shape) * truth
    var = np.square(sigma)
    shared = rng.standard_normal((4000, 16, 16, 1))
    apart = rng.standard_normal((4000, 16, 16, 3))
    floor = noise_floor("mean_difference", truth, var)
    independent = np.sqrt(var.sum()) / np.sqrt(np.square(sigma.sum(axis=2)).sum())
    assert independent < 0.7  # well apart from 1: the test tells the two floors apart
    for draws, want in ((shared, 1.0), (apart, independent)):
        spread = np.std((sigma * draws).mean(axis=(1, 2, 3)), ddof=1)
        assert abs(spread / floor - want) <= 0.05 * want, (spread / floor, want)
