"""Faults: SIGKILL in the middle of a reference render and of a report leaves every existing
file valid and the rerun completes; two reports started together share one cache without
corrupting it and agree on every stable field."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from reports import schema
from tests.helpers import REPO, SSGI

from .conftest import partial_files, valid_cache_entries


def _start(args: list[str], env: dict) -> subprocess.Popen:
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full.update(env)
    return subprocess.Popen([*SSGI, *args], cwd=REPO, env=full, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(predicate, timeout: float = 120.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def _kill(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL


def _new_lock(refs: Path, known) -> bool:
    """A lock of a key not yet in the cache: its process is rendering that reference."""
    return any(lock.stem not in known for lock in refs.glob("*.lock"))


def _temporaries_of(pid: int, folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.is_file() and ".tmp" in p.name and str(pid) in p.name]


def test_sigkill_during_reference_render(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    done = _start(["reference", "ao-corner", "--component", "ao", "--res", "16", "--spp", "8"], env)
    assert done.wait(timeout=120) == 0
    before = valid_cache_entries(tmp_path)
    assert len(before) == 1
    old = {k: (tmp_path / "references" / f"{k}.exr").read_bytes() for k in before}

    slow = ["reference", "cornell", "--component", "indirect1", "--res", "64", "--spp", "2048"]
    proc = _start(slow, env)
    refs = tmp_path / "references"
    # Killed while it holds its key's lock, i.e. rendering.
    assert _wait_for(lambda: _new_lock(refs, before) or proc.poll() is not None)
    time.sleep(0.5)
    assert proc.poll() is None, "the render finished before it could be killed: make it slower"
    _kill(proc)
    # Every complete entry is untouched and valid; the killed one left no entry.
    assert valid_cache_entries(tmp_path) == before
    for k, data in old.items():
        assert (refs / f"{k}.exr").read_bytes() == data
    # The rerun takes the lock, removes any temporary the killed writer left, and completes.
    rerun = _start(slow, env)
    out, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    after = valid_cache_entries(tmp_path)
    assert len(after) == 2 and set(before) < set(after)
    assert partial_files(tmp_path) == []


@pytest.fixture(scope="module")
def two_reports(tmp_path_factory):
    """Two ``ssgi report`` processes started together on one (empty) cache."""
    root = tmp_path_factory.mktemp("two-reports")
    env = {"SSGI_CACHE_DIR": str(root / "cache")}
    args = ["report", "ao-corner", "--res", "32", "--spp", "16", "--out"]
    procs = [_start([*args, str(root / name)], env) for name in ("a", "b")]
    results = [p.communicate(timeout=300) for p in procs]
    return root, env, [(p.returncode, err) for p, (_, err) in zip(procs, results)]


def test_two_concurrent_reports_share_the_cache(two_reports):
    root, _, results = two_reports
    for code, err in results:
        assert code == 0, err
    reports = [schema.load(root / name / "report.json") for name in ("a", "b")]
    keys = {c["reference"]["key"] for c in reports[0]["comparisons"]}
    # One valid entry per key (each rendered once, by whichever process took its lock first).
    entries = valid_cache_entries(root / "cache")
    assert set(entries) == keys and len(keys) == 2
    assert partial_files(root) == []
    a, b = (json.dumps(schema.stable_view(r), sort_keys=True) for r in reports)
    assert a == b


def test_sigkill_during_report(two_reports):
    root, env, results = two_reports
    assert results[0][0] == 0
    out = root / "a"
    old_report = (out / "report.json").read_bytes()
    args = ["report", "ao-corner", "--res", "24", "--spp", "64", "--out", str(out)]
    proc = _start(args, env)
    # Killed once it is rendering references (a new lock exists), before it can finish.
    refs, known = root / "cache" / "references", valid_cache_entries(root / "cache")
    assert _wait_for(lambda: _new_lock(refs, known) or proc.poll() is not None)
    time.sleep(0.5)
    assert proc.poll() is None, "the report finished before it could be killed"
    _kill(proc)
    # Every file of the earlier report is whole; report.json is still the earlier one.
    leftovers = _temporaries_of(proc.pid, root)  # only a writer killed mid-rename leaves one
    assert partial_files(out, root / "cache", ignore={p.name for p in leftovers}) == []
    assert (out / "report.json").read_bytes() == old_report
    valid_cache_entries(root / "cache")

    rerun = _start(args, env)
    _, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    rep = schema.load(out / "report.json")
    assert [c["resolution"] for c in rep["comparisons"]] == [[24, 24], [24, 24]]
    assert not any(c.get("error") for c in rep["comparisons"])
    leftovers = _temporaries_of(proc.pid, root)
    assert partial_files(out, root / "cache", ignore={p.name for p in leftovers}) == []
