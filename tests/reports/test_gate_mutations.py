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

from .gate_report import gate_report
from .mutations import MUTATIONS

SHIPPED = thresholds.load(thresholds.DEFAULT_FILE)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The unmodified renderer's report of the library (the one CI's gate judged)."""
    return gate_report(tmp_path_factory.mktemp("clean"))[1]


def mutant_report(name: str, out) -> subprocess.CompletedProcess:
    m = MUTATIONS[name]
    return subprocess.run([sys.executable, "-m", "tests.reports.mutant_cli", name, "report",
                           m.scene, "--out", str(out)], cwd=REPO, capture_output=True,
                          text=True, timeout=600)


GATED = sorted(n for n, m in MUTATIONS.items() if m.caught_by is None)
ELSEWHERE = sorted(n for n, m in MUTATIONS.items() if m.caught_by is not None)


@pytest.mark.parametrize("name", GATED)
def test_mutation_fails_the_shipped_gate(name, tmp_path, clean):
    m = MUTATIONS[name]
    made = mutant_report(name, tmp_path)
    # 0, or 1 when the fault made a comparison's output unusable (non-finite, a GL error).
    assert made.returncode in (0, 1), made.stderr
    rep = schema.load(tmp_path / "report.json")
    # The fault's comparison rendered and was measured: a mutation that breaks the shader's
    # compile would fail its bounds for want of values, catching nothing of the gate's margins.
    rec = next(c for c in rep["comparisons"] if (c["scene"], c["method"]) == (m.scene, m.method))
    assert not rec.get("error"), f"{name}: {rec['error']}"
    r = run_ssgi("check", "--report", str(tmp_path / "report.json"), "--only-present")
    assert r.code == 1, f"{name} ({m.why}) passed the shipped gate:\n{r.stdout[-2000:]}"
    own = [b for b in SHIPPED if (b.scene, b.method) == (m.scene, m.method)]
    failed = [o for o in thresholds.judge(own, rep) if not o.passed]
    assert failed and all(o.value is not None for o in failed), \
        f"{name} failed the gate, but not on a measured value of {m.scene} {m.method}"
    # The bounds that catch the fault hold for the unmodified renderer: caught by the fault.
    again = thresholds.judge([o.bound for o in failed], clean)
    assert all(o.passed for o in again), [o.message for o in again if not o.passed]
    # The margin by which the fault is caught: its worst value over the bound.
    worst = max(failed, key=lambda o: 0 if o.value is None else
                abs(o.value) / max(abs(o.bound.max if o.bound.max is not None else o.bound.min), 1e-30))
    print(f"{name}: {len(failed)} of {len(own)} {m.scene} {m.method} bounds fail; "
          f"worst {worst.message}")


@pytest.mark.parametrize("name", ELSEWHERE)
def test_mutation_the_gate_cannot_see_fails_its_own_test(name, tmp_path):
    """Every fault is caught by something: one too small for the image gate's margins fails the
    test named for it, run with the fault installed (and that test passes without it, in the
    suite itself)."""
    m = MUTATIONS[name]
    code = ("import sys\nfrom tests.reports.mutations import apply\n"
            f"applied = apply({name!r})\nimport pytest\n"
            f"code = pytest.main(['-q', '-p', 'no:cacheprovider', {m.caught_by!r}])\n"
            "sys.exit(3 if not applied['count'] else code)\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 1, f"{name}: {m.caught_by} did not fail (exit {r.returncode}):\n" \
                              + r.stdout[-1500:]
    # ... on its assertion, not on a mutated shader that no longer compiles.
    assert "Compiler failed" not in r.stdout and "moderngl.Error" not in r.stdout, r.stdout[-1500:]
