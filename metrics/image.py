"""Full-reference image metrics: MSE, RMSE, relMSE, PSNR, SSIM, mean bias.

Conventions (scikit-image style): ``metric(reference, test, *, options)``,
inputs of shape (H, W), (H, W, 1) or (H, W, 3) normalised to float64
(H, W, C), shapes and channel counts checked first, non-finite pixels refused,
float64 results. Pointwise metrics average over every selected pixel *and*
channel; `mask` is an optional boolean (H, W) array selecting pixels.
"""

from __future__ import annotations

import numpy as np

from . import ssim_numpy
from .errors import MetricInputError
from .reduce import stable_mean
from .validate import as_image, as_mask, as_pair, masked, require_positive_finite

#: Default epsilon of relMSE, added to the squared reference in the denominator.
RELMSE_EPSILON = 1e-2

#: scikit-image's SSIM window: 7 with uniform weights, 11 with Gaussian weights
#: (sigma 1.5 truncated at 3.5 sigma). Images must be at least this big.
SSIM_WIN_SIZE = 7
SSIM_GAUSSIAN_WIN_SIZE = 11


def _difference(ref: np.ndarray, tst: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):  # overflow is detected and refused just below
        d = tst - ref
    if not np.isfinite(d).all():
        # Finite inputs near 1e308 of opposite sign: their difference overflows.
        raise MetricInputError(
            f"test - reference overflows float64 (|values| up to {max(np.abs(ref).max(), np.abs(tst).max()):.3g}); "
            "metrics need differences representable in float64")
    return d


def _root_mean_square(x: np.ndarray) -> float:
    # Scale by the largest magnitude first so squares of huge HDR values (1e200)
    # cannot overflow; the result is exact up to rounding.
    m = float(np.max(np.abs(x))) if x.size else 0.0
    if m == 0.0:
        return 0.0
    return m * float(np.sqrt(stable_mean(np.square(x / m))))


def _mean(x: np.ndarray) -> float:
    # Same rescaling as _root_mean_square: summing many values near 1e308 would overflow.
    m = float(np.max(np.abs(x))) if x.size else 0.0
    return m * stable_mean(x / m) if m > 0 else 0.0


def _checked_square(rms: float, what: str) -> float:
    value = rms * rms
    if not np.isfinite(value):
        raise MetricInputError(
            f"{what} overflows float64 (root mean square {rms:.3g}); use rmse for images this large")
    return value


def _relative_difference(ref: np.ndarray, tst: np.ndarray, eps: float) -> np.ndarray:
    # hypot(r, sqrt(eps)) == sqrt(r^2 + eps) without forming r^2, which overflows for |r| > 1e154.
    return _difference(ref, tst) / np.hypot(ref, np.sqrt(eps))


def _eps(eps) -> float:
    return require_positive_finite(eps, "relMSE eps")


def rmse(reference, test, *, mask=None) -> float:
    """Root mean squared error, ``sqrt(mean((test - reference)**2))``.

    Parameters
    ----------
    reference, test : array_like
        Images of equal shape, (H, W), (H, W, 1) or (H, W, 3); any sign.
    mask : (H, W) bool array, optional
        Pixels to include; the mean runs over selected pixels and all channels.

    Returns
    -------
    float
        The RMSE in the images' units; 0 for identical images. Computed with a
        rescaling that cannot overflow for finite inputs.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    return _root_mean_square(masked(_difference(ref, tst), m))


def mse(reference, test, *, mask=None) -> float:
    """Mean squared error, ``mean((test - reference)**2)`` over pixels and channels.

    Refuses (``MetricInputError``) rather than returning inf when the MSE
    itself exceeds float64 (differences above ~1e154); see :func:`rmse`.
    """
    return _checked_square(rmse(reference, test, mask=mask), "MSE")


def relmse(reference, test, *, eps=RELMSE_EPSILON, mask=None) -> float:
    """Relative mean squared error ``mean((t - r)**2 / (r**2 + eps))``.

    Parameters
    ----------
    reference, test : array_like
        Images of equal shape; `reference` (r) is the one in the denominator.
    eps : float, default 1e-2
        Added to ``r**2`` so dark pixels do not dominate; must be > 0. The
        mean runs over selected pixels and all channels.
    mask : (H, W) bool array, optional
        Pixels to include.

    Returns
    -------
    float
        Dimensionless relMSE; 0 for identical images.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    rel = masked(_relative_difference(ref, tst, _eps(eps)), m)
    return _checked_square(_root_mean_square(rel), "relMSE")


def default_peak(reference, *, mask=None) -> float:
    """The PSNR peak used when none is given: max of the reference over `mask`.

    All channels of the selected pixels count. Must be > 0; HDR callers who
    want numbers comparable across scenes should pass an explicit peak.
    """
    ref = as_image(reference, "reference")
    m = as_mask(mask, ref.shape)
    return float(masked(ref, m).max())


def psnr(reference, test, *, peak=None, mask=None) -> float:
    """Peak signal-to-noise ratio ``10 log10(peak**2 / MSE)`` in dB (higher is better).

    Parameters
    ----------
    reference, test : array_like
        Images of equal shape.
    peak : float, optional
        The signal peak. Default: the maximum reference value over the masked
        pixels and all channels (:func:`default_peak`); for HDR images pass a
        stated peak (e.g. 1.0 for display-referred data) so runs compare.
    mask : (H, W) bool array, optional
        Pixels to include.

    Returns
    -------
    float
        PSNR in dB; ``inf`` for identical images. Computed from logs of the
        peak and the RMSE, so huge HDR values do not overflow.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    if peak is None:
        peak = float(masked(ref, m).max())
        if peak <= 0:
            raise MetricInputError(
                f"PSNR peak defaults to the reference maximum, which is {peak:g}; "
                "the peak must be > 0, pass peak= explicitly")
    p = require_positive_finite(peak, "PSNR peak")
    err = _root_mean_square(masked(_difference(ref, tst), m))
    if err == 0.0:
        return float("inf")
    return float(20.0 * np.log10(p) - 20.0 * np.log10(err))


def default_data_range(reference) -> float:
    """The SSIM data range used when none is given: max - min of the whole reference."""
    ref = as_image(reference, "reference")
    return float(ref.max() - ref.min())


def ssim(reference, test, *, data_range=None, win_size=None,
         gaussian_weights=False, mask=None) -> float:
    """Mean structural similarity as :func:`skimage.metrics.structural_similarity` gives it
    (computed by :mod:`metrics.ssim_numpy`, equal to it within 1e-12).

    Parameters
    ----------
    reference, test : array_like
        Images of equal shape, each side at least `win_size` pixels.
    data_range : float, optional
        Dynamic range. Default: ``max - min`` of the
        whole reference (:func:`default_data_range`); it must be > 0, so a
        constant reference needs an explicit value.
    win_size : int, optional
        Odd window side >= 3; default as scikit-image: 7, or 11 with
        `gaussian_weights`. Images smaller than the window are refused.
    gaussian_weights : bool, default False
        Gaussian window weights (sigma 1.5), as scikit-image weights them.
    mask : (H, W) bool array, optional
        Average the SSIM map over these pixels. scikit-image excludes a border
        of ``(win_size - 1) // 2`` pixels from its mean; the masked mean does
        too, and a mask lying entirely in that border is refused.

    Returns
    -------
    float
        Mean SSIM in [-1, 1], 1 for identical images. RGB images are compared
        per channel (``channel_axis=-1``) and the channel SSIMs averaged, as
        scikit-image does. Both images are divided by `data_range` first (SSIM
        is invariant to that) so squares of huge HDR values cannot overflow.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    if win_size is None:
        win_size = SSIM_GAUSSIAN_WIN_SIZE if gaussian_weights else SSIM_WIN_SIZE
    if not isinstance(win_size, (int, np.integer)) or win_size < 3 or win_size % 2 == 0:
        raise MetricInputError(f"SSIM win_size = {win_size!r}; it must be an odd integer >= 3")
    h, w = ref.shape[:2]
    if min(h, w) < win_size:
        raise MetricInputError(
            f"SSIM needs images at least {win_size}x{win_size} (win_size); got {h}x{w}")
    if data_range is None:
        data_range = float(ref.max() - ref.min())
        if data_range <= 0:
            raise MetricInputError(
                f"SSIM data_range defaults to reference max - min, which is {data_range:g} "
                "(constant reference); pass data_range= explicitly")
    dr = require_positive_finite(data_range, "SSIM data_range")
    ref, tst = ref / dr, tst / dr
    smap = ssim_numpy.ssim_map(ref, tst, win_size=int(win_size), data_range=1.0,
                               gaussian=bool(gaussian_weights))
    if m is None:
        return ssim_numpy.mean_ssim(smap, int(win_size))
    smap = smap.mean(axis=2)
    pad = (int(win_size) - 1) // 2
    inner = np.zeros_like(m)
    inner[pad:h - pad, pad:w - pad] = True
    sel = m & inner
    if not sel.any():
        raise MetricInputError(
            f"mask selects {int(m.sum())} pixel(s), all within the {pad}-pixel SSIM border "
            "that scikit-image excludes from the mean; SSIM needs interior pixels")
    return stable_mean(smap[sel])


def mean_difference(reference, test, *, mask=None) -> float:
    """Signed difference of means, ``mean(test) - mean(reference)``.

    Means run over selected pixels and all channels; 0 means no bias,
    positive means the test is brighter.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    return _mean(masked(_difference(ref, tst), m))


def mean_bias(reference, test, *, mask=None) -> float:
    """Signed relative bias, ``mean(test) / mean(reference) - 1`` (ratio of means minus one).

    Means run over selected pixels and all channels. 0 means no bias, -0.2
    means the test carries 20 % less energy than the reference. Refused when
    the reference mean is not > 0 (the ratio would be meaningless).
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    mean_r = _mean(masked(ref, m))
    if mean_r <= 0:
        raise MetricInputError(
            f"reference mean is {mean_r:g}; mean_bias (a ratio of means) needs a reference mean > 0, "
            "use mean_difference")
    return _mean(masked(_difference(ref, tst), m)) / mean_r


def squared_error_map(reference, test, *, mask=None) -> np.ndarray:
    """Per-pixel squared error ``(t - r)**2`` averaged over channels, shape (H, W).

    ``squared_error_map(r, t)[mask].mean() == mse(r, t, mask=mask)``. Pixels
    outside `mask` are 0.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    with np.errstate(over="ignore"):
        out = np.mean(np.square(_difference(ref, tst)), axis=2)
    return _finish_map(out, m, "squared error map")


def relative_squared_error_map(reference, test, *, eps=RELMSE_EPSILON, mask=None) -> np.ndarray:
    """Per-pixel ``(t - r)**2 / (r**2 + eps)`` averaged over channels, shape (H, W).

    ``relative_squared_error_map(r, t)[mask].mean() == relmse(r, t, mask=mask)``.
    Pixels outside `mask` are 0.
    """
    ref, tst = as_pair(reference, test)
    m = as_mask(mask, ref.shape)
    with np.errstate(over="ignore"):
        out = np.mean(np.square(_relative_difference(ref, tst, _eps(eps))), axis=2)
    return _finish_map(out, m, "relative squared error map")


def _finish_map(out: np.ndarray, m: np.ndarray | None, what: str) -> np.ndarray:
    if not np.isfinite(out).all():  # squares beyond float64: refuse rather than hand back inf
        raise MetricInputError(f"{what} overflows float64; differences are too large to square")
    if m is not None:
        out[~m] = 0.0
    return out
