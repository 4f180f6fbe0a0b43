"""HDR-FLIP and LDR-FLIP through NVIDIA's official ``flip-evaluator`` package.

``flip_evaluator.evaluate`` calls ``sys.exit`` on some bad inputs and silently
returns 0 for others (one exposure), so everything is validated here first:
shape (H, W, 3), finite float32, non-negative (HDR) or within [0, 1] (LDR),
ppd > 0, a fixed exposure range with at least two exposures.

HDR-FLIP always runs over a *fixed* exposure range. FLIP's own default derives
the range from the reference, so the same test error would score differently
whenever the reference changes; fixed constants keep numbers comparable
across runs and scenes.
"""

from __future__ import annotations

import numpy as np

from .errors import MetricInputError
from .validate import as_mask, as_pair, masked, require_nonnegative, require_positive_finite, require_range

#: Pixels per degree of visual angle: FLIP's default (0.7 m from a 0.7 m wide 4K display).
PPD = 67.0
#: Fixed HDR-FLIP exposure range, in stops (the image is scaled by 2**c). With ACES,
#: mid-grey 0.18 is reached at radiance 46 (c = -8) down to 0.011 (c = +4), which spans
#: the radiance of the suite's unit-intensity scenes.
HDR_START_EXPOSURE = -8.0
HDR_STOP_EXPOSURE = 4.0
#: One exposure per stop, both ends included.
HDR_NUM_EXPOSURES = 13
#: FLIP's default tone mapper for HDR-FLIP.
TONEMAPPER = "aces"
_TONEMAPPERS = ("aces", "hable", "reinhard")
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _flip_inputs(reference, test):
    ref, tst = as_pair(reference, test)
    biggest = max(float(np.abs(ref).max()), float(np.abs(tst).max()))
    if biggest > _FLOAT32_MAX:
        raise MetricInputError(
            f"image values up to {biggest:.3g} exceed float32 (max {_FLOAT32_MAX:.3g}); "
            "FLIP computes in float32")
    if ref.shape[2] == 1:
        # A grey image (AO) is the same grey in R, G and B; FLIP needs three channels.
        ref, tst = np.repeat(ref, 3, axis=2), np.repeat(tst, 3, axis=2)
    return ref, tst


def _call_flip(ref, tst, mode: str, inputs_srgb: bool, parameters: dict):
    import flip_evaluator

    error_map, mean_error, used = flip_evaluator.evaluate(
        np.ascontiguousarray(ref, dtype=np.float32),
        np.ascontiguousarray(tst, dtype=np.float32),
        mode, inputsRGB=inputs_srgb, applyMagma=False, computeMeanError=True,
        parameters=parameters)
    return np.asarray(error_map, dtype=np.float64)[:, :, 0], float(mean_error), dict(used)


def hdr_parameters(*, ppd=PPD, start_exposure=HDR_START_EXPOSURE, stop_exposure=HDR_STOP_EXPOSURE,
                   num_exposures=HDR_NUM_EXPOSURES, tonemapper=TONEMAPPER) -> dict:
    """Check HDR-FLIP settings and return them as the ``parameters`` dict FLIP takes.

    Raises
    ------
    MetricInputError
        ppd not > 0; exposures not finite or start >= stop; fewer than two
        exposures (FLIP then silently returns 0); an unknown tone mapper.
    """
    p = require_positive_finite(ppd, "FLIP ppd")
    start, stop = float(start_exposure), float(stop_exposure)
    if not (np.isfinite(start) and np.isfinite(stop) and start < stop):
        raise MetricInputError(
            f"HDR-FLIP exposure range [{start_exposure!r}, {stop_exposure!r}]; "
            "start and stop must be finite with start < stop")
    if not isinstance(num_exposures, (int, np.integer)) or num_exposures < 2:
        raise MetricInputError(
            f"HDR-FLIP num_exposures = {num_exposures!r}; it must be an integer >= 2")
    if str(tonemapper).lower() not in _TONEMAPPERS:
        raise MetricInputError(f"FLIP tonemapper {tonemapper!r} is not one of {_TONEMAPPERS}")
    return {"ppd": p, "startExposure": start, "stopExposure": stop,
            "numExposures": int(num_exposures), "tonemapper": str(tonemapper).lower()}


def flip_hdr_map(reference, test, *, ppd=PPD, start_exposure=HDR_START_EXPOSURE,
                 stop_exposure=HDR_STOP_EXPOSURE, num_exposures=HDR_NUM_EXPOSURES,
                 tonemapper=TONEMAPPER) -> tuple[np.ndarray, dict]:
    """Per-pixel HDR-FLIP error map and the parameters FLIP reports it used.

    Parameters
    ----------
    reference, test : array_like
        Linear-RGB HDR images of equal shape, non-negative, finite, within
        float32 range. (H, W) and (H, W, 1) images are replicated to RGB.
    ppd : float, default 67
        Pixels per degree of visual angle.
    start_exposure, stop_exposure : float, default -8, +4
        The fixed exposure range in stops; never derived from the reference.
    num_exposures : int, default 13
        Number of exposures in the range, >= 2.
    tonemapper : {"aces", "hable", "reinhard"}, default "aces"

    Returns
    -------
    error_map : (H, W) float64 ndarray
        FLIP error per pixel in [0, 1].
    parameters : dict
        ``ppd``, ``startExposure``, ``stopExposure``, ``numExposures``,
        ``tonemapper`` as returned by FLIP.
    """
    params = hdr_parameters(ppd=ppd, start_exposure=start_exposure, stop_exposure=stop_exposure,
                            num_exposures=num_exposures, tonemapper=tonemapper)
    ref, tst = _flip_inputs(reference, test)
    require_nonnegative(ref, "reference", "HDR-FLIP needs non-negative linear radiance")
    require_nonnegative(tst, "test", "HDR-FLIP needs non-negative linear radiance")
    error_map, _, used = _call_flip(ref, tst, "HDR", False, params)
    return error_map, used


def flip_hdr(reference, test, *, ppd=PPD, start_exposure=HDR_START_EXPOSURE,
             stop_exposure=HDR_STOP_EXPOSURE, num_exposures=HDR_NUM_EXPOSURES,
             tonemapper=TONEMAPPER, mask=None) -> float:
    """Mean HDR-FLIP error over a fixed exposure range (lower is better, 0 = identical).

    Parameters are those of :func:`flip_hdr_map`, plus `mask`, an optional
    (H, W) bool array: FLIP runs on the whole image (it is spatial) and the
    map is averaged over the selected pixels. Without a mask the value is
    FLIP's own mean error.
    """
    params = hdr_parameters(ppd=ppd, start_exposure=start_exposure, stop_exposure=stop_exposure,
                            num_exposures=num_exposures, tonemapper=tonemapper)
    ref, tst = _flip_inputs(reference, test)
    m = as_mask(mask, ref.shape)
    require_nonnegative(ref, "reference", "HDR-FLIP needs non-negative linear radiance")
    require_nonnegative(tst, "test", "HDR-FLIP needs non-negative linear radiance")
    error_map, mean_error, _ = _call_flip(ref, tst, "HDR", False, params)
    return mean_error if m is None else float(masked(error_map[:, :, None], m).mean())


def _ldr_checks(ref, tst, ppd, inputs_srgb):
    p = require_positive_finite(ppd, "FLIP ppd")
    if not isinstance(inputs_srgb, (bool, np.bool_)):
        raise MetricInputError(f"LDR-FLIP inputs_srgb = {inputs_srgb!r}; it must be a bool")
    rule = "LDR-FLIP compares display values in [0, 1]; tone-map HDR images first or use flip_hdr"
    require_range(ref, "reference", 0.0, 1.0, rule)
    require_range(tst, "test", 0.0, 1.0, rule)
    return {"ppd": p}


def flip_ldr_map(reference, test, *, ppd=PPD, inputs_srgb=True) -> tuple[np.ndarray, dict]:
    """Per-pixel LDR-FLIP error map and the parameters FLIP reports it used.

    Parameters
    ----------
    reference, test : array_like
        Display images of equal shape with values in [0, 1]; (H, W) and
        (H, W, 1) are replicated to RGB.
    ppd : float, default 67
        Pixels per degree of visual angle.
    inputs_srgb : bool, default True
        Whether the values are sRGB-encoded (FLIP's default for LDR); pass
        False for linear values.

    Returns
    -------
    error_map : (H, W) float64 ndarray
    parameters : dict
    """
    ref, tst = _flip_inputs(reference, test)
    params = _ldr_checks(ref, tst, ppd, inputs_srgb)
    error_map, _, used = _call_flip(ref, tst, "LDR", bool(inputs_srgb), params)
    return error_map, {"ppd": used["ppd"], "inputs_srgb": bool(inputs_srgb)}


def flip_ldr(reference, test, *, ppd=PPD, inputs_srgb=True, mask=None) -> float:
    """Mean LDR-FLIP error (lower is better, 0 = identical).

    Parameters are those of :func:`flip_ldr_map`, plus `mask` with the same
    meaning as in :func:`flip_hdr`.
    """
    ref, tst = _flip_inputs(reference, test)
    m = as_mask(mask, ref.shape)
    params = _ldr_checks(ref, tst, ppd, inputs_srgb)
    error_map, mean_error, _ = _call_flip(ref, tst, "LDR", bool(inputs_srgb), params)
    return mean_error if m is None else float(masked(error_map[:, :, None], m).mean())
