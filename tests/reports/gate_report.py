"""The report the shipped gate judges: the one ``make test`` made before the tests ran (named by
``$SSGI_GATE_REPORT``), or, when that is absent or stale, a fresh ``ssgi report`` of the whole
library at its default settings, exactly as CI makes it."""
from __future__ import annotations

import os
from pathlib import Path

from reports import schema
from tests.helpers import run_ssgi

GATE_REPORT_ENV = "SSGI_GATE_REPORT"


def library_pairs() -> dict[tuple[str, str], tuple[str, int]]:
    """(scene, method) -> (the scene's content hash, the samples a report at default settings
    renders its centre reference with: the product's own choice, the sample plan's or the
    default), for every built-in comparison."""
    import scenes
    from groundtruth.render import settings
    from renderer import registry
    from reports.compare import FOOTPRINT, applicable

    out = {}
    for name in scenes.registry.names():
        loaded = scenes.load(name)
        for method in applicable(loaded):
            spp = settings(loaded, registry.get(method).component, footprint=FOOTPRINT).spp
            out[(name, method)] = (loaded.content_hash, spp)
    return out


def is_current(report: dict) -> bool:
    """Every built-in comparison present, of today's scene files and sample plan, none failed,
    nulls measured."""
    have = {(c["scene"], c["method"]): c for c in report["comparisons"]}
    want = library_pairs()
    return set(have) == set(want) and all(
        have[k].get("scene_hash") == h and not have[k].get("error")
        and isinstance(have[k].get("nulls"), dict) and have[k]["reference"].get("spp") == spp
        for k, (h, spp) in want.items())


def gate_report(tmp_dir: Path) -> tuple[Path, dict]:
    named = os.environ.get(GATE_REPORT_ENV)
    if named and Path(named).is_file():
        report = schema.load(Path(named))
        if is_current(report):
            return Path(named), report
    out = tmp_dir / "gate-report"
    r = run_ssgi("report", "--out", str(out))
    assert r.code == 0, r.stderr
    return out / "report.json", schema.load(out / "report.json")
