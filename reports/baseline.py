"""Deltas against a baseline report, and which of them are significant regressions.

A change counts as a regression when the error (in the metric's error form, see
:func:`metrics.error_form`) grows by more than both ``REL_TOLERANCE`` of the baseline value and
``FLOOR_MARGIN`` noise floors: smaller moves are within what the references' own Monte Carlo
noise and the tolerance allow.
"""
from __future__ import annotations

import metrics

from .schema import find

REL_TOLERANCE = 0.05  # 5 % relative growth of an error is the smallest change we flag
FLOOR_MARGIN = 3.0  # and it must exceed three noise floors


def _error(m: dict) -> float:
    r = metrics.MetricResult.from_dict(m)
    return metrics.error_form(r.name, r.value)


def compare_to_baseline(report: dict, baseline: dict) -> list[dict]:
    """Fill each comparison's ``baseline_delta`` and return the significant regressions."""
    regressions = []
    for c in report["comparisons"]:
        old = find(baseline, c["scene"], c["method"])
        c["baseline_delta"] = None
        if old is None:
            continue
        old_metrics = {m["name"]: m for m in old["metrics"]}
        deltas = {}
        for m in c["metrics"]:
            if m["name"] not in old_metrics:
                continue
            new_e, old_e = _error(m), _error(old_metrics[m["name"]])
            floor = m.get("noise_floor")
            floor_e = 0.0 if floor is None else abs(metrics.error_form(
                m["name"], float(metrics.MetricResult.from_dict(m).noise_floor)))
            if m["name"] in ("psnr", "ssim"):
                floor_e = 0.0  # their error forms do not scale with a floor value
            limit = max(REL_TOLERANCE * abs(old_e), FLOOR_MARGIN * floor_e)
            significant = (new_e - old_e) > limit
            deltas[m["name"]] = {"old": old_e, "new": new_e, "delta": new_e - old_e,
                                 "limit": limit, "regression": significant}
            if significant:
                regressions.append({"scene": c["scene"], "method": c["method"],
                                    "metric": m["name"], **deltas[m["name"]]})
        c["baseline_delta"] = deltas
    return regressions
