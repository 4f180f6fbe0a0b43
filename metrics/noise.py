"""Noise floor: the error a reference's own Monte Carlo noise alone would give.

A path-traced reference ``r = truth + n`` carries noise ``n`` of per-pixel,
per-channel variance ``v`` (the variance *of the mean* the reference stores,
not the per-sample variance). If a test image were exactly the truth, a metric
would still report ``metric(r, truth) != 0``; that expected value is the noise
floor. A threshold below it can never be met honestly, so
:func:`require_converged` refuses to judge one.
"""

from __future__ import annotations

import hashlib
import threading

import numpy as np

from .errors import MetricInputError
from .reduce import stable_mean, stable_sum
from .image import RELMSE_EPSILON
from .registry import SIGNED_METRICS, error_form, get_metric
from .validate import as_image, as_mask, as_variance, masked, require_positive_finite

#: Monte Carlo draws for metrics without a closed-form floor (SSIM, FLIP).
DEFAULT_DRAWS = 4
#: Seed of those draws, so a floor is the same number on every run.
DEFAULT_SEED = 0
#: How many times the floor a threshold must exceed, in the metric's error form.
DEFAULT_MARGIN = 2.0

#: Metrics with a closed-form floor; the rest are estimated by Monte Carlo.
ANALYTIC_FLOORS = frozenset({"mse", "rmse", "relmse", "psnr", "mean_bias", "mean_difference"})

#: Value ranges the Monte Carlo perturbation is clipped to, where a metric needs one.
_DOMAINS = {"flip_hdr": (0.0, np.inf), "flip_ldr": (0.0, 1.0)}

#: Monte Carlo floors kept by their inputs' content (a floor never depends on the test image):
#: a report judges several methods against the same reference layer (ssr-linear and ssr-hiz,
#: ssao and gtao), 30 of its 80 SSIM floors. Floats only, so the bound is on entries.
FLOOR_MEMO_SIZE = 256
_floor_memo: dict[bytes, tuple] = {}  # key -> (metric function, floor)
_floor_lock = threading.Lock()  # reports evaluate comparisons on threads


def mean_and_variance_of_mean(passes) -> tuple[np.ndarray, np.ndarray]:
    """Combine K independent renders into a mean and the variance *of that mean*.

    Parameters
    ----------
    passes : array_like, shape (K, H, W[, C])
        K >= 2 independent estimates of the same image (different seeds).

    Returns
    -------
    mean : ndarray
        Per-pixel mean over the passes.
    variance_of_mean : ndarray
        Unbiased sample variance across passes (``ddof=1``) divided by K.
    """
    p = np.asarray(passes, dtype=np.float64)
    if p.ndim not in (3, 4) or p.shape[0] < 2:
        raise MetricInputError(
            f"passes shape {p.shape}; need (K, H, W) or (K, H, W, C) with K >= 2 independent renders")
    if not np.isfinite(p).all():
        raise MetricInputError(
            f"passes contain {int(np.count_nonzero(~np.isfinite(p)))} non-finite values; "
            "metrics refuse non-finite input")
    k = p.shape[0]
    return p.mean(axis=0), p.var(axis=0, ddof=1) / k


def _inputs(reference_mean, reference_variance, test_variance, mask):
    ref = as_image(reference_mean, "reference mean")
    var = as_variance(reference_variance, ref.shape, "reference variance")
    if test_variance is not None:
        # An independent noisy test (e.g. a second reference) adds its own variance.
        var = var + as_variance(test_variance, ref.shape, "test variance")
    return ref, var, as_mask(mask, ref.shape)


def _analytic(name, ref, var, m, params):
    v = masked(var, m)
    mse_floor = stable_mean(v)
    if name == "mse":
        return mse_floor
    if name == "rmse":
        # sqrt(E[MSE]) exactly; by Jensen E[RMSE] is slightly below it.
        return float(np.sqrt(mse_floor))
    if name == "relmse":
        eps = require_positive_finite(params.get("eps", RELMSE_EPSILON), "relMSE eps")
        # The metric divides by the *noisy* reference mean, so the floor does too.
        return stable_mean(v / np.square(np.hypot(masked(ref, m), np.sqrt(eps))))
    if name == "psnr":
        peak = params.get("peak")
        peak = float(masked(ref, m).max()) if peak is None else peak
        peak = require_positive_finite(peak, "PSNR peak")
        if mse_floor == 0.0:
            return float("inf")
        return float(20.0 * np.log10(peak) - 10.0 * np.log10(mse_floor))
    # Signed metrics: E[value] is 0, so the floor is its standard deviation, that of a sum over
    # pixels and channels. A pixel's channels come from the same paths (an AO reference's are
    # equal) and only their variances are stored, so a pixel's channel sum is given its largest
    # standard deviation, the sum of theirs (reached when they are fully correlated): an upper
    # bound, where summing the variances as if the channels were independent was sqrt(3) too
    # low (path-traced channels correlate at 0.92-0.96, tests/metrics/test_noise_channels.py).
    per_pixel = np.sqrt(v).sum(axis=1)
    std_mean = float(np.sqrt(stable_sum(np.square(per_pixel)))) / v.size
    if name == "mean_difference":
        return std_mean
    mean_r = stable_mean(masked(ref, m))
    if mean_r <= 0:
        raise MetricInputError(f"reference mean is {mean_r:g}; mean_bias needs a reference mean > 0")
    return std_mean / mean_r


def monte_carlo_floor(name, reference_mean, reference_variance, *, mask=None, test_variance=None,
                      draws=DEFAULT_DRAWS, seed=DEFAULT_SEED, **params) -> float:
    """Estimate a metric's noise floor by simulating the reference noise.

    Draws ``noisy = reference + N(0, variance)`` (clipped to the metric's
    domain: >= 0 for HDR-FLIP, [0, 1] for LDR-FLIP) with a
    ``numpy.random.default_rng(seed)`` generator and returns the mean of
    ``metric(reference, noisy)`` over `draws` draws. The difference of the two
    images has the same distribution as that between the reference and the
    truth; only the roles of the arguments swap. Deterministic for a fixed seed.
    """
    fn = get_metric(name)
    ref, var, m = _inputs(reference_mean, reference_variance, test_variance, mask)
    if not isinstance(draws, (int, np.integer)) or draws < 1:
        raise MetricInputError(f"noise floor draws = {draws!r}; it must be an integer >= 1")
    key = _floor_key(fn, name, ref, var, m, int(draws), seed, params)
    with _floor_lock:
        kept = _floor_memo.get(key) if key is not None else None
    if kept is not None and kept[0] is fn:  # the same function, not one given its id later
        return kept[1]
    rng = np.random.default_rng(seed)
    low, high = _DOMAINS.get(name, (-np.inf, np.inf))
    std = np.sqrt(var)
    values = []
    for _ in range(int(draws)):
        noisy = np.clip(ref + std * rng.standard_normal(ref.shape), low, high)
        values.append(fn(ref, noisy, mask=m, **params))
    floor = stable_mean(values)
    if key is not None:
        with _floor_lock:
            if key not in _floor_memo and len(_floor_memo) >= FLOOR_MEMO_SIZE:
                del _floor_memo[next(iter(_floor_memo))]  # the oldest
            _floor_memo[key] = (fn, floor)
    return floor


def _floor_key(fn, name, ref, var, m, draws, seed, params) -> bytes | None:
    """Everything a Monte Carlo floor is computed from, digested (the metric function itself
    too: a test may install another under the name); None (not kept) when a parameter is not a
    plain number, string or bool."""
    if not all(isinstance(v, (bool, int, float, str, np.integer, np.floating)) or v is None
               for v in params.values()) or not isinstance(seed, (int, np.integer)):
        return None
    h = hashlib.blake2b(repr((name, id(fn), getattr(fn, "__qualname__", ""), draws, int(seed),
                              sorted(params.items()))).encode())
    for a in (ref, var, m):
        if a is not None:
            a = np.ascontiguousarray(a)
            h.update(repr((a.dtype.str, a.shape)).encode())
            h.update(a.data)
        else:
            h.update(b"-")
    return h.digest()


def noise_floor(name, reference_mean, reference_variance, *, mask=None, test_variance=None,
                draws=DEFAULT_DRAWS, seed=DEFAULT_SEED, **params) -> float:
    """Expected value of metric `name` when the test equals the truth.

    Parameters
    ----------
    name : str
        A metric in :data:`metrics.METRICS`.
    reference_mean : array_like
        The reference image (mean of its Monte Carlo samples).
    reference_variance : array_like
        Variance of that mean, per pixel and channel, same shape.
    mask : (H, W) bool array, optional
    test_variance : array_like, optional
        Variance of an independent noisy test image (e.g. a second
        reference); the two noises add, since variances of independent
        estimates add.
    draws, seed : int
        Monte Carlo settings for metrics without a closed form.
    **params
        The metric's own options (``eps``, ``peak``, ``data_range``, ``ppd``,
        ...); pass the same values the metric uses.

    Returns
    -------
    float
        Closed forms, with ``v`` the summed variance and means over selected
        pixels and channels: MSE ``mean(v)`` (exact); RMSE ``sqrt(mean(v))``
        (= sqrt(E[MSE]); E[RMSE] is slightly lower by Jensen); relMSE
        ``mean(v / (r**2 + eps))`` with the reference mean ``r`` in the
        denominator as in the metric (exact to first order in r's relative
        noise; to second order it is low by about ``6 v / r**2`` relative: the
        metric's expectation is s^2 (1 + 9 s^2) for a relative noise s, the
        floor's s^2 (1 + 3 s^2); 1.5, 6 and 13.5 % at 5, 10 and 15 % relative
        noise, where a review measured 1.9, 6.8 and 16 %); PSNR
        ``10 log10(peak**2 / mean(v))``; mean_difference and mean_bias: one
        standard deviation of the value (its expectation is 0) at most,
        ``sqrt(sum_p (sum_c sqrt(v_pc))**2) / n`` and that over ``mean(r)``: a
        pixel's channels share their paths, so their noise is taken as fully
        correlated (exact then; an upper bound otherwise). SSIM and FLIP:
        :func:`monte_carlo_floor`.
    """
    get_metric(name)
    if name in ANALYTIC_FLOORS:
        ref, var, m = _inputs(reference_mean, reference_variance, test_variance, mask)
        return _analytic(name, ref, var, m, params)
    return monte_carlo_floor(name, reference_mean, reference_variance, mask=mask,
                             test_variance=test_variance, draws=draws, seed=seed, **params)


def require_converged(floor, threshold, *, margin=DEFAULT_MARGIN, metric="rmse") -> None:
    """Refuse to judge `threshold` when the reference's noise floor is too close to it.

    The test is made on the metric's error form (see
    :func:`metrics.registry.error_form`: identity for RMSE/relMSE/FLIP,
    ``|x|`` for signed metrics, ``1 - SSIM``, MSE-proportional for PSNR), and
    fails when ``error(floor) * margin > error(threshold)``: for RMSE, a floor
    of 0.006 with margin 2 cannot judge a threshold of 0.01.

    Raises
    ------
    MetricInputError
        When the reference is too noisy, or `floor` is None (no variance
        layer, so nobody can tell), or `margin` is not >= 1.
    """
    get_metric(metric)
    if floor is None:
        raise MetricInputError(
            f"{metric} has no noise floor (reference without variance); "
            "a threshold cannot be checked against the reference's noise")
    mg = require_positive_finite(margin, "convergence margin")
    if mg < 1:
        raise MetricInputError(f"convergence margin = {margin!r}; it must be >= 1")
    f_err, t_err = error_form(metric, floor), error_form(metric, threshold)
    if f_err * mg > t_err:
        kind = "|value|" if metric in SIGNED_METRICS else "error"
        raise MetricInputError(
            f"reference too noisy for {metric} threshold {threshold:g}: noise floor {floor:g} "
            f"with margin {mg:g} exceeds it ({kind} {f_err:.4g} x {mg:g} > {t_err:.4g}); "
            "render the reference with more samples or loosen the threshold")
