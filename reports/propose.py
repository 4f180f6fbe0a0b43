"""``ssgi check --propose``: bounds measured from a report, each of which fails every broken
output (:mod:`reports.nulls`) that its metric puts farther from the truth than the method.

The renderer is deterministic and the references are seeded, so the measured values reproduce
exactly on one machine; the margins cover what may legitimately move them: another GL driver's
rounding and sampling (``REL_MARGIN``), a reference re-rendered with another seed or spp
(``FLOOR_MARGIN`` noise floors). A margin that would let a null output (:mod:`reports.nulls`)
pass is cut to halfway between the measured value and the nearest null; where even that leaves
less than ``MIN_MARGIN`` of room, the metric cannot tell that null from the method and the bound
is not written (the file lists it, with the numbers, in a comment).
"""
from __future__ import annotations

import metrics

from . import nulls
from .schema import ReportError
from .thresholds import (ABS_MARGIN, AGAINST, FLOOR_MARGIN, MIN_MARGIN, THRESHOLDS_VERSION,
                         _metrics_of, least_room)

# HDR-FLIP is not gated: its nulls are not measured (see reports.nulls), so a FLIP bound could
# never be shown to fail a broken output. SSIM and PSNR restate what RMSE gates.
GATED_METRICS = ("rmse", "relmse", "mean_bias")
REL_MARGIN = 0.25


def propose(report: dict, *, source: str, metrics_to_gate=GATED_METRICS) -> str:
    """A thresholds file (TOML text): one bound per comparison and gated metric that can fail
    every broken output of that comparison."""
    import tomli_w

    bounds, dropped = [], []
    for c in sorted(report["comparisons"], key=lambda c: (c["scene"], c["method"])):
        if c.get("error"):
            continue
        if not isinstance(c.get("nulls"), dict):
            raise ReportError(f"{c['scene']} {c['method']}: the report has no null outputs; "
                              "bounds proposed without them could pass a broken output "
                              "(re-run ssgi report)")
        for against in AGAINST:
            kept, lost = _proposed(c, against, source, metrics_to_gate)
            bounds += kept
            dropped += lost
    header = (
        "# ssgi check bounds: one per scene x method x metric, each with its reason.\n"
        "# Proposed by `ssgi check --propose` from a measured `make report`, then reviewed.\n"
        "# Policy: the renderer is deterministic and references are seeded, so the measured\n"
        "# values reproduce exactly on one machine. A bound is the measured value plus the larger\n"
        f"# of {REL_MARGIN:.0%} (other GL drivers, legitimate small changes) and {FLOOR_MARGIN:g} noise\n"
        "# floors (a reference re-rendered with another seed), cut to halfway to the nearest\n"
        "# broken output (black, 0.5x, 2x, shifted, effect off) so that every bound fails\n"
        "# each one its metric puts farther from the truth than the method; where that leaves\n"
        f"# less than {MIN_MARGIN:.0%} (or {FLOOR_MARGIN:g} noise floors) of room the bound is left out.\n"
        "# tests/reports/test_shipped_gate.py and test_gate_mutations.py prove both.\n")
    if dropped:
        header += "#\n# Not gated (a broken output is within the margin of the measured value):\n"
        header += "".join(f"#   {line}\n" for line in dropped)
    return header + tomli_w.dumps({"version": THRESHOLDS_VERSION, "bound": bounds})


def _nearest_null(c: dict, against: str, metric: str, value: float) -> tuple[str, float] | None:
    """The broken output whose ``metric`` (error form) lies closest above the method's
    ``value``. One at or below it is closer to the truth than the method itself: no upper
    bound the method passes can fail it, and the other metrics must (see :func:`better_nulls`)."""
    best = None
    for name, e in _null_errors(c, against, metric):
        if e > value and (best is None or e < best[1]):
            best = (name, e)
    return best


def _null_errors(c: dict, against: str, metric: str):
    want = nulls.required(metric)
    for name, null in c["nulls"].items():
        if null.get("equals_output") or name not in want:
            continue
        v = (null.get(against) or {}).get(metric)
        if v is not None:
            yield name, metrics.error_form(metric, v)


def better_nulls(c: dict, against: str, metric: str, value: float) -> list[str]:
    """The broken outputs at least as close to the truth as the method, by ``metric``."""
    return sorted(name for name, e in _null_errors(c, against, metric) if e <= value)


def _proposed(c: dict, against: str, source: str, metrics_to_gate) -> tuple[list, list]:
    kept, dropped = [], []
    vs = {"reference": "", "visible": " against the visible part",
          "screen": " against the screen-bound layer"}[against]
    for m in _metrics_of(c, against):
        if m["name"] not in metrics_to_gate:
            continue
        r = metrics.MetricResult.from_dict(m)
        value = abs(r.value) if r.signed else r.value
        floor = abs(r.noise_floor or 0.0)
        room = max(value * REL_MARGIN, FLOOR_MARGIN * floor, ABS_MARGIN)
        bound = max(value + room, 2.0 * floor * 1.05)
        why = f"+{REL_MARGIN:.0%}, +{FLOOR_MARGIN:g} floors, +{ABS_MARGIN:g}"
        near = _nearest_null(c, against, r.name, value)
        label = f"{c['scene']} {c['method']} {r.name}{vs}"
        if near is not None and bound >= near[1]:
            bound = value + (near[1] - value) / 2
            why = f"halfway to the {near[0]} output's {near[1]:.4g}"
            if bound - value < least_room(value, floor):
                dropped.append(f"{label}: measured {value:.4g}, a {near[0]} output gives "
                               f"{near[1]:.4g}")
                continue
        limit = metrics.VACUOUS_MAX.get(r.name, (float("inf"), ""))[0]
        if bound >= limit:
            dropped.append(f"{label}: measured {value:.4g}, a bound above it reaches {limit:g}")
            continue
        # Rounded down to 4 digits, so rounding never lets the nearest null pass.
        rounded = float(f"{bound:.4g}")
        if rounded > bound:
            rounded = float(f"{bound * (1 - 1e-4):.4g}")
        row = {"scene": c["scene"], "method": c["method"], "metric": r.name}
        if against != "reference":
            row["against"] = against
        row["max"] = rounded
        better = better_nulls(c, against, r.name, value)
        row["reason"] = (f"measured {r.value:.4g}{vs} ({source}); noise floor {floor:.3g}; "
                         f"bound = {why}" + (f"; the method is no closer to the truth than a "
                                             f"{', '.join(better)} output by this metric"
                                             if better else ""))
        kept.append(row)
    return kept, dropped
