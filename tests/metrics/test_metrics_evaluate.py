"""Registry, MetricResult JSON encoding and the evaluate() convenience."""

import json
import math

import numpy as np
import pytest

import metrics
from metrics import MetricInputError, MetricResult

ALL = ("mse", "rmse", "relmse", "psnr", "ssim", "flip_hdr", "flip_ldr", "mean_bias", "mean_difference")


def test_registry_names_and_directions():
    assert set(metrics.METRICS) == set(ALL)
    assert set(metrics.LOWER_IS_BETTER) == set(ALL)
    assert metrics.LOWER_IS_BETTER["psnr"] is False and metrics.LOWER_IS_BETTER["ssim"] is False
    assert all(metrics.LOWER_IS_BETTER[n] for n in ALL if n not in ("psnr", "ssim"))
    assert metrics.SIGNED_METRICS == {"mean_bias", "mean_difference"}
    assert set(metrics.DEFAULT_METRICS) <= set(ALL)
    assert metrics.check_metric_names(["rmse", "ssim"]) == ("rmse", "ssim")
    with pytest.raises(MetricInputError, match=r"unknown metric\(s\) 'flip'.*known metrics are"):
        metrics.check_metric_names(["rmse", "flip"])
    with pytest.raises(MetricInputError, match=r"unknown metric 'rmsee'"):
        metrics.get_metric("rmsee")


def test_within_threshold_follows_direction():
    assert metrics.within_threshold("rmse", 0.01, 0.02)
    assert not metrics.within_threshold("rmse", 0.03, 0.02)
    assert metrics.within_threshold("psnr", 40.0, 35.0)
    assert not metrics.within_threshold("ssim", 0.9, 0.95)
    assert metrics.within_threshold("mean_bias", -0.01, 0.02)
    assert not metrics.within_threshold("mean_bias", -0.03, 0.02)


def test_metric_result_json_round_trip():
    r = MetricResult(name="psnr", value=math.inf, params={"peak": np.float64(2.0), "shape": (3, 4)},
                     noise_floor=41.5, mask_pixels=np.int64(12), lower_is_better=False)
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)  # strict JSON: no Infinity tokens
    assert d["value"] == "inf" and d["params"] == {"peak": 2.0, "shape": [3, 4]}
    back = MetricResult.from_dict(json.loads(text))
    assert back.value == math.inf and back.noise_floor == 41.5 and back.mask_pixels == 12
    assert MetricResult(name="rmse", value=0.1).to_dict()["noise_floor"] is None
    with pytest.raises(Exception):
        r.value = 1.0  # frozen


def test_evaluate_computes_each_metric_with_its_floor(rng):
    ref = rng.uniform(0.0, 1.0, size=(24, 24, 3))
    var = np.full(ref.shape, 1e-4)
    test = np.clip(ref + rng.normal(0, 0.02, ref.shape), 0, 1)
    names = ALL
    results = metrics.evaluate(ref, var, test, metrics=names,
                               options={"relmse": {"eps": 1e-3}, "flip_hdr": {"ppd": 40.0}})
    by = {r.name: r for r in results}
    assert [r.name for r in results] == list(names)
    assert by["rmse"].value == metrics.rmse(ref, test)
    assert by["rmse"].noise_floor == pytest.approx(1e-2, rel=1e-12)  # sqrt(mean(var)) by hand
    assert by["relmse"].params == {"eps": 1e-3}
    assert by["relmse"].value == metrics.relmse(ref, test, eps=1e-3)
    assert by["psnr"].params["peak"] == ref.max()
    assert by["ssim"].params["data_range"] == ref.max() - ref.min() and by["ssim"].params["win_size"] == 7
    fp = by["flip_hdr"].params
    assert (fp["ppd"], fp["start_exposure"], fp["stop_exposure"], fp["num_exposures"]) == (
        40.0, metrics.HDR_START_EXPOSURE, metrics.HDR_STOP_EXPOSURE, metrics.HDR_NUM_EXPOSURES)
    assert by["flip_hdr"].value == metrics.flip_hdr(ref, test, ppd=40.0)
    assert by["flip_hdr"].floor_method == "monte_carlo" and by["rmse"].floor_method == "analytic"
    assert all(r.mask_pixels == 24 * 24 for r in results)
    assert by["mean_bias"].signed and not by["rmse"].signed
    json.dumps([r.to_dict() for r in results], allow_nan=False)
    # Deterministic: the Monte Carlo floors repeat exactly.
    again = metrics.evaluate(ref, var, test, metrics=("ssim", "flip_ldr"))
    assert [r.noise_floor for r in again] == [by["ssim"].noise_floor, by["flip_ldr"].noise_floor]


def test_evaluate_with_mask_and_without_variance(rng):
    ref = rng.uniform(0.1, 1.0, size=(16, 16))
    mask = np.zeros((16, 16), bool)
    mask[4:9, 4:9] = True
    (r,) = metrics.evaluate(ref, None, ref * 1.1, metrics=("rmse",), mask=mask)
    assert r.noise_floor is None and r.floor_method is None and r.mask_pixels == 25
    assert r.value == pytest.approx(0.1 * np.sqrt(np.mean(ref[mask] ** 2)), rel=1e-12)


def test_evaluate_refuses_unknown_names_and_options_before_work(rng):
    ref = rng.uniform(0, 1, size=(8, 8))
    with pytest.raises(MetricInputError, match="unknown metric"):
        metrics.evaluate(ref, None, ref, metrics=("rmse", "lpips"))
    with pytest.raises(MetricInputError, match=r"unknown option\(s\) \['epsilon'\] for metric 'relmse'"):
        metrics.evaluate(ref, None, ref, metrics=("relmse",), options={"relmse": {"epsilon": 1}})
    with pytest.raises(MetricInputError, match="unknown metric"):
        metrics.evaluate(ref, None, ref, metrics=("rmse",), options={"nope": {}})
