"""The record a metric evaluation produces, ready for a JSON report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: How infinities are spelled in JSON: strings, because JSON has no Infinity
#: and ``None`` would lose the sign (PSNR of identical images is +inf).
JSON_INF, JSON_NEG_INF = "inf", "-inf"


def _json_value(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isinf(v):
            return JSON_INF if v > 0 else JSON_NEG_INF
        if math.isnan(v):
            raise ValueError("NaN has no JSON encoding here; metrics never produce NaN")
        return v
    if isinstance(v, dict):
        return {str(k): _json_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    if isinstance(v, np.ndarray):
        return [_json_value(x) for x in v.tolist()]
    return v


def _from_json(v):
    if v == JSON_INF:
        return math.inf
    if v == JSON_NEG_INF:
        return -math.inf
    return v


@dataclass(frozen=True)
class MetricResult:
    """One metric's value with everything needed to judge and reproduce it.

    Attributes
    ----------
    name : str
        Registry name (see :data:`metrics.METRICS`).
    value : float
        The metric value (``inf`` for PSNR of identical images).
    params : dict
        Every option the metric ran with, defaults and data-derived values
        (PSNR peak, SSIM data_range) resolved, e.g. FLIP ``ppd`` and exposures.
    noise_floor : float or None
        Expected value from the reference's noise alone; None without a
        variance layer.
    mask_pixels : int
        Number of pixels evaluated.
    lower_is_better : bool
        Direction of the metric (by absolute value when `signed`).
    signed : bool
        Whether the sign carries meaning (mean_bias, mean_difference).
    floor_method : str or None
        ``"analytic"``, ``"monte_carlo"`` or None when there is no floor.
    """

    name: str
    value: float
    params: dict = field(default_factory=dict)
    noise_floor: float | None = None
    mask_pixels: int = 0
    lower_is_better: bool = True
    signed: bool = False
    floor_method: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready dict: plain Python types, infinities as ``"inf"`` / ``"-inf"``."""
        return {
            "name": self.name,
            "value": _json_value(self.value),
            "params": _json_value(dict(self.params)),
            "noise_floor": None if self.noise_floor is None else _json_value(self.noise_floor),
            "mask_pixels": int(self.mask_pixels),
            "lower_is_better": bool(self.lower_is_better),
            "signed": bool(self.signed),
            "floor_method": self.floor_method,
        }

    @classmethod
    def from_dict(cls, data: dict) -> "MetricResult":
        """Inverse of :meth:`to_dict` (``"inf"`` strings become floats again)."""
        floor = data.get("noise_floor")
        return cls(
            name=data["name"],
            value=float(_from_json(data["value"])),
            params={k: _from_json(v) for k, v in data.get("params", {}).items()},
            noise_floor=None if floor is None else float(_from_json(floor)),
            mask_pixels=int(data.get("mask_pixels", 0)),
            lower_is_better=bool(data.get("lower_is_better", True)),
            signed=bool(data.get("signed", False)),
            floor_method=data.get("floor_method"),
        )
