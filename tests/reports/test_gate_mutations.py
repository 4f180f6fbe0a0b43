"""Mutations through the product: for each fault of :mod:`tests.reports.mutations`, a real
``ssgi report`` of the fault's scene with the fault installed, then ``ssgi check`` with the
shipped thresholds (``--only-present``: the report holds that one scene). Each must fail, on a
bound of the comparison the fault is in; the unmodified renderer passes the same bounds
(tests/reports/test_shipped_gate.py, on the whole library's report)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from reports import schema, thresholds
from tests.helpers import REPO, run_ssgi

from .mutations import MUTATIONS

SHIPPED = thresholds.load(thresholds.DEFAULT_FILE)


def mutant_report(name: str, out) -> subprocess.CompletedProcess:
    m = MUTATIONS[name]
    return subprocess.run([sys.executable, "-m", "tests.reports.mutant_cli", name, "report",
                           m.scene, "--out", str(out)], cwd=REPO, capture_output=True,
                          text=True, timeout=600)


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_mutation_fails_the_shipped_gate(name, tmp_path):
    m = MUTATIONS[name]
    made = mutant_report(name, tmp_path)
    # 0, or 1 when the fault made a comparison's output unusable (non-finite, a GL error).
    assert made.returncode in (0, 1), made.stderr
    rep = schema.load(tmp_path / "report.json")
    r = run_ssgi("check", "--report", str(tmp_path / "report.json"), "--only-present")
    assert r.code == 1, f"{name} ({m.why}) passed the shipped gate:\n{r.stdout[-2000:]}"
    own = [b for b in SHIPPED if (b.scene, b.method) == (m.scene, m.method)]
    failed = [o for o in thresholds.judge(own, rep) if not o.passed]
    assert failed, f"{name} failed the gate, but not on {m.scene} {m.method}"
    # The margin by which the fault is caught: its worst value over the bound.
    worst = max(failed, key=lambda o: 0 if o.value is None else
                abs(o.value) / max(abs(o.bound.max if o.bound.max is not None else o.bound.min), 1e-30))
    print(f"{name}: {len(failed)} of {len(own)} {m.scene} {m.method} bounds fail; "
          f"worst {worst.message}")
