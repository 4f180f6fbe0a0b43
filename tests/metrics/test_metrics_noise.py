"""Noise floor formulas, their Monte Carlo counterparts and the convergence check (synthetic noise)."""

import math

import numpy as np
import pytest
from skimage.metrics import structural_similarity

import metrics
from metrics import MetricInputError


def test_mean_and_variance_of_mean_by_hand():
    passes = np.array([np.full((2, 2), 1.0), np.full((2, 2), 3.0)])
    mean, var = metrics.mean_and_variance_of_mean(passes)
    # Mean 2; sample variance (ddof=1) of {1, 3} is 2; divided by K = 2 passes gives 1.
    np.testing.assert_array_equal(mean, 2.0)
    np.testing.assert_array_equal(var, 1.0)
    with pytest.raises(MetricInputError, match="K >= 2"):
        metrics.mean_and_variance_of_mean(passes[:1])


def test_closed_forms_by_hand():
    ref = np.array([[0.0, 1.0]])
    var = np.array([[0.01, 0.04]])
    assert metrics.noise_floor("mse", ref, var) == pytest.approx(0.025, rel=1e-15)
    assert metrics.noise_floor("rmse", ref, var) == pytest.approx(math.sqrt(0.025), rel=1e-15)
    assert metrics.noise_floor("relmse", ref, var) == pytest.approx((0.01 / 0.01 + 0.04 / 1.01) / 2, rel=1e-14)
    assert metrics.noise_floor("relmse", ref, var, eps=1.0) == pytest.approx((0.01 / 1 + 0.04 / 2) / 2, rel=1e-14)
    assert metrics.noise_floor("psnr", ref, var) == pytest.approx(10 * math.log10(1.0 / 0.025), rel=1e-14)
    assert metrics.noise_floor("psnr", ref, var, peak=2.0) == pytest.approx(10 * math.log10(4.0 / 0.025), rel=1e-14)
    # Std of a mean of two independent values: sqrt(0.01 + 0.04) / 2; over mean(ref) = 0.5 for the ratio.
    assert metrics.noise_floor("mean_difference", ref, var) == pytest.approx(math.sqrt(0.05) / 2, rel=1e-14)
    assert metrics.noise_floor("mean_bias", ref, var) == pytest.approx(math.sqrt(0.05) / 2 / 0.5, rel=1e-14)
    # A second, independent noisy image adds its variance.
    assert metrics.noise_floor("mse", ref, var, test_variance=var) == pytest.approx(0.05, rel=1e-15)
    mask = np.array([[False, True]])
    assert metrics.noise_floor("mse", ref, var, mask=mask) == pytest.approx(0.04, rel=1e-15)


def test_floor_predicts_error_of_a_simulated_reference_against_the_truth(rng):
    # numpy draws the "Monte Carlo" passes; the floor only sees their mean and variance.
    truth = rng.uniform(0.2, 2.0, size=(48, 48, 3))
    # Per-pass noise of 5-30 % of the value; the mean of 8 passes has at most ~11 %, where the
    # relMSE floor's second-order bias (~6 var / r**2) stays below 7 % (1.5-3 % for most).
    sigma = rng.uniform(0.05, 0.3, size=truth.shape) * truth
    passes = truth + sigma * rng.standard_normal((8,) + truth.shape)
    mean, var = metrics.mean_and_variance_of_mean(passes)
    # Realised ratios scatter within ~6 % over seeds (plus the relMSE bias); 15 % still catches a factor 2 or K.
    assert metrics.mse(mean, truth) == pytest.approx(metrics.noise_floor("mse", mean, var), rel=0.15)
    assert metrics.relmse(mean, truth) == pytest.approx(metrics.noise_floor("relmse", mean, var), rel=0.15)
    assert metrics.psnr(mean, truth) == pytest.approx(metrics.noise_floor("psnr", mean, var), abs=0.7)  # 15 % in MSE ~ 0.6 dB


def test_monte_carlo_floor_is_deterministic_and_matches_direct_draws(rng, monkeypatch):
    from metrics import noise

    ref = rng.uniform(0.0, 1.0, size=(32, 32, 3))
    var = np.full(ref.shape, 0.02 ** 2)
    a = metrics.noise_floor("ssim", ref, var, data_range=1.0)
    monkeypatch.setattr(noise, "_floor_memo", {})  # computed again, not the kept value
    assert a == metrics.noise_floor("ssim", ref, var, data_range=1.0)
    assert a != metrics.noise_floor("ssim", ref, var, data_range=1.0, seed=1)
    # Independent estimate: SSIM from scikit-image over other draws, averaged.
    other = np.random.default_rng(99)
    direct = np.mean([structural_similarity(ref, ref + 0.02 * other.standard_normal(ref.shape),
                                            data_range=1.0, channel_axis=-1) for _ in range(8)])
    assert 1 - a == pytest.approx(1 - direct, rel=0.05)  # 4 vs 8 draws over 3072 values: ~1 % scatter
    flip_floor = metrics.noise_floor("flip_hdr", ref, var)
    assert 0 < flip_floor < 0.2  # a 2 % noise on [0, 1] radiance is small but visible to FLIP


def test_monte_carlo_agrees_with_the_closed_form(rng):
    ref = rng.uniform(0.0, 1.0, size=(32, 32, 3))
    var = rng.uniform(0.0, 1e-3, size=ref.shape)
    mc = metrics.monte_carlo_floor("mse", ref, var, draws=8)
    # 8 draws x 3072 values of chi-square(1)-like terms: relative scatter ~1 %, so 5 % is loose yet exact enough.
    assert mc == pytest.approx(metrics.noise_floor("mse", ref, var), rel=0.05)


def test_zero_variance_gives_the_perfect_value(rng):
    ref = rng.uniform(0.0, 1.0, size=(16, 16, 3))
    zero = np.zeros_like(ref)
    assert metrics.noise_floor("rmse", ref, zero) == 0.0
    assert metrics.noise_floor("psnr", ref, zero) == math.inf
    assert metrics.noise_floor("ssim", ref, zero) == pytest.approx(1.0, abs=1e-12)  # rounding only
    assert metrics.noise_floor("flip_hdr", ref, zero) == 0.0
    assert metrics.noise_floor("flip_ldr", ref, zero) == 0.0


def test_perturbation_respects_the_flip_domain(rng):
    # Dark pixels with large variance would go negative; the floor clips instead of failing.
    ref = np.full((16, 16, 3), 0.01)
    var = np.full(ref.shape, 0.1)
    assert metrics.noise_floor("flip_hdr", ref, var) > 0
    assert metrics.noise_floor("flip_ldr", ref, var) > 0


def test_unknown_metric_and_bad_draws():
    ref = np.ones((8, 8))
    with pytest.raises(MetricInputError, match=r"unknown metric 'psnrr'"):
        metrics.noise_floor("psnrr", ref, ref)
    with pytest.raises(MetricInputError, match=r"draws = 0"):
        metrics.noise_floor("ssim", np.eye(8), np.zeros((8, 8)), draws=0)


def test_require_converged_lower_is_better():
    metrics.require_converged(0.004, 0.01, margin=2.0, metric="rmse")  # 0.008 <= 0.01
    with pytest.raises(MetricInputError, match=r"reference too noisy for rmse threshold 0.01: noise floor 0.006"):
        metrics.require_converged(0.006, 0.01, margin=2.0, metric="rmse")
    metrics.require_converged(0.006, 0.01, margin=1.0, metric="rmse")
    with pytest.raises(MetricInputError, match="reference too noisy"):
        metrics.require_converged(0.02, 0.01, margin=1.0, metric="flip_hdr")


def test_require_converged_higher_is_better_and_signed():
    # PSNR: margin 2 on the MSE is 10 log10(2) = 3.01 dB.
    metrics.require_converged(40.0, 36.0, metric="psnr")
    with pytest.raises(MetricInputError, match="reference too noisy for psnr"):
        metrics.require_converged(40.0, 38.0, metric="psnr")
    # SSIM: margin on 1 - SSIM.
    metrics.require_converged(0.99, 0.95, metric="ssim")
    with pytest.raises(MetricInputError, match="reference too noisy for ssim"):
        metrics.require_converged(0.99, 0.985, metric="ssim")
    # Signed: margin on |value|.
    metrics.require_converged(0.01, -0.05, metric="mean_bias")
    with pytest.raises(MetricInputError, match="reference too noisy for mean_bias"):
        metrics.require_converged(0.03, 0.05, metric="mean_bias")


def test_error_form_of_extreme_psnr_is_inf_not_an_exception():
    assert metrics.error_form("psnr", -4000.0) == math.inf
    assert metrics.error_form("psnr", math.inf) == 0.0


@pytest.mark.parametrize("name", sorted(metrics.METRICS))
def test_the_error_forms_words_say_what_it_computes(name):
    # a report prints them beside a regression's numbers (reports/views.py)
    from metrics.registry import error_form_words

    words = error_form_words(name)
    formula = {"1 - ssim": lambda v: 1 - v, "10^(-psnr/10)": lambda v: 10 ** (-v / 10),
               f"|{name}|": abs, name: lambda v: v}[words]
    for v in (-0.3, 0.3, 2.5):
        assert metrics.error_form(name, v) == pytest.approx(formula(v)), (name, words, v)


def test_require_converged_refuses_what_it_cannot_judge():
    with pytest.raises(MetricInputError, match="no noise floor"):
        metrics.require_converged(None, 0.01)
    with pytest.raises(MetricInputError, match="margin = 0.5"):
        metrics.require_converged(0.001, 0.01, margin=0.5)
    with pytest.raises(MetricInputError, match="unknown metric"):
        metrics.require_converged(0.001, 0.01, metric="nope")


def test_a_kept_monte_carlo_floor_is_the_computed_one_and_any_input_change_recomputes(rng,
                                                                                    monkeypatch):
    from metrics import noise

    monkeypatch.setattr(noise, "_floor_memo", {})
    ref = rng.uniform(0.1, 1.0, (24, 32, 3))
    var = rng.uniform(0.0, 1e-3, ref.shape)
    calls = []
    ssim = noise.get_metric("ssim")

    def counted(*a, **k):
        calls.append(1)
        return ssim(*a, **k)

    monkeypatch.setitem(metrics.METRICS, "ssim", counted)
    first = noise.monte_carlo_floor("ssim", ref, var, draws=3)
    assert len(calls) == 3
    assert noise.monte_carlo_floor("ssim", ref.copy(), var.copy(), draws=3) == first  # same bits
    assert len(calls) == 3  # kept: no draw ran
    # Each input of the floor is in its key: a pixel of the variance, of the reference, the
    # mask, the draws, the seed and a parameter each compute it anew, to the value a fresh
    # memo gives.
    var2 = var.copy()
    var2[3, 4, 1] *= 2.0
    ref2 = ref.copy()
    ref2[0, 0, 0] += 1e-9
    mask = np.ones(ref.shape[:2], bool)
    mask[10:14] = False  # inside: SSIM leaves out a border of half its window anyway
    changed = [dict(reference_variance=var2), dict(reference_mean=ref2), dict(mask=mask),
               dict(draws=4), dict(seed=7), dict(data_range=2.0)]
    for change in changed:
        # the unchanged floor is kept before each change, so only a key that misses the
        # changed input could serve it
        monkeypatch.setattr(noise, "_floor_memo", {})
        assert noise.monte_carlo_floor("ssim", ref, var, draws=3) == first
        args = {"reference_mean": ref, "reference_variance": var, "draws": 3, **change}
        before = len(calls)
        kept = noise.monte_carlo_floor("ssim", **args)
        assert len(calls) > before, change
        assert kept != first, change
        monkeypatch.setattr(noise, "_floor_memo", {})
        assert noise.monte_carlo_floor("ssim", **args) == kept, change
    # another metric function under the same name is not served the first one's floor
    monkeypatch.setattr(noise, "_floor_memo", {})
    noise.monte_carlo_floor("ssim", ref, var, draws=3)
    monkeypatch.setitem(metrics.METRICS, "ssim", lambda *a, **k: 0.25)
    assert noise.monte_carlo_floor("ssim", ref, var, draws=3) == 0.25
