"""The ``ssgi_compare`` fixture users gate their own work with (installed as a pytest plugin)."""
from __future__ import annotations

import pytest


def test_fixture_returns_the_comparison_record(ssgi_compare, tmp_path, monkeypatch):
    monkeypatch.setenv("SSGI_CACHE_DIR", str(tmp_path))
    rec = ssgi_compare("ao-corner", "ssao", res="32", spp=32)
    assert rec["scene"] == "ao-corner" and rec["method"] == "ssao"
    rmse = ssgi_compare.value(rec, "rmse")
    assert 0 < rmse < 1
    assert ssgi_compare.require(rec, "rmse", max=1.0) == rmse
    with pytest.raises(pytest.fail.Exception, match="ao-corner ssao rmse"):
        ssgi_compare.require(rec, "rmse", max=rmse / 2)
    with pytest.raises(KeyError, match="psnrr"):
        ssgi_compare.value(rec, "psnrr")


def _record(**values) -> dict:
    """A comparison record carrying the given metric values (what ``ssgi compare --json`` has)."""
    import metrics

    return {"scene": "cornell", "method": "ssdo", "metrics": [
        metrics.MetricResult(name=k, value=v, params={}, noise_floor=None, mask_pixels=1,
                             lower_is_better=metrics.LOWER_IS_BETTER[k],
                             signed=k in metrics.SIGNED_METRICS).to_dict()
        for k, v in values.items()]}


def test_require_judges_signed_metrics_by_their_size(ssgi_compare):
    """As ``ssgi check`` does: a bias of -0.9 is 90 % too dark, not "below 0.1"."""
    rec = _record(mean_bias=-0.9)
    with pytest.raises(pytest.fail.Exception, match=r"\|mean_bias\| = 0.9 > 0.1"):
        ssgi_compare.require(rec, "mean_bias", max=0.1)
    assert ssgi_compare.require(rec, "mean_bias", max=0.95) == -0.9
    assert ssgi_compare.require(_record(mean_bias=0.05), "mean_bias", max=0.1) == 0.05
    with pytest.raises(pytest.fail.Exception, match=r"\|mean_bias\| = 0.2 > 0.1"):
        ssgi_compare.require(_record(mean_bias=0.2), "mean_bias", max=0.1)


def test_require_takes_min_for_higher_is_better_metrics(ssgi_compare):
    rec = _record(ssim=0.8, psnr=30.0, rmse=0.1)
    assert ssgi_compare.require(rec, "ssim", min=0.7) == 0.8
    with pytest.raises(pytest.fail.Exception, match="ssim = 0.8 < 0.9"):
        ssgi_compare.require(rec, "ssim", min=0.9)
    with pytest.raises(pytest.fail.Exception, match="psnr = 30 < 31"):
        ssgi_compare.require(rec, "psnr", min=31)
    with pytest.raises(pytest.fail.Exception, match="rmse = 0.1 > 0.05"):
        ssgi_compare.require(rec, "rmse", max=0.05)
    # The wrong direction, or both, is a mistake in the test, not a pass.
    for metric, kw in (("ssim", {"max": 0.9}), ("rmse", {"min": 0.0}),
                       ("rmse", {"max": 1.0, "min": 0.0}), ("mean_bias", {"min": 0.1})):
        with pytest.raises(ValueError, match="takes"):
            ssgi_compare.require(rec if metric != "mean_bias" else _record(mean_bias=0.0),
                                 metric, **kw)


def test_require_refuses_a_bound_nothing_can_fail(ssgi_compare):
    rec = _record(mean_bias=-1.0, relmse=0.99, ssim=0.1)
    for metric, kw in (("mean_bias", {"max": 1.0}), ("relmse", {"max": 1.2}),
                       ("ssim", {"min": -1.0})):
        with pytest.raises(ValueError, match="cannot judge anything"):
            ssgi_compare.require(rec, metric, **kw)


def test_require_refuses_to_judge_below_the_noise_floor(ssgi_compare):
    """As ssgi check: a bound the reference's noise reaches cannot be met honestly."""
    import metrics

    rec = {"scene": "cornell", "method": "ssdo", "metrics": [metrics.MetricResult(
        name="rmse", value=0.01, params={}, noise_floor=0.02, mask_pixels=1,
        lower_is_better=True, signed=False).to_dict()]}
    with pytest.raises(pytest.fail.Exception, match="too noisy"):
        ssgi_compare.require(rec, "rmse", max=0.03)
    assert ssgi_compare.require(rec, "rmse", max=0.05) == 0.01
