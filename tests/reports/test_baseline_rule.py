"""The regression rule of ``ssgi report --baseline`` (reports/baseline.py) on records made by
hand: which metrics it compares when the two references are other draws."""
from __future__ import annotations

import copy

import pytest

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


def test_the_baselines_own_noise_is_allowed_for_across_draws():
    """cornell's direct light, the renderer unchanged, a baseline at 8 spp and a run at 256:
    relMSE 0.002722 -> 0.002881 had been a regression against 3 of the new floor (4.5e-5)
    while the baseline's own floor was 3.9e-4."""
    base = _report(8, 0.0, 0.99, 0.0)
    now = _report(256, 0.0, 0.99, 0.0)
    for rec, value, floor in ((base, 0.002722, 3.9e-4), (now, 0.002881, 4.5e-5)):
        rec["comparisons"][0]["metrics"] = [{"name": "relmse", "value": value,
                                             "noise_floor": floor}]
    assert compare_to_baseline(now, base) == []
    delta = now["comparisons"][0]["baseline_delta"]["relmse"]
    assert delta["limit"] == pytest.approx(3.0 * (3.9e-4 ** 2 + 4.5e-5 ** 2) ** 0.5, rel=1e-12)
    # the same draw keeps the new floor alone: the noise is the same image's
    same = _report(8, 0.0, 0.99, 0.0)
    same["comparisons"][0]["metrics"] = [{"name": "relmse", "value": 0.0040,
                                          "noise_floor": 4.5e-5}]
    assert [r["metric"] for r in compare_to_baseline(same, base)] == ["relmse"]


def test_a_change_within_float_rounding_of_an_exact_zero_is_not_a_regression():
    """furnace's SSDO has an RMSE of 0 and a floor of 0: another driver's rounding (1e-9) had
    been a regression with a limit of 0."""
    base, now = _report(64, 0.0, 0.99, 0.0), _report(64, 1e-9, 0.99, 0.0)
    assert compare_to_baseline(now, base) == []
    assert compare_to_baseline(_report(64, 1e-5, 0.99, 0.0), base)[0]["metric"] == "rmse"


def test_the_visible_and_screen_layers_are_compared_as_the_reference_is():
    """The algorithm's own error (against the screen-bound layer) doubled, and the report said
    "No regressions": only the metrics against the reference were compared."""
    def layered(screen_rmse):
        rep = _report(64, 0.010, 0.99, 0.001)
        rec = rep["comparisons"][0]
        rec["visible"] = {"layer": "indirect1.diffuse.visible",
                          "metrics": [{"name": "rmse", "value": 0.02, "noise_floor": 0.001}]}
        rec["budget"] = {"algorithm_metrics": [{"name": "rmse", "value": screen_rmse,
                                                "noise_floor": 0.001}]}
        return rep
    base, now = layered(0.010), layered(0.020)
    (r,) = compare_to_baseline(now, base)
    assert (r["metric"], r["against"], r["old"], r["new"]) == ("rmse", "screen", 0.010, 0.020)
    deltas = now["comparisons"][0]["baseline_delta"]
    assert set(deltas) == {"rmse", "ssim", "rmse vs visible", "rmse vs screen"}
    from reports.views import problems
    (p,) = problems({**now, "regressions": [r]})
    assert p["text"].startswith("regression: furnace ssao rmse against the screen-bound layer ")
    # a null layer (which the schema allows) is the reference's, as `ssgi check` reads it
    (p,) = problems({**now, "regressions": [{**r, "against": None}]})
    assert p["text"].startswith("regression: furnace ssao rmse 0.01 -> 0.02 (")
    # a baseline from before the layers were recorded compares what it holds
    del base["comparisons"][0]["budget"]
    assert compare_to_baseline(layered(0.020), base) == []
