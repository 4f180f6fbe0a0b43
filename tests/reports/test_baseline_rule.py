"""The regression rule of ``ssgi report --baseline`` (reports/baseline.py) on records made by
hand: which metrics it compares when the two references are other draws."""
from __future__ import annotations

import copy

from reports.baseline import compare_to_baseline, not_comparable


def _report(spp: int, rmse: float, ssim: float, rmse_floor) -> dict:
    record = {"scene": "furnace", "method": "ssao", "scene_hash": "h" * 64, "settings": {},
              "reference": {"component": "ao", "layer": "ao", "footprint": "centre",
                            "estimator": {"cache_format": 4, "integrator_version": 1},
                            "spp": spp, "seed": 0},
              "metrics": [{"name": "rmse", "value": rmse, "noise_floor": rmse_floor},
                          {"name": "ssim", "value": ssim, "noise_floor": None,
                           "lower_is_better": False}]}
    return {"comparisons": [record], "baseline": {"path": "base.json"}}


def test_a_zero_floor_is_a_floor_across_draws():
    # furnace's AO reference has no variance: at any sample count it is the same image, so a
    # change of its RMSE is the method's. The first form of the rule took a floor of 0 for
    # "no floor" and compared none of furnace's metrics against a baseline at another spp.
    base = _report(64, 0.010, 0.99, 0.0)
    now = _report(128, 0.020, 0.90, 0.0)
    regressions = compare_to_baseline(now, base)
    assert [r["metric"] for r in regressions] == ["rmse"]
    assert now["comparisons"][0]["baseline_not_compared_metrics"] == ["ssim"]
    assert not_comparable(now) == [
        "furnace ssao: ssim not compared (another reference sample count or seed, and no noise "
        "floor to tell its noise from a change)"]


def test_the_same_draw_compares_every_metric():
    base = _report(64, 0.010, 0.99, 0.0)
    now = _report(64, 0.020, 0.90, 0.0)
    regressions = compare_to_baseline(now, base)
    assert sorted(r["metric"] for r in regressions) == ["rmse", "ssim"]
    (ssim,) = [r for r in regressions if r["metric"] == "ssim"]
    assert (ssim["old_value"], ssim["new_value"]) == (0.99, 0.90)  # the metric's own values
    assert not now["comparisons"][0].get("baseline_not_compared_metrics")


def test_no_floor_at_all_is_not_compared_across_draws():
    base = _report(64, 0.010, 0.99, None)
    now = _report(128, 0.020, 0.90, None)
    assert compare_to_baseline(copy.deepcopy(now), base) == []
