"""GI loss metrics from the ground truth's ``indirect1`` layers.

``indirect1`` (one-bounce indirect light) is split per secondary vertex into
``visible + offscreen + hidden`` and into ``near + far``. These functions take
the layers as plain (H, W, 3) arrays, not files. Energy is luminance-weighted
by default (Rec. 709 / linear sRGB: Y = 0.2126 R + 0.7152 G + 0.0722 B),
``weights="sum"`` sums the channels instead; one-channel images are their own
energy. Layers are radiance, so negative values are refused.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .errors import MetricInputError
from .reduce import stable_sum
from .registry import get_metric
from .validate import as_image, as_mask, as_pair, require_nonnegative

#: Rec. 709 luminance weights for linear sRGB.
LUMINANCE_WEIGHTS = (0.2126, 0.7152, 0.0722)
#: A pixel whose one-bounce energy is at most this fraction of the image's brightest
#: pixel counts as having none: its fractions are 0 and it joins no blame mask.
#: 1e-6 sits far above float32 rounding of the sum yet far below anything visible.
REL_ENERGY_THRESHOLD = 1e-6
#: Relative tolerance for "the parts add up to the total", over the summed energy. The
#: blame AOVs split the same samples, so only float32 rounding should separate them.
SUM_TOLERANCE = 1e-3
#: A blame mask holds pixels where that part carries more than this fraction of the energy.
BLAME_MIN_FRACTION = 0.5


def energy(image, *, weights="luminance", name="image") -> np.ndarray:
    """Per-pixel energy of a non-negative radiance image, shape (H, W), float64.

    `weights` is ``"luminance"`` (Rec. 709 Y) or ``"sum"`` (R + G + B).
    """
    img = as_image(image, name)
    require_nonnegative(img, name, "GI layers are radiance and cannot be negative")
    return _energy(img, weights)


def _energy(img: np.ndarray, weights) -> np.ndarray:
    if weights not in ("luminance", "sum"):
        raise MetricInputError(f"energy weights {weights!r}; use 'luminance' or 'sum'")
    if img.shape[2] == 1:
        return img[:, :, 0]
    # Element-wise, in a fixed order: ``img @ w`` and ``img.sum(axis=2)`` take a different
    # code path (and rounding) for a channel-planar array, such as a reference read from the
    # cache, than for the interleaved one a fresh render returns, and reports would then
    # differ in the last bit between a cache miss and a cache hit.
    w = LUMINANCE_WEIGHTS if weights == "luminance" else (1.0, 1.0, 1.0)
    return img[:, :, 0] * w[0] + img[:, :, 1] * w[1] + img[:, :, 2] * w[2]


def _layers(total, parts: Mapping, weights):
    tot = as_image(total, "total")
    require_nonnegative(tot, "total", "GI layers are radiance and cannot be negative")
    out = {}
    for key, part in parts.items():
        img = as_image(part, key)
        if img.shape != tot.shape:
            raise MetricInputError(
                f"{key} shape {tuple(np.shape(part))} != total shape {tuple(np.shape(total))}; "
                "GI layers of one reference share a shape")
        require_nonnegative(img, key, "GI layers are radiance and cannot be negative")
        out[key] = _energy(img, weights)
    return _energy(tot, weights), out


def _share(total, part, part_name, mask, weights) -> float:
    e_tot, parts = _layers(total, {part_name: part}, weights)
    m = as_mask(mask, e_tot.shape)
    sel = (slice(None),) if m is None else (m,)
    tot_sum = stable_sum(e_tot[sel])
    if tot_sum <= 0:
        raise MetricInputError(
            f"total one-bounce energy inside the mask is {tot_sum:g}; "
            f"a {part_name} fraction of no energy is undefined")
    share = stable_sum(parts[part_name][sel]) / tot_sum
    if share > 1 + SUM_TOLERANCE:
        raise MetricInputError(
            f"{part_name} energy is {share:.6g} x the total; a part cannot exceed its total "
            "(mismatched layers?)")
    return share


def offscreen_loss(total, offscreen, *, mask=None, weights="luminance") -> float:
    """Fraction of one-bounce energy from secondary vertices outside the frame.

    ``sum E(offscreen) / sum E(total)`` over the masked pixels, E the energy
    (luminance by default). No screen-space method can recover it.
    """
    return _share(total, offscreen, "offscreen", mask, weights)


def hidden_loss(total, hidden, *, mask=None, weights="luminance") -> float:
    """Fraction of one-bounce energy from secondary vertices inside the frame but occluded."""
    return _share(total, hidden, "hidden", mask, weights)


def far_field_share(total, far, *, mask=None, weights="luminance") -> float:
    """Fraction of one-bounce energy from secondary vertices beyond the method's radius."""
    return _share(total, far, "far", mask, weights)


def fraction_map(total, part, *, weights="luminance", rel_threshold=REL_ENERGY_THRESHOLD) -> np.ndarray:
    """Per-pixel fraction ``E(part) / E(total)``, shape (H, W), never NaN.

    Pixels with ``E(total) <= rel_threshold * max(E(total))`` (no one-bounce
    energy to speak of) are 0; an all-black total gives all zeros.
    """
    e_tot, parts = _layers(total, {"part": part}, weights)
    return _fractions(e_tot, parts["part"], rel_threshold)


def _lit(e_tot, rel_threshold) -> np.ndarray:
    peak = float(e_tot.max())
    return e_tot > rel_threshold * peak if peak > 0 else np.zeros(e_tot.shape, bool)


def _fractions(e_tot, e_part, rel_threshold) -> np.ndarray:
    lit = _lit(e_tot, rel_threshold)
    out = np.zeros_like(e_tot)
    out[lit] = e_part[lit] / e_tot[lit]
    return out


@dataclass(frozen=True)
class BlameFractions:
    """Shares of one-bounce energy by blame of the secondary vertex; they sum to 1."""

    visible: float
    offscreen: float
    hidden: float

    def to_dict(self) -> dict:
        return {"visible": self.visible, "offscreen": self.offscreen, "hidden": self.hidden}


def blame_fractions(total, visible, offscreen, hidden, *, mask=None, weights="luminance",
                    tolerance=SUM_TOLERANCE) -> BlameFractions:
    """Visible, offscreen and hidden fractions of the one-bounce energy in `mask`.

    Checks ``visible + offscreen + hidden == total`` on the summed energy to
    within `tolerance` (relative) and refuses layers that do not add up.
    """
    e_tot, p = _layers(total, {"visible": visible, "offscreen": offscreen, "hidden": hidden}, weights)
    m = as_mask(mask, e_tot.shape)
    sel = (slice(None),) if m is None else (m,)
    tot_sum = stable_sum(e_tot[sel])
    if tot_sum <= 0:
        raise MetricInputError(
            f"total one-bounce energy inside the mask is {tot_sum:g}; blame fractions of no energy are undefined")
    shares = {k: stable_sum(v[sel]) / tot_sum for k, v in p.items()}
    s = sum(shares.values())
    if abs(s - 1.0) > tolerance:
        raise MetricInputError(
            f"visible + offscreen + hidden = {s:.6g} x total (tolerance {tolerance:g}); "
            "the blame layers must add up to indirect1")
    return BlameFractions(**shares)


def blame_fraction_maps(total, parts: Mapping[str, object], *, weights="luminance",
                        rel_threshold=REL_ENERGY_THRESHOLD) -> dict[str, np.ndarray]:
    """Per-pixel fraction maps for each named part (e.g. visible/offscreen/hidden or near/far)."""
    e_tot, p = _layers(total, parts, weights)
    return {k: _fractions(e_tot, v, rel_threshold) for k, v in p.items()}


def blame_masks(total, parts: Mapping[str, object], *, min_fraction=BLAME_MIN_FRACTION,
                weights="luminance", rel_threshold=REL_ENERGY_THRESHOLD) -> dict[str, np.ndarray]:
    """Boolean (H, W) mask per part: pixels where it carries more than `min_fraction` of the energy.

    With the default 0.5 a pixel belongs to the part that holds the majority
    of its one-bounce energy, so masks of parts that partition the total are
    disjoint; a smaller `min_fraction` lets them overlap. Pixels without
    one-bounce energy (see :func:`fraction_map`) belong to no mask.
    """
    if not 0.0 <= float(min_fraction) < 1.0:
        raise MetricInputError(f"blame min_fraction = {min_fraction!r}; it must lie in [0, 1)")
    maps = blame_fraction_maps(total, parts, weights=weights, rel_threshold=rel_threshold)
    return {k: v > float(min_fraction) for k, v in maps.items()}


def _metric(metric) -> Callable[..., float]:
    return get_metric(metric) if isinstance(metric, str) else metric


def method_error_vs_visible(visible_reference, test, *, metric="rmse", mask=None, **options) -> float:
    """Error of a screen-space result against ``indirect1.visible``.

    The visible part is the best a single-layer screen-space method could do,
    so this is the algorithm's own error, free of the off-screen / hidden
    limit. `metric` is a registry name or a callable ``f(ref, test, *, mask)``.
    """
    return float(_metric(metric)(visible_reference, test, mask=mask, **options))


def error_by_mask(reference, test, masks: Mapping[str, object], metric="rmse",
                  **options) -> dict[str, float | None]:
    """`metric` inside each mask of `masks` (e.g. from :func:`blame_masks`).

    Returns ``{name: value}``; a mask selecting no pixel maps to ``None``
    (a scene without hidden light has an empty ``hidden`` mask, which is not
    an error here). Each non-empty mask is checked like any metric mask.
    """
    fn = _metric(metric)
    ref, tst = as_pair(reference, test)
    out: dict[str, float | None] = {}
    for name, mask in masks.items():
        m = np.asarray(mask)
        if m.dtype == np.bool_ and m.shape == ref.shape[:2] and not m.any():
            out[name] = None
            continue
        out[name] = float(fn(ref, tst, mask=as_mask(m, ref.shape, f"mask {name!r}"), **options))
    return out
