"""Convergence of the algorithm term: the proof that a method and its screen-bound layer define
the same quantity. Where the depth buffer is an exact shell (no ray passes behind a surface),
SSDO's error against ``indirect1.diffuse.screen.near`` must fall to the reference's own noise
as its sampling is refined. Measured through the product's comparison at the library's own film
and reference spp, on the cache ``make test``'s report has just filled.

Two built-in scenes are such shells. SSDO's error there (64 march steps, no blur) is its own
Monte Carlo noise over a part that does not fall with its samples: corner-bleed (two walls
meeting at a corner) 37.8, 15.1, 6.96 noise floors at 16, 64 and 256 samples, ao-corner (two
perpendicular planes) 39.4, 15.3, 7.47. From 64 to 256 samples the error falls by 2.2x and
2.1x, faster than noise alone (2x), so the part that does not fall is within the floors (0
extrapolated, :func:`tests.helpers.residual_beyond_noise`). With independent samples in the
reference the floors were 5.4x and 5.6x as large and the error at 256 samples was 1.6 floors;
the multijitter reference shows that error to be SSDO's own noise. The other scenes do not converge,
for named reasons: cornell and far-wall have boxes that rays pass behind (the thickness
model), mirror-floor's stride-1 mirror SSR keeps 61 % of its squared error in the 8 % of
pixels whose senders are hidden or off-screen, and the rest at pixel-sampled sender radiance.
"""
from __future__ import annotations

import pytest

from reports.compare import compare
from tests.helpers import residual_beyond_noise

FINE = {"steps": 64, "blur": 0}


def _algorithm(scene: str, samples: int) -> dict:
    c = compare(scene, "ssdo", settings={**FINE, "samples": samples}, repeats=1,
                warmup=0, budget_footprint=False, metric_names=("rmse",), null_outputs=False)
    return c.record["budget"]["terms"][-1]


@pytest.mark.parametrize("scene", ["corner-bleed", "ao-corner"])
def test_ssdo_algorithm_term_converges_to_the_noise_floor(scene):
    coarse, some, fine = (_algorithm(scene, n) for n in (16, 64, 256))
    floor = fine["noise_floor"]
    assert coarse["noise_floor"] == some["noise_floor"] == floor > 0  # one reference
    # The error falls as SSDO's own noise does (a quarter of the squared error for 4x the
    # samples), and what would be left with unlimited samples is within 2 noise floors of the
    # screen-bound layer; the coarse method is far from it, so the bound is earned by the
    # refinement, not by a noisy reference.
    assert coarse["rmse"] > some["rmse"] > fine["rmse"]
    assert some["rmse"] / fine["rmse"] > 1.8, (some, fine)
    assert residual_beyond_noise(some["rmse"], 64, fine["rmse"], 256) <= 2.0 * floor, (some, fine)
    assert coarse["rmse"] > 4.0 * floor, coarse
