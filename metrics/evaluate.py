"""One call that computes a list of metrics, each with its noise floor."""

from __future__ import annotations

import inspect
from collections.abc import Iterable, Mapping

import numpy as np

from .errors import MetricInputError
from .image import SSIM_GAUSSIAN_WIN_SIZE, SSIM_WIN_SIZE, default_data_range, default_peak
from .noise import ANALYTIC_FLOORS, DEFAULT_DRAWS, DEFAULT_SEED, noise_floor
from .registry import DEFAULT_METRICS, LOWER_IS_BETTER, METRICS, SIGNED_METRICS, check_metric_names
from .result import MetricResult
from .validate import as_mask, as_pair, as_variance, mask_pixels


def defined_metrics(names, reference: np.ndarray, *, not_judged: str | None = None
                    ) -> tuple[tuple, dict]:
    """(the metrics defined for this reference, {metric: why not} for the others).

    A film of 1x64 pixels has no 7x7 SSIM window, and an all-black reference has no SSIM data
    range, no PSNR peak (at the default, its maximum) and no mean to divide by: those metrics
    are undefined there, not the comparison.
    A comparison that is not judged (:func:`not_judged`) has no metric at all."""
    if not_judged:
        return (), {name: f"not judged: {not_judged}" for name in names}
    h, w = reference.shape[:2]
    undefined = {}
    for name in names:
        if name == "ssim" and min(h, w) < SSIM_WIN_SIZE:
            undefined[name] = f"needs at least {SSIM_WIN_SIZE}x{SSIM_WIN_SIZE} pixels; got {w}x{h}"
        elif name == "ssim" and not float(reference.max()) > float(reference.min()):
            undefined[name] = "the reference is constant (no data range)"
        elif name == "psnr" and not float(reference.max()) > 0:
            undefined[name] = "the reference is black: its default peak (the maximum) is 0"
        elif name == "mean_bias" and not float(np.mean(reference, dtype=np.float64)) > 0:
            undefined[name] = "the mean of what it is measured against is 0 (mean bias is a ratio of means): no light"
    return tuple(n for n in names if n not in undefined), undefined


def metric_defaults(name: str) -> dict:
    """The keyword options of metric `name` with their defaults (``mask`` excluded)."""
    sig = inspect.signature(METRICS[name])
    return {p.name: p.default for p in sig.parameters.values()
            if p.kind is p.KEYWORD_ONLY and p.name != "mask"}


def _resolved_params(name, ref, mask, options: Mapping) -> dict:
    params = metric_defaults(name)
    unknown = set(options) - set(params)
    if unknown:
        raise MetricInputError(
            f"unknown option(s) {sorted(unknown)} for metric {name!r}; it takes {sorted(params)}")
    params.update(options)
    # Data-derived defaults are fixed here so the metric and its floor use the same value
    # and the report records the number actually used.
    if name == "psnr" and params["peak"] is None:
        params["peak"] = default_peak(ref, mask=mask)
    if name == "ssim" and params["data_range"] is None:
        params["data_range"] = default_data_range(ref)
    if name == "ssim" and params["win_size"] is None:
        params["win_size"] = SSIM_GAUSSIAN_WIN_SIZE if params["gaussian_weights"] else SSIM_WIN_SIZE
    return params


def evaluate(reference_mean, reference_variance, test, *, metrics: Iterable[str] = DEFAULT_METRICS,
             mask=None, options: Mapping[str, Mapping] | None = None, draws: int = DEFAULT_DRAWS,
             seed: int = DEFAULT_SEED) -> list[MetricResult]:
    """Compute each metric in `metrics` with its noise floor.

    Parameters
    ----------
    reference_mean : array_like
        The reference (mean of its samples), (H, W), (H, W, 1) or (H, W, 3).
    reference_variance : array_like or None
        Variance of the reference mean per pixel and channel; None gives
        results without a noise floor.
    test : array_like
        The image under test, same shape.
    metrics : iterable of str
        Registry names; all are checked before anything is computed.
    mask : (H, W) bool array, optional
    options : dict of dict, optional
        Per-metric options, e.g. ``{"relmse": {"eps": 1e-3}, "flip_hdr": {"ppd": 40}}``.
    draws, seed : int
        Monte Carlo settings for the SSIM / FLIP floors.

    Returns
    -------
    list of MetricResult
        In the order of `metrics`.
    """
    names = check_metric_names(metrics)
    options = dict(options or {})
    check_metric_names(options.keys())
    ref, tst = as_pair(reference_mean, test)
    m = as_mask(mask, ref.shape)
    var = None if reference_variance is None else as_variance(reference_variance, ref.shape)
    # Resolve every metric's options first, so a typo fails before any slow metric runs.
    resolved = [(name, _resolved_params(name, ref, m, options.get(name, {}))) for name in names]
    results = []
    for name, params in resolved:
        value = METRICS[name](ref, tst, mask=m, **params)
        floor = method = None
        if var is not None:
            floor = noise_floor(name, ref, var, mask=m, draws=draws, seed=seed, **params)
            method = "analytic" if name in ANALYTIC_FLOORS else "monte_carlo"
            if method == "monte_carlo":
                params = {**params, "floor_draws": draws, "floor_seed": seed}
        results.append(MetricResult(
            name=name, value=float(value), params=params, noise_floor=floor,
            mask_pixels=mask_pixels(ref.shape, m), lower_is_better=LOWER_IS_BETTER[name],
            signed=name in SIGNED_METRICS, floor_method=method))
    return results
