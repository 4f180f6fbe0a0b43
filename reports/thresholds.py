"""CI gates: per scene x method x metric bounds, each with a written reason.

File format (TOML)::

    version = 1
    [[bound]]
    scene = "cornell"          # a built-in scene (or a scene present in the report)
    method = "ssdo"
    metric = "relmse"          # a name from metrics.METRICS
    against = "visible"        # optional: "reference" (default) or "visible", the part of the
                               # reference a screen-space method could see (its own error)
    max = 0.12                 # or min = ... for higher-is-better metrics (psnr, ssim)
    reason = "measured 0.081 (ssgi compare cornell --method ssdo); 1.5x margin"

A bound is judged on the metric's value; it also fails when the reference's noise floor (times
``NOISE_MARGIN``) reaches the bound, since a result can never be judged below its floor.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import metrics
from scenes.registry import METHODS, names as scene_names

from .schema import ReportError, find, read_user_file

THRESHOLDS_VERSION = 1
NOISE_MARGIN = 2.0  # a bound must sit at least this many noise floors above zero error
DEFAULT_FILE = Path(__file__).parent / "thresholds.toml"
_KEYS = {"scene", "method", "metric", "against", "max", "min", "reason"}
AGAINST = ("reference", "visible")


@dataclass(frozen=True)
class Bound:
    scene: str
    method: str
    metric: str
    reason: str
    max: float | None = None
    min: float | None = None
    against: str = "reference"

    @property
    def label(self) -> str:
        op = f"<= {self.max:g}" if self.max is not None else f">= {self.min:g}"
        vs = " vs visible" if self.against == "visible" else ""
        return f"{self.scene} {self.method} {self.metric}{vs} {op}"


def load(path: Path) -> list[Bound]:
    path = Path(path)
    text = read_user_file(path, "thresholds file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ReportError(f"{path}: malformed TOML: {exc}") from None
    if data.get("version") != THRESHOLDS_VERSION:
        raise ReportError(f"{path}: version must be {THRESHOLDS_VERSION}; got {data.get('version')!r}")
    bounds = []
    known_scenes = set(scene_names())
    for i, b in enumerate(data.get("bound", []), 1):
        where = f"{path}: bound {i}"
        extra = set(b) - _KEYS
        if extra:
            raise ReportError(f"{where}: unknown key {sorted(extra)[0]!r} (known: {', '.join(sorted(_KEYS))})")
        for key in ("scene", "method", "metric", "reason"):
            if not isinstance(b.get(key), str) or not b[key].strip():
                raise ReportError(f"{where}: {key!r} must be a non-empty string")
        if b["scene"] not in known_scenes:
            raise ReportError(f"{where}: unknown scene {b['scene']!r}")
        if b["method"] not in METHODS:
            raise ReportError(f"{where}: unknown method {b['method']!r} (known: {', '.join(METHODS)})")
        if b["metric"] not in metrics.METRICS:
            raise ReportError(f"{where}: unknown metric {b['metric']!r} "
                              f"(known: {', '.join(metrics.METRICS)})")
        against = b.get("against", "reference")
        if against not in AGAINST:
            raise ReportError(f"{where}: 'against' must be one of {', '.join(AGAINST)}; "
                              f"got {against!r}")
        lower = metrics.LOWER_IS_BETTER[b["metric"]]
        want = "max" if lower else "min"
        if want not in b or ("min" if lower else "max") in b:
            raise ReportError(f"{where}: metric {b['metric']!r} takes {want!r} "
                              f"({'lower' if lower else 'higher'} is better)")
        value = b[want]
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ReportError(f"{where}: {want} must be a finite number; got {value!r}")
        bounds.append(Bound(scene=b["scene"], method=b["method"], metric=b["metric"],
                            reason=b["reason"], against=against, **{want: float(value)}))
    if not bounds:
        raise ReportError(f"{path}: no [[bound]] entries")
    return bounds


@dataclass
class Outcome:
    bound: Bound
    passed: bool
    value: float | None
    message: str


def _metrics_of(record: dict, against: str) -> list[dict]:
    if against == "visible":
        return (record.get("visible") or {}).get("metrics", [])
    return record["metrics"]


def judge(bounds: list[Bound], report: dict) -> list[Outcome]:
    outcomes = []
    for b in bounds:
        rec = find(report, b.scene, b.method)
        m = None if rec is None else next((x for x in _metrics_of(rec, b.against)
                                           if x["name"] == b.metric), None)
        if m is None:
            outcomes.append(Outcome(b, False, None, f"{b.label}: not in the report"))
            continue
        r = metrics.MetricResult.from_dict(m)
        limit = b.max if b.max is not None else b.min
        if r.noise_floor and b.metric not in ("psnr", "ssim"):
            floor_e = metrics.error_form(b.metric, r.noise_floor)
            if NOISE_MARGIN * abs(floor_e) >= abs(metrics.error_form(b.metric, limit)):
                outcomes.append(Outcome(b, False, r.value, (
                    f"{b.label}: reference too noisy to judge (noise floor {r.noise_floor:.4g} "
                    f"x {NOISE_MARGIN:g} reaches the bound); render it with more spp")))
                continue
        ok = metrics.within_threshold(b.metric, r.value, limit)
        outcomes.append(Outcome(b, ok, r.value,
                                f"{b.label}: {'ok' if ok else 'FAILED'} (value {r.value:.4g})"))
    return outcomes


# Proposing bounds from a measured report. The renderer is deterministic and the references are
# seeded, so the measured values reproduce exactly on one machine; the margins cover what may
# legitimately move them: another GL driver's rounding and sampling (REL_MARGIN), and a
# reference re-rendered with another seed or spp (FLOOR_MARGIN noise floors).
GATED_METRICS = ("rmse", "relmse", "flip_hdr", "mean_bias")
REL_MARGIN = 0.25
FLOOR_MARGIN = 3.0
# A method that must give exactly zero (SSDO on the convex furnace sphere) may still differ by
# float rounding on another driver.
ABS_MARGIN = 1e-6


def propose(report: dict, *, source: str, metrics_to_gate=GATED_METRICS) -> str:
    """A thresholds file (TOML text) with one bound per comparison and gated metric."""
    import tomli_w

    bounds = []
    for c in sorted(report["comparisons"], key=lambda c: (c["scene"], c["method"])):
        if c.get("error"):
            continue
        for against in AGAINST:
            bounds += _proposed(c, against, source, metrics_to_gate)
    header = (
        "# ssgi check bounds: one per scene x method x metric, each with its reason.\n"
        "# Proposed by `ssgi check --propose` from a measured `make report`, then reviewed.\n"
        "# Policy: the renderer is deterministic and references are seeded, so the measured\n"
        "# values reproduce exactly on one machine. A bound is the measured value plus the larger\n"
        f"# of {REL_MARGIN:.0%} (other GL drivers, legitimate small changes) and {FLOOR_MARGIN:g} noise\n"
        "# floors (a reference re-rendered with another seed). Mutation tests\n"
        "# (tests/reports/test_mutations.py) prove the bounds catch real faults.\n")
    return header + tomli_w.dumps({"version": THRESHOLDS_VERSION, "bound": bounds})


def _proposed(c: dict, against: str, source: str, metrics_to_gate) -> list[dict]:
    out = []
    vs = " against the visible part" if against == "visible" else ""
    for m in _metrics_of(c, against):
        if m["name"] not in metrics_to_gate:
            continue
        r = metrics.MetricResult.from_dict(m)
        value = abs(r.value) if r.signed else r.value
        floor = abs(r.noise_floor or 0.0)
        bound = max(value * (1 + REL_MARGIN), value + FLOOR_MARGIN * floor,
                    NOISE_MARGIN * floor * 1.05, value + ABS_MARGIN)
        row = {"scene": c["scene"], "method": c["method"], "metric": r.name}
        if against != "reference":
            row["against"] = against
        row["max"] = float(f"{bound:.4g}")
        row["reason"] = (f"measured {r.value:.4g}{vs} ({source}); noise floor {floor:.3g}; "
                         f"bound = max(+{REL_MARGIN:.0%}, +{FLOOR_MARGIN:g} floors, +{ABS_MARGIN:g})")
        out.append(row)
    return out
