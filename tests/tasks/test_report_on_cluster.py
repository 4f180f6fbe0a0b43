"""``ssgi report`` on a real cluster gives the serial run's report (timings aside): an embedded
LocalCluster of two worker processes, and an external ``dask scheduler`` with two
``dask worker`` processes (tests/tasks/conftest.py)."""
from __future__ import annotations

import pytest

from reports import schema
from tests.helpers import run_ssgi

ARGS = ("report", "cornell", "furnace", "--res", "32", "--spp", "16")
pytestmark = pytest.mark.slow


def _report(tmp_path_factory, name, *extra):
    root = tmp_path_factory.mktemp(name)
    r = run_ssgi(*ARGS, "--out", str(root / "out"), *extra,
                 env={"SSGI_CACHE_DIR": str(root / "cache")}, timeout=300)
    assert r.code == 0, r.stderr
    return root


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return _report(tmp_path_factory, "serial")


def _same(a, b):
    ra, rb = (schema.load(x / "out" / "report.json") for x in (a, b))
    assert schema.dumps(schema.stable_view(ra)) == schema.dumps(schema.stable_view(rb))
    entries = {p.name for p in (a / "cache" / "references").glob("*.exr")}
    assert entries == {p.name for p in (b / "cache" / "references").glob("*.exr")}
    assert not list((b / "cache" / "references").glob(".tmp-*"))
    return rb


def test_embedded_local_cluster_report_equals_serial(serial, tmp_path_factory):
    rep = _same(serial, _report(tmp_path_factory, "local", "--workers", "2"))
    assert not any(c["timing"]["reference_cache_hit"] for c in rep["comparisons"])


def test_external_scheduler_report_equals_serial(serial, dask_cluster, tmp_path_factory):
    sched_file, _, worker_cache = dask_cluster
    root = _report(tmp_path_factory, "external", "--scheduler", str(sched_file))
    _same(serial, root)
    assert not worker_cache.exists()  # the workers never touched a cache
