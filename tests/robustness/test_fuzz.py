"""The contract fuzzer in the suite (:mod:`tests.robustness.fuzz`).

CI budget: ``FUZZ_CASES`` cases (default 150) or ``FUZZ_SECONDS`` seconds (default 45) of
cases, whichever ends first, derandomized (the same cases on every run) and stopping at the
first violation, which hypothesis then shrinks to a small case. A longer run::

    SSGI_FUZZ_CASES=2000 SSGI_FUZZ_SECONDS=0 SSGI_FUZZ_SEED=7 \\
        .venv/bin/pytest tests/robustness/test_fuzz.py -s

(``SSGI_FUZZ_SECONDS=0``: no time limit; a seed: other cases than CI's) prints the counts per
exit code; with ``SSGI_FUZZ_COLLECT=FILE`` it records every violation (JSON lines in FILE)
instead of stopping at the first, and fails at the end if there was any;
``SSGI_FUZZ_LOG=FILE`` records every case (label, command line, exit code, stderr).
"""
from __future__ import annotations

import collections
import json
import os
import shutil
import time

import pytest
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from .fuzz import Worker, cases, make_base, run_case

FUZZ_CASES = int(os.environ.get("SSGI_FUZZ_CASES", "150"))
FUZZ_SECONDS = float(os.environ.get("SSGI_FUZZ_SECONDS", "45"))
FUZZ_SEED = os.environ.get("SSGI_FUZZ_SEED")
COLLECT = os.environ.get("SSGI_FUZZ_COLLECT")
LOG = os.environ.get("SSGI_FUZZ_LOG")  # every case's label, exit code and stderr, JSON lines


@pytest.fixture(scope="module")
def fuzz(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    cache = root / "cache"
    state = {"root": root, "cache": cache, "base": make_base(root, cache), "worker": Worker(),
             "n": 0, "codes": collections.Counter(), "violations": 0, "subprocess": 0,
             "end": time.monotonic() + FUZZ_SECONDS if FUZZ_SECONDS > 0 else float("inf")}
    yield state
    state["worker"].stop()
    codes = ", ".join(f"{k}: {v}" for k, v in sorted(state["codes"].items(), key=str))
    print(f"\nfuzz: {state['n']} cases ({state['subprocess']} as subprocesses), exit codes "
          f"{{{codes}}}, {state['violations']} contract violations")


_settings = settings(max_examples=FUZZ_CASES, deadline=None, database=None,
                     derandomize=FUZZ_SEED is None,
                     phases=[Phase.generate] if COLLECT else [Phase.generate, Phase.shrink],
                     suppress_health_check=list(HealthCheck))


def _seeded(f):
    return seed(int(FUZZ_SEED))(f) if FUZZ_SEED is not None else f


@_seeded
@_settings
@given(data=st.data())
def test_every_case_keeps_the_contract(fuzz, data):
    case = data.draw(cases(fuzz["base"]), label="case")  # drawn always: hypothesis replays
    if time.monotonic() > fuzz["end"]:
        return  # the time budget is spent: the remaining examples pass without running
    fuzz["n"] += 1
    d = fuzz["root"] / f"case-{fuzz['n']}"
    result, bad = run_case(case, fuzz["worker"], d, fuzz["cache"])
    fuzz["codes"][result["code"]] += 1
    fuzz["subprocess"] += case.subprocess
    if LOG:
        with open(LOG, "a") as f:
            f.write(json.dumps({"label": case.label, "argv": case.argv, "code": result["code"],
                                "stderr": result["stderr"][-500:], "violations": bad}) + "\n")
    if bad:
        fuzz["violations"] += 1
        record = {"label": case.label, "argv": case.argv,
                  "files": {n: b.decode("latin-1") for n, b in case.files.items()},
                  "code": result["code"], "stderr": result["stderr"][-2000:],
                  "violations": bad, "folder": str(d)}
        if COLLECT:
            with open(COLLECT, "a") as f:
                f.write(json.dumps(record) + "\n")
            return
        pytest.fail(json.dumps(record, indent=1))
    shutil.rmtree(d, ignore_errors=True)


def test_no_violation_was_collected(fuzz):
    """With SSGI_FUZZ_COLLECT the cases record their violations and pass; this fails then."""
    assert fuzz["violations"] == 0, f"{fuzz['violations']} violations, see {COLLECT}"
