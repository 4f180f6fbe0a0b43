"""A pytest entry point so users gate their own renderer changes in their own tests.

Installed as the ``ssgi`` pytest plugin (entry point ``pytest11``)::

    def test_my_ssdo_change(ssgi_compare):
        rec = ssgi_compare("cornell", "ssdo", res="96", settings={"samples": 32})
        ssgi_compare.require(rec, "relmse", max=0.2)

``ssgi_compare`` renders (or loads from cache) the reference components the method needs and
the method itself, and returns the comparison record that ``ssgi compare --json`` prints.
Imports are deferred, so merely having the plugin installed costs nothing.
"""
from __future__ import annotations

import pytest


class Comparer:
    """Callable fixture object: ``(scene, method, **options) -> record``."""

    def __init__(self, cache_dir=None):
        self.cache_dir = cache_dir

    def __call__(self, scene: str, method: str, *, res=None, settings=None, scene_params=None,
                 spp=None, repeats: int = 1) -> dict:
        from reports.compare import compare
        from scenes import parse_resolution

        resolution = parse_resolution(str(res)) if res is not None else None
        return compare(scene, method, resolution=resolution, settings=settings,
                       scene_params=scene_params, spp=spp, cache_dir=self.cache_dir,
                       repeats=repeats, warmup=0).record

    @staticmethod
    def value(record: dict, metric: str) -> float:
        import metrics

        for m in record["metrics"]:
            if m["name"] == metric:
                return metrics.MetricResult.from_dict(m).value
        raise KeyError(f"metric {metric!r} not in the record (has: "
                       f"{', '.join(m['name'] for m in record['metrics'])})")

    def require(self, record: dict, metric: str, *, max: float | None = None,
                min: float | None = None) -> float:
        """Fail the test (with the numbers) when the metric is outside the bound."""
        v = self.value(record, metric)
        where = f"{record['scene']} {record['method']} {metric} = {v:.5g}"
        if max is not None and not v <= max:
            pytest.fail(f"{where} > {max:g}", pytrace=False)
        if min is not None and not v >= min:
            pytest.fail(f"{where} < {min:g}", pytrace=False)
        return v


@pytest.fixture
def ssgi_compare() -> Comparer:
    """Compare a method with its ground truth; see :class:`Comparer`."""
    return Comparer()
