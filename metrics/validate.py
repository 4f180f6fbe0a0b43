"""Input normalisation and checks shared by every metric.

All metrics call these *before* computing anything, so a bad input is refused
with a :class:`~metrics.errors.MetricInputError` naming the rule and the value
instead of producing NaN, a broadcast surprise, or (for FLIP) a ``sys.exit``.
"""

from __future__ import annotations

import numpy as np

from .errors import MetricInputError

#: Channel counts an image may have after normalisation to (H, W, C).
ALLOWED_CHANNELS = (1, 3)


def as_image(image, name: str = "image") -> np.ndarray:
    """Return `image` as a finite float64 array of shape (H, W, C), C in {1, 3}.

    Parameters
    ----------
    image : array_like
        Real-valued image of shape (H, W), (H, W, 1) or (H, W, 3).
    name : str
        What to call the image in error messages (``"reference"``, ``"test"``).

    Returns
    -------
    numpy.ndarray
        A new float64 array of shape (H, W, C); (H, W) becomes (H, W, 1).

    Raises
    ------
    MetricInputError
        Non-numeric, complex or boolean dtype; wrong number of dimensions or
        channels; an empty axis; any NaN/Inf pixel.
    """
    arr = np.asarray(image)
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.number) \
            or np.issubdtype(arr.dtype, np.complexfloating):
        raise MetricInputError(
            f"{name} dtype {arr.dtype} is not a real number type; "
            "metrics accept integer or floating-point images")
    if arr.ndim == 2:
        arr = arr[:, :, np.newaxis]
    if arr.ndim != 3 or arr.shape[2] not in ALLOWED_CHANNELS:
        raise MetricInputError(
            f"{name} shape {tuple(np.shape(image))} is not an image; "
            "metrics accept (H, W), (H, W, 1) or (H, W, 3)")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise MetricInputError(
            f"{name} shape {tuple(np.shape(image))} is empty; images need H >= 1 and W >= 1")
    arr = arr.astype(np.float64)  # always a copy: callers may not mutate our input
    if np.isfinite(arr).all():  # the common case, without a per-pixel count
        return arr
    bad = int(np.count_nonzero(~np.isfinite(arr).all(axis=2)))
    if bad:
        raise MetricInputError(
            f"{name} has {bad} non-finite pixel{'s' if bad != 1 else ''} (NaN/Inf); "
            "metrics refuse non-finite input")
    return arr


def as_pair(reference, test) -> tuple[np.ndarray, np.ndarray]:
    """Normalise `reference` and `test` with :func:`as_image` and check equal shape.

    (H, W) and (H, W, 1) count as the same shape; (H, W, 1) against
    (H, W, 3) is a channel-count mismatch and is refused, never broadcast.
    """
    ref = as_image(reference, "reference")
    tst = as_image(test, "test")
    if ref.shape != tst.shape:
        if ref.shape[:2] == tst.shape[:2]:
            raise MetricInputError(
                f"reference has {ref.shape[2]} channel(s) != test {tst.shape[2]} "
                f"(shapes {tuple(np.shape(reference))} and {tuple(np.shape(test))}); "
                "metrics compare images with equal channel counts")
        raise MetricInputError(
            f"reference shape {tuple(np.shape(reference))} != test shape "
            f"{tuple(np.shape(test))}; metrics compare images of equal shape")
    return ref, tst


def as_variance(variance, shape: tuple[int, int, int], name: str = "reference variance") -> np.ndarray:
    """Normalise a per-pixel, per-channel variance layer and check it fits `shape`.

    The variance must be finite, non-negative and of the same (normalised)
    shape as the image it describes; it is never broadcast across channels.
    """
    var = as_image(variance, name)
    if var.shape != tuple(shape):
        raise MetricInputError(
            f"{name} shape {tuple(np.shape(variance))} does not match image shape "
            f"{tuple(shape)}; a variance layer has one value per pixel and channel")
    require_nonnegative(var, name, "a variance cannot be negative")
    return var


def as_mask(mask, shape: tuple[int, ...], name: str = "mask") -> np.ndarray | None:
    """Check an optional boolean pixel mask of shape (H, W); ``None`` passes through.

    Raises
    ------
    MetricInputError
        Non-boolean dtype (an integer label map is a likely mistake), wrong
        shape, or no selected pixel.
    """
    if mask is None:
        return None
    m = np.asarray(mask)
    if m.dtype != np.bool_:
        raise MetricInputError(
            f"{name} dtype {m.dtype} is not bool; masks are boolean (H, W) arrays")
    if m.shape != tuple(shape[:2]):
        raise MetricInputError(
            f"{name} shape {m.shape} != image shape {tuple(shape[:2])}; "
            "a mask selects pixels of an (H, W) image")
    if not m.any():
        raise MetricInputError(f"{name} selects 0 of {m.size} pixels; a metric needs at least one")
    return m


def masked(image: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """Return the selected pixels of an (H, W, C) image as an (N, C) array."""
    if mask is None:
        return image.reshape(-1, image.shape[2])
    return image[mask]


def mask_pixels(shape: tuple[int, ...], mask: np.ndarray | None) -> int:
    """Number of pixels a (checked) mask selects; all pixels when `mask` is None."""
    return int(shape[0] * shape[1]) if mask is None else int(np.count_nonzero(mask))


def require_nonnegative(image: np.ndarray, name: str, rule: str) -> None:
    """Refuse an image with any negative value; `rule` says who forbids it."""
    bad = int(np.count_nonzero((image < 0).any(axis=2)))
    if bad:
        raise MetricInputError(
            f"{name} has {bad} pixel{'s' if bad != 1 else ''} with negative values "
            f"(min {float(image.min()):.6g}); {rule}")


def require_range(image: np.ndarray, name: str, low: float, high: float, rule: str) -> None:
    """Refuse an image with values outside [low, high]; `rule` says why."""
    bad = int(np.count_nonzero(((image < low) | (image > high)).any(axis=2)))
    if bad:
        raise MetricInputError(
            f"{name} has {bad} pixel{'s' if bad != 1 else ''} outside [{low:g}, {high:g}] "
            f"(min {float(image.min()):.6g}, max {float(image.max()):.6g}); {rule}")


def require_positive_finite(value, name: str) -> float:
    """Return `value` as a float, refusing NaN, Inf, zero, negative values and booleans."""
    if isinstance(value, (bool, np.bool_)):  # float(True) is 1.0: a flag passed as a number
        raise MetricInputError(f"{name} = {value!r} is not a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise MetricInputError(f"{name} = {value!r} is not a number") from None
    if not np.isfinite(v) or v <= 0:
        raise MetricInputError(f"{name} = {value!r}; it must be a finite number > 0")
    return v
