"""Null outputs: broken images that every gate must fail.

A bound is worth what it catches. For each comparison the report also measures what the
gated metrics would say of outputs that are certainly wrong — black, half and twice the
method's own output, the output shifted by a few pixels, and (where it is not black) the
effect switched off — so ``ssgi check`` can show that its bounds fail each of them, and
``ssgi check --propose`` never writes a bound that one of them passes.

The metrics computed here are the cheap, closed-form ones. HDR-FLIP is left out: one
evaluation costs about half a second at 128x128, so four nulls per comparison would double
a report's time; a FLIP bound is therefore never counted as catching a null.
"""
from __future__ import annotations

import numpy as np

import metrics

NULL_METRICS = ("rmse", "relmse", "mean_bias")
#: The broken outputs every comparison has ("off" besides, where the effect off is not black).
ALWAYS = ("black", "half", "double", "shifted")
SHIFT_PIXELS = 4
#: Metrics that cannot see a null by construction: a shift moves light, it does not add or
#: remove it, so the ratio of means stays within the few edge pixels of where it was.
BLIND = {"mean_bias": frozenset({"shifted"})}


def shifted(image: np.ndarray, pixels: int = SHIFT_PIXELS) -> np.ndarray:
    """The image moved ``pixels`` right and ``pixels`` down (less on films smaller than that),
    the uncovered edges repeating the first row and column: no light wraps around from the
    other side. Diagonal, so an image constant along one axis still moves."""
    out = image
    for axis in (0, 1):
        n = min(pixels, image.shape[axis] - 1)
        if n > 0:
            out = np.take(out, np.clip(np.arange(image.shape[axis]) - n, 0, None), axis=axis)
    return out.copy() if out is image else out


def null_outputs(output: np.ndarray, off_value: float = 0.0) -> dict[str, np.ndarray]:
    """The broken outputs of a method whose real output is ``output``; ``off_value`` is what the
    method writes with its effect switched off (1 for ambient occlusion, 0 for added light)."""
    out = dict(zip(ALWAYS, (np.zeros_like(output), output * np.float32(0.5),
                            output * np.float32(2.0), shifted(output))))
    if off_value != 0.0:
        out["off"] = np.full_like(output, off_value)
    return out


def required(metric: str) -> frozenset[str] | None:
    """The nulls a bound on ``metric`` must fail (None: the metric is not measured on nulls)."""
    if metric not in NULL_METRICS:
        return None
    return frozenset(n for n in ("black", "half", "double", "shifted", "off")
                     if n not in BLIND.get(metric, ()))


def _values(reference: np.ndarray, image: np.ndarray, names) -> dict[str, float]:
    return {n: float(metrics.get_metric(n)(reference, image)) for n in names}


def measure(output: np.ndarray, reference: np.ndarray, *, names, visible: np.ndarray | None,
            visible_names=(), screen: np.ndarray | None = None,
            off_value: float = 0.0) -> dict:
    """``{null: {"reference": {metric: value}, "visible": {...}, "screen": {...}}}`` for the
    nulls that differ from the output (``visible`` and ``screen``, the visible part and the
    screen-bound layer, take ``visible_names``); a null equal to the output (half of a black
    output) is recorded as ``equals_output``: it is not a broken output, whatever the gate says
    of it."""
    ref_names = [n for n in names if n in NULL_METRICS]
    vis_names = [n for n in visible_names if n in NULL_METRICS]

    def on(layer):  # a layer without light has no mean_bias (metrics.defined_metrics)
        return metrics.defined_metrics(vis_names, layer)[0]

    out = {}
    for null, image in null_outputs(output, off_value).items():
        if np.array_equal(image, output):
            out[null] = {"equals_output": True}
            continue
        entry = {"reference": _values(reference, image, ref_names)}
        if visible is not None:
            entry["visible"] = _values(visible, image, on(visible))
        if screen is not None:
            entry["screen"] = _values(screen, image, on(screen))
        out[null] = entry
    return out
