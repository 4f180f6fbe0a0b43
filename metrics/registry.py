"""Metric names, their functions and which direction is better.

A thresholds file or CLI flag names metrics by these strings; anything else is
refused by :func:`get_metric` / :func:`check_metric_names` before work starts.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from .errors import MetricInputError
from .flip import flip_hdr, flip_ldr
from .image import mean_bias, mean_difference, mse, psnr, relmse, rmse, ssim

#: Every metric by name; each is ``f(reference, test, *, mask=None, **options) -> float``.
METRICS: dict[str, Callable[..., float]] = {
    "mse": mse,
    "rmse": rmse,
    "relmse": relmse,
    "psnr": psnr,
    "ssim": ssim,
    "flip_hdr": flip_hdr,
    "flip_ldr": flip_ldr,
    "mean_bias": mean_bias,
    "mean_difference": mean_difference,
}

#: True where a smaller value is better. For the signed metrics in
#: :data:`SIGNED_METRICS` "smaller" means smaller absolute value.
LOWER_IS_BETTER: dict[str, bool] = {
    "mse": True, "rmse": True, "relmse": True, "psnr": False, "ssim": False,
    "flip_hdr": True, "flip_ldr": True, "mean_bias": True, "mean_difference": True,
}

#: Metrics whose sign carries meaning (too dark / too bright); judge them by |value|.
SIGNED_METRICS: frozenset[str] = frozenset({"mean_bias", "mean_difference"})

#: The power of the reference's noise (the standard deviation of its mean) that each metric's
#: analytic noise floor is proportional to (:mod:`metrics.noise`): the squared errors' floors
#: go as its variance, RMSE's and the signed means' as itself. Half a reference's samples give
#: sqrt(2) x its noise with independent samples: its RMSE floor grows by sqrt(2), its relMSE
#: floor by 2. SSIM's and PSNR's floors are not proportional to it (Monte Carlo, decibels).
FLOOR_NOISE_POWER: dict[str, int] = {"mse": 2, "relmse": 2, "rmse": 1, "mean_bias": 1,
                                     "mean_difference": 1}

#: The values a metric can take, (low, high) inclusive: a value outside is not a measurement.
VALUE_RANGE: dict[str, tuple[float, float]] = {
    "mse": (0.0, math.inf), "rmse": (0.0, math.inf), "relmse": (0.0, math.inf),
    "psnr": (-math.inf, math.inf), "ssim": (-1.0, 1.0), "flip_hdr": (0.0, 1.0),
    "flip_ldr": (0.0, 1.0), "mean_bias": (-math.inf, math.inf),
    "mean_difference": (-math.inf, math.inf),
}

#: What :func:`metrics.evaluate` computes when not told otherwise.
DEFAULT_METRICS: tuple[str, ...] = ("rmse", "relmse", "psnr", "ssim", "flip_hdr", "mean_bias")


#: Where a bound on a metric stops meaning anything, for *every* reference, as
#: (the largest useful ``max``, why). relmse of an all-black output is
#: ``mean(r**2 / (r**2 + eps)) < 1``; its |mean_bias| is exactly 1; FLIP lies in [0, 1].
#: A bound at or beyond these is passed by an all-black output (or by anything).
VACUOUS_MAX: dict[str, tuple[float, str]] = {
    "relmse": (1.0, "an all-black output has relmse < 1"),
    "mean_bias": (1.0, "an all-black output has |mean_bias| = 1"),
    "flip_hdr": (1.0, "FLIP lies in [0, 1]"),
    "flip_ldr": (1.0, "FLIP lies in [0, 1]"),
}
#: For the higher-is-better metrics, the range of a useful ``min`` (exclusive, inclusive).
USEFUL_MIN: dict[str, tuple[float, float, str]] = {
    # A min at or below 0 passes nearly any output. Above 0 it may still pass an all-black
    # one: SSIM's data range is the reference's max - min, which a few hot pixels set, and
    # against it a black image is "similar" wherever the reference is dim (an all-black
    # output against the library's 80 references with a range: median 0.49, below 0.1 on 28 %,
    # 0.87 on thin-poles' reflections, 0.96 on hard-albedo's direct light). The broken outputs
    # are not measured by SSIM, so the gate does not know which; the shipped bounds use none.
    "ssim": (0.0, 1.0, "SSIM lies in [-1, 1]; a min at or below 0 passes nearly any output"),
    "psnr": (-math.inf, math.inf, "PSNR is a finite number of dB"),
}


def bound_problem(name: str, which: str, value: float) -> str | None:
    """Why a bound ``which`` ('max' or 'min') = ``value`` on metric ``name`` cannot judge
    anything (it passes an all-black output, or every output, or none), else None."""
    get_metric(name)
    if which == "max":
        if value < 0:
            return f"{name} max {value:g} < 0: no output can pass it (errors are >= 0)"
        if name in VACUOUS_MAX and value >= VACUOUS_MAX[name][0]:
            limit, why = VACUOUS_MAX[name]
            return f"{name} max {value:g} >= {limit:g} passes an all-black output ({why})"
        return None
    lo, hi, why = USEFUL_MIN[name]
    if not lo < value <= hi:
        return f"{name} min {value:g} outside ({lo:g}, {hi:g}] judges nothing ({why})"
    return None


def get_metric(name: str) -> Callable[..., float]:
    """Return the metric function called `name`, refusing unknown names."""
    try:
        return METRICS[name]
    except (KeyError, TypeError):
        raise MetricInputError(
            f"unknown metric {name!r}; known metrics are {', '.join(sorted(METRICS))}") from None


def check_metric_names(names: Iterable[str]) -> tuple[str, ...]:
    """Validate a collection of metric names (e.g. from a thresholds file) all at once."""
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise MetricInputError(
            f"unknown metric(s) {', '.join(map(repr, unknown))}; "
            f"known metrics are {', '.join(sorted(METRICS))}")
    return names


def error_form(name: str, value: float) -> float:
    """Map a metric value to an error-like quantity that grows as things get worse.

    Used to apply a multiplicative margin uniformly: identity for the
    lower-is-better metrics, ``|value|`` for signed ones, ``1 - value`` for
    SSIM, and ``10**(-value/10)`` (proportional to MSE) for PSNR.
    """
    get_metric(name)
    if name == "psnr":
        with np.errstate(over="ignore"):  # a PSNR of -4000 dB is an error of inf, not an exception
            return float(np.power(10.0, -float(value) / 10.0))
    if name == "ssim":
        return 1.0 - float(value)
    if name in SIGNED_METRICS:
        return abs(float(value))
    return float(value)


def error_form_words(name: str) -> str:
    """What :func:`error_form` makes of metric ``name``, in words (for a report's lines)."""
    get_metric(name)
    if name == "psnr":
        return "10^(-psnr/10)"
    if name == "ssim":
        return "1 - ssim"
    return f"|{name}|" if name in SIGNED_METRICS else name


def within_threshold(name: str, value: float, threshold: float) -> bool:
    """Whether `value` of metric `name` meets `threshold` (inclusive) in the metric's direction."""
    get_metric(name)
    if not (np.isfinite(threshold)):
        raise MetricInputError(f"threshold for {name} is {threshold!r}; thresholds must be finite")
    if name in SIGNED_METRICS:
        return abs(value) <= abs(threshold)
    return value <= threshold if LOWER_IS_BETTER[name] else value >= threshold
