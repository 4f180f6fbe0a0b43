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
                 spp=None, repeats: int = 1, footprint: str | None = None) -> dict:
        """``footprint``: the reference's, ``"centre"`` (default) or ``"area"``, as for
        :func:`reports.compare.compare`."""
        from reports.compare import compare
        from scenes import parse_resolution

        resolution = parse_resolution(str(res)) if res is not None else None
        return compare(scene, method, resolution=resolution, settings=settings,
                       scene_params=scene_params, spp=spp, cache_dir=self.cache_dir,
                       repeats=repeats, warmup=0, footprint=footprint).record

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
        """Fail the test (with the numbers) when the metric is outside the bound, judged by
        ``ssgi check``'s own code: ``max`` for lower-is-better metrics, ``min`` for higher-is-
        better ones (psnr, ssim), signed metrics (mean_bias) by their absolute value, and a
        bound the reference's noise floor reaches fails as too noisy to judge."""
        import metrics

        metrics.get_metric(metric)  # an unknown name is refused with the known ones
        lower = metrics.LOWER_IS_BETTER[metric]
        want, given = ("max", max) if lower else ("min", min)
        other = min if lower else max
        if given is None or other is not None:
            raise ValueError(f"metric {metric!r} takes {want}= "
                             f"({'lower' if lower else 'higher'} is better)")
        problem = metrics.bound_problem(metric, want, given)
        if problem:
            raise ValueError(f"the bound cannot judge anything: {problem}")
        v = self.value(record, metric)
        from reports import thresholds

        bound = thresholds.Bound(scene=record["scene"], method=record["method"], metric=metric,
                                 reason="ssgi_compare.require", **{want: float(given)})
        outcome, = thresholds.judge([bound], {"comparisons": [record]})
        if not outcome.passed:
            shown = f"|{metric}| = {abs(v):.5g}" if metric in metrics.SIGNED_METRICS else \
                f"{metric} = {v:.5g}"
            noisy = "too noisy" in outcome.message
            op = ">" if lower else "<"
            pytest.fail(f"{record['scene']} {record['method']} {shown} "
                        + (outcome.message.split(": ", 1)[1] if noisy else f"{op} {given:g}"),
                        pytrace=False)
        return v


@pytest.fixture
def ssgi_compare() -> Comparer:
    """Compare a method with its ground truth; see :class:`Comparer`."""
    return Comparer()
