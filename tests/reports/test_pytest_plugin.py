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
