"""``ssgi check --propose``: bounds measured from a report, each of which fails every broken
output (:mod:`reports.nulls`) that its metric puts separably farther from the truth than the
method (:func:`reports.thresholds.separable`).

The renderer is deterministic and the references are seeded, so the measured values reproduce
exactly on one machine; the margins cover what may legitimately move them: another GL driver's
rounding and sampling (``REL_MARGIN``), a reference re-rendered with another seed or spp
(``FLOOR_MARGIN`` noise floors). A margin that would let a null output (:mod:`reports.nulls`)
pass is cut to halfway between the measured value and the nearest null it can separate (more
than twice the larger of ``MIN_MARGIN`` and ``FLOOR_MARGIN`` floors away). A bound that an
all-black output of its comparison would pass (the method is no closer to the truth than black
by that metric), or one that would reach a metric's vacuous range (:data:`metrics.VACUOUS_MAX`),
is not written: the file lists it, with the numbers, in a comment. The comparison's other
metrics gate it (``ssgi check`` fails a comparison left with no bound as ungated).
"""
from __future__ import annotations

import math

import metrics

from . import nulls
from .schema import ReportError
from .thresholds import (ABS_MARGIN, AGAINST, FLOOR_MARGIN, MIN_MARGIN, NOISE_MARGIN,
                         THRESHOLDS_VERSION, black_error, least_room, metrics_of,
                         separable)

# HDR-FLIP is not gated: its nulls are not measured (see reports.nulls), so a FLIP bound could
# never be shown to fail a broken output. SSIM and PSNR restate what RMSE gates.
GATED_METRICS = ("rmse", "relmse", "mean_bias")
REL_MARGIN = 0.25


def propose(report: dict, *, source: str, metrics_to_gate=GATED_METRICS) -> str:
    """A thresholds file (TOML text): one bound per comparison and gated metric, unless no
    bound with room on both sides fits below the comparison's nearest broken output."""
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
        "# values reproduce exactly on one machine. A bound is the measured value plus the largest\n"
        f"# of {REL_MARGIN:.0%} (other GL drivers, legitimate small changes), {FLOOR_MARGIN:g} noise floors (a\n"
        f"# reference re-rendered with another seed) and {ABS_MARGIN:g}, and at least {NOISE_MARGIN:g} x 1.05 noise\n"
        "# floors; it is cut to halfway to the nearest broken output (black, 0.5x, 2x, shifted,\n"
        "# effect off) so that every bound fails each one its metric puts separably farther from\n"
        f"# the truth than the method (beyond twice the larger of {MIN_MARGIN:.0%} and {FLOOR_MARGIN:g} noise floors).\n"
        "# A bound that an all-black output would pass, or would fail by less than the larger of\n"
        f"# {MIN_MARGIN:.0%} and {FLOOR_MARGIN:g} noise floors, is left out, and so is one that reaches its metric's\n"
        "# vacuous range. tests/reports/test_shipped_gate.py and test_gate_mutations.py prove\n"
        "# all of this.\n")
    if dropped:
        header += ("#\n# Not gated: a bound with its margins above the measured value would pass an\n"
                   "# all-black output (black no farther from the truth by this metric, or within the\n"
                   "# margins), or would reach the metric's vacuous range:\n")
        header += "".join(f"#   {line}\n" for line in dropped)
    return header + tomli_w.dumps({"version": THRESHOLDS_VERSION, "bound": bounds})


def _round_down(x: float, digits: int = 4) -> float:
    """``x`` rounded *down* to ``digits`` significant digits, so that a bound cut below a broken
    output never rounds back up past it (0.100096 -> 0.1, not 0.1001)."""
    if x <= 0:
        return x
    q = 10.0 ** (math.floor(math.log10(x)) - (digits - 1))
    r = math.floor(x / q) * q
    while r > x:  # x / q may round up in binary
        r -= q
    return float(f"{r:.{digits}g}") if float(f"{r:.{digits}g}") <= x else r


def _nearest_null(c: dict, against: str, metric: str, value: float,
                  floor: float) -> tuple[str, float] | None:
    """The broken output whose ``metric`` (error form) lies closest above the method's
    ``value`` and :func:`reports.thresholds.separable` from it. One at or below the method's
    value is closer to the truth than the method itself, one not separable leaves no room for
    a robust bound in between: this metric cannot separate them, the comparison's other
    metrics must (``ssgi check`` verifies that they do, :func:`reports.thresholds.judge_nulls`)."""
    best = None
    for name, e in _null_errors(c, against, metric):
        if e > value and separable(value, e, floor) and (best is None or e < best[1]):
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


def better_nulls(c: dict, against: str, metric: str, value: float, floor: float) -> list[str]:
    """The broken outputs this metric cannot separate from the method: as close to the truth,
    or not :func:`reports.thresholds.separable` from its value."""
    return sorted(name for name, e in _null_errors(c, against, metric)
                  if e <= value or not separable(value, e, floor))


def _proposed(c: dict, against: str, source: str, metrics_to_gate) -> tuple[list, list]:
    kept, dropped = [], []
    vs = {"reference": "", "visible": " against the visible part",
          "screen": " against the screen-bound layer"}[against]
    for m in metrics_of(c, against):
        if m["name"] not in metrics_to_gate:
            continue
        r = metrics.MetricResult.from_dict(m)
        # by the metric's name, as everywhere else: a report's optional `signed` flag may be
        # absent, and a signed metric's bound on its raw value would fail the method itself
        value = abs(r.value) if r.name in metrics.SIGNED_METRICS else r.value
        floor = abs(r.noise_floor or 0.0)
        room = max(value * REL_MARGIN, FLOOR_MARGIN * floor, ABS_MARGIN)
        bound = max(value + room, NOISE_MARGIN * floor * 1.05)  # judge()'s noise rule
        why = (f"measured + the largest of {REL_MARGIN:.0%}, {FLOOR_MARGIN:g} floors and {ABS_MARGIN:g}"
               if bound == value + room else f"{NOISE_MARGIN:g} x 1.05 floors (judge's noise rule)")
        # a signed metric is bounded by its size: say both (-0.9159 had read 0.9159)
        shown = f"{r.value:.4g}" if r.value == value else f"{r.value:.4g} (size {value:.4g})"
        near = _nearest_null(c, against, r.name, value, floor)
        label = f"{c['scene']} {c['method']} {r.name}{vs}"
        if near is not None and bound > near[1] - least_room(value, floor):
            # Separable means farther than twice the least room: halfway keeps it on both sides
            # (a bound just below a broken output had kept 0.3 % of room from it, where the
            # output of another driver may land on either side).
            bound = value + (near[1] - value) / 2
            why = f"halfway to the {near[0]} output's {near[1]:.4g}"
        limit = metrics.VACUOUS_MAX.get(r.name, (float("inf"), ""))[0]
        if bound >= limit:
            dropped.append(f"{label}: measured {shown}, a bound above it reaches {limit:g}")
            continue
        rounded = _round_down(bound)
        black = black_error(c, against, r.name)
        # The bound keeps its least room from black as it does from the method: black just
        # above it would pass once a reference re-rendered with other samples moved the metric
        # by its floors (cornell's ssgi rmse had been 0.1139 with black at 0.1205, 1.2 floors)
        if black is not None and black - rounded < least_room(value, floor):
            dropped.append(f"{label}: measured {shown}, bound {rounded:.4g}, an all-black "
                           f"output {black:.4g}" + ("" if black <= rounded else
                                                   " (within the margins)"))
            continue
        row = {"scene": c["scene"], "method": c["method"], "metric": r.name}
        if against != "reference":
            row["against"] = against
        row["max"] = rounded
        better = better_nulls(c, against, r.name, value, floor)
        row["reason"] = (f"measured {r.value:.4g}{vs} ({source}); noise floor {floor:.3g}; "
                         f"bound = {why}" + (f"; this metric cannot separate a "
                                             f"{', '.join(better)} output from the method"
                                             if better else ""))
        kept.append(row)
    return kept, dropped
