"""HDR-FLIP and LDR-FLIP: NVIDIA's official ``flip-evaluator`` package, or the same pipeline in
numpy (:mod:`metrics.flip_numpy`, the default: 6-11x faster at 512x512 on this 2-core
machine; ``python -m reports.flip_bench timings`` measures both).

Both implementations take the same validated input and return the same map to float32
rounding: the numpy one is held to ``flip-evaluator`` in the tests (mean within 1e-4; the
figures on the library's images are in ``reports/flip_bench.py``). ``implementation=
"flip-evaluator"`` runs the package itself.

``flip_evaluator.evaluate`` calls ``sys.exit`` on some bad inputs and silently
returns 0 for others (one exposure), so everything is validated here first:
shape (H, W, 3), finite float32, non-negative (HDR) or within [0, 1] (LDR),
ppd >= 2 (below it the feature filters' outer taps underflow in float32 and the
package drops its edge term), a fixed exposure range with at least two exposures,
HDR values below 2**(63 - stop exposure) (the tone mapper squares them in float32;
beyond, the package's clamp turns the overflow into black).

HDR-FLIP always runs over a *fixed* exposure range. FLIP's own default derives
the range from the reference, so the same test error would score differently
whenever the reference changes; fixed constants keep numbers comparable
across runs and scenes.
"""

from __future__ import annotations

import numpy as np

from . import flip_numpy
from .errors import MetricInputError
from .reduce import stable_mean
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
#: The smallest ppd FLIP is defined for here: at ppd < 1.7 the feature filters' one-pixel taps
#: underflow in float32 and flip-evaluator's map loses its edge and point term.
MIN_PPD = 2.0
#: The largest: the filters reach 0.135 ppd pixels (1,351 at 10,000 ppd, a screen seen through
#: a microscope); at 1e12 the numpy path asked for 2 TiB of taps and failed with MemoryError.
MAX_PPD = 1e4
#: Each exposure is one LDR-FLIP pass (0.02 s at 128x128 here): a thousand cover 16 stops at
#: 1/60 stop, and a billion had run out of memory instead of being refused.
MAX_NUM_EXPOSURES = 1000
#: ``"numpy"`` (:mod:`metrics.flip_numpy`) or ``"flip-evaluator"`` (the package itself).
IMPLEMENTATIONS = ("numpy", "flip-evaluator")
IMPLEMENTATION = "numpy"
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


def _hdr_inputs(reference, test, params: dict):
    """The validated HDR pair. The tone mappers square ``x * 2**stop`` in float32, so values
    must stay below ``2**(63 - stop)`` (flip-evaluator's clamp turns the overflow's NaN into
    black: a huge firefly would score as a dark pixel)."""
    ref, tst = _flip_inputs(reference, test)
    require_nonnegative(ref, "reference", "HDR-FLIP needs non-negative linear radiance")
    require_nonnegative(tst, "test", "HDR-FLIP needs non-negative linear radiance")
    limit = 2.0 ** (63 - params["stopExposure"])
    for name, img in (("reference", ref), ("test", tst)):
        top = float(img.max())
        if top >= limit:
            raise MetricInputError(
                f"{name} values up to {top:.3g} overflow HDR-FLIP's tone mapper in float32 at stop "
                f"exposure {params['stopExposure']:g}; values must be below 2**(63 - stop) = {limit:.3g}")
    return ref, tst


def _check_implementation(implementation) -> str:
    if implementation not in IMPLEMENTATIONS:
        raise MetricInputError(f"FLIP implementation {implementation!r} is not one of {IMPLEMENTATIONS}")
    return implementation


def _check_ppd(ppd) -> float:
    p = require_positive_finite(ppd, "FLIP ppd")
    if p < MIN_PPD:
        raise MetricInputError(
            f"FLIP ppd = {ppd!r}; it must be >= {MIN_PPD:g} (below 1.7 the edge and point filters' "
            "outer taps underflow in float32 and flip-evaluator drops its feature term)")
    if p > MAX_PPD:
        raise MetricInputError(
            f"FLIP ppd = {ppd!r}; it must be <= {MAX_PPD:g} (its filters reach 0.135 ppd pixels: "
            f"{0.135 * MAX_PPD:.0f} at the limit)")
    return p


def _call_flip(ref, tst, mode: str, inputs_srgb: bool, parameters: dict, implementation: str):
    """The (H, W) float64 map and the parameters used, from the chosen implementation."""
    if implementation == "numpy":
        if mode == "HDR":
            emap = flip_numpy.hdr_flip_map(
                ref, tst, ppd=parameters["ppd"], start_exposure=parameters["startExposure"],
                stop_exposure=parameters["stopExposure"], num_exposures=parameters["numExposures"],
                tonemapper=parameters["tonemapper"])
        else:
            emap = flip_numpy.ldr_flip_map(ref, tst, ppd=parameters["ppd"], inputs_srgb=inputs_srgb)
        return np.asarray(emap, dtype=np.float64), dict(parameters)
    import flip_evaluator

    error_map, _, used = flip_evaluator.evaluate(
        np.ascontiguousarray(ref, dtype=np.float32),
        np.ascontiguousarray(tst, dtype=np.float32),
        mode, inputsRGB=inputs_srgb, applyMagma=False, computeMeanError=False,
        parameters=parameters)
    return np.asarray(error_map, dtype=np.float64)[:, :, 0], dict(used)


def _mean(error_map, m) -> float:
    """The map's exactly rounded mean over the mask (flip-evaluator's own mean sums in float32
    and drifts by ~1e-4 at 512x512)."""
    return stable_mean(error_map if m is None else masked(error_map[:, :, None], m))


def hdr_parameters(*, ppd=PPD, start_exposure=HDR_START_EXPOSURE, stop_exposure=HDR_STOP_EXPOSURE,
                   num_exposures=HDR_NUM_EXPOSURES, tonemapper=TONEMAPPER) -> dict:
    """Check HDR-FLIP settings and return them as the ``parameters`` dict FLIP takes.

    Raises
    ------
    MetricInputError
        ppd not >= 2; exposures not finite or start >= stop; fewer than two
        exposures (FLIP then silently returns 0); an unknown tone mapper.
    """
    p = _check_ppd(ppd)
    start, stop = float(start_exposure), float(stop_exposure)
    if not (np.isfinite(start) and np.isfinite(stop) and start < stop):
        raise MetricInputError(
            f"HDR-FLIP exposure range [{start_exposure!r}, {stop_exposure!r}]; "
            "start and stop must be finite with start < stop")
    if not isinstance(num_exposures, (int, np.integer)) or isinstance(num_exposures, bool) \
            or not 2 <= num_exposures <= MAX_NUM_EXPOSURES:
        raise MetricInputError(f"HDR-FLIP num_exposures = {num_exposures!r}; it must be an "
                               f"integer in [2, {MAX_NUM_EXPOSURES}]")
    if str(tonemapper).lower() not in _TONEMAPPERS:
        raise MetricInputError(f"FLIP tonemapper {tonemapper!r} is not one of {_TONEMAPPERS}")
    return {"ppd": p, "startExposure": start, "stopExposure": stop,
            "numExposures": int(num_exposures), "tonemapper": str(tonemapper).lower()}


def flip_hdr_map(reference, test, *, ppd=PPD, start_exposure=HDR_START_EXPOSURE,
                 stop_exposure=HDR_STOP_EXPOSURE, num_exposures=HDR_NUM_EXPOSURES,
                 tonemapper=TONEMAPPER, implementation=IMPLEMENTATION) -> tuple[np.ndarray, dict]:
    """Per-pixel HDR-FLIP error map and the parameters FLIP reports it used.

    Parameters
    ----------
    reference, test : array_like
        Linear-RGB HDR images of equal shape, non-negative, finite, within
        float32 range. (H, W) and (H, W, 1) images are replicated to RGB.
    ppd : float, default 67
        Pixels per degree of visual angle, >= 2.
    start_exposure, stop_exposure : float, default -8, +4
        The fixed exposure range in stops; never derived from the reference.
    num_exposures : int, default 13
        Number of exposures in the range, >= 2.
    tonemapper : {"aces", "hable", "reinhard"}, default "aces"
    implementation : {"numpy", "flip-evaluator"}, default "numpy"
        :mod:`metrics.flip_numpy` or the package itself; equal to float32 rounding.

    Returns
    -------
    error_map : (H, W) float64 ndarray
        FLIP error per pixel in [0, 1].
    parameters : dict
        ``ppd``, ``startExposure``, ``stopExposure``, ``numExposures``,
        ``tonemapper`` as used.
    """
    impl = _check_implementation(implementation)
    params = hdr_parameters(ppd=ppd, start_exposure=start_exposure, stop_exposure=stop_exposure,
                            num_exposures=num_exposures, tonemapper=tonemapper)
    ref, tst = _hdr_inputs(reference, test, params)
    return _call_flip(ref, tst, "HDR", False, params, impl)


def flip_hdr(reference, test, *, ppd=PPD, start_exposure=HDR_START_EXPOSURE,
             stop_exposure=HDR_STOP_EXPOSURE, num_exposures=HDR_NUM_EXPOSURES,
             tonemapper=TONEMAPPER, implementation=IMPLEMENTATION, mask=None) -> float:
    """Mean HDR-FLIP error over a fixed exposure range (lower is better, 0 = identical).

    Parameters are those of :func:`flip_hdr_map`, plus `mask`, an optional
    (H, W) bool array: FLIP runs on the whole image (it is spatial) and the
    map is averaged over the selected pixels. The mean is the map's, exactly
    rounded (flip-evaluator's own sums in float32).
    """
    impl = _check_implementation(implementation)
    params = hdr_parameters(ppd=ppd, start_exposure=start_exposure, stop_exposure=stop_exposure,
                            num_exposures=num_exposures, tonemapper=tonemapper)
    ref, tst = _hdr_inputs(reference, test, params)
    m = as_mask(mask, ref.shape)
    error_map, _ = _call_flip(ref, tst, "HDR", False, params, impl)
    return _mean(error_map, m)


def _ldr_checks(ref, tst, ppd, inputs_srgb):
    p = _check_ppd(ppd)
    if not isinstance(inputs_srgb, (bool, np.bool_)):
        raise MetricInputError(f"LDR-FLIP inputs_srgb = {inputs_srgb!r}; it must be a bool")
    rule = "LDR-FLIP compares display values in [0, 1]; tone-map HDR images first or use flip_hdr"
    require_range(ref, "reference", 0.0, 1.0, rule)
    require_range(tst, "test", 0.0, 1.0, rule)
    return {"ppd": p}


def flip_ldr_map(reference, test, *, ppd=PPD, inputs_srgb=True,
                 implementation=IMPLEMENTATION) -> tuple[np.ndarray, dict]:
    """Per-pixel LDR-FLIP error map and the parameters FLIP reports it used.

    Parameters
    ----------
    reference, test : array_like
        Display images of equal shape with values in [0, 1]; (H, W) and
        (H, W, 1) are replicated to RGB.
    ppd : float, default 67
        Pixels per degree of visual angle, >= 2.
    inputs_srgb : bool, default True
        Whether the values are sRGB-encoded (FLIP's default for LDR); pass
        False for linear values.
    implementation : {"numpy", "flip-evaluator"}, default "numpy"

    Returns
    -------
    error_map : (H, W) float64 ndarray
    parameters : dict
    """
    impl = _check_implementation(implementation)
    ref, tst = _flip_inputs(reference, test)
    params = _ldr_checks(ref, tst, ppd, inputs_srgb)
    error_map, used = _call_flip(ref, tst, "LDR", bool(inputs_srgb), params, impl)
    return error_map, {"ppd": used["ppd"], "inputs_srgb": bool(inputs_srgb)}


def flip_ldr(reference, test, *, ppd=PPD, inputs_srgb=True, implementation=IMPLEMENTATION,
             mask=None) -> float:
    """Mean LDR-FLIP error (lower is better, 0 = identical).

    Parameters are those of :func:`flip_ldr_map`, plus `mask` with the same
    meaning as in :func:`flip_hdr`.
    """
    impl = _check_implementation(implementation)
    ref, tst = _flip_inputs(reference, test)
    m = as_mask(mask, ref.shape)
    params = _ldr_checks(ref, tst, ppd, inputs_srgb)
    error_map, _ = _call_flip(ref, tst, "LDR", bool(inputs_srgb), params, impl)
    return _mean(error_map, m)
