"""Faults: SIGKILL at exact points of an atomic write, and concurrent writers.

Each kill test pauses a real ``ssgi`` process inside one atomic write (``SSGI_FAULT_PAUSE``, see
:mod:`scenes.atomic`): ``mid-write``, with part of the temporary on disk, or
``before-rename``, with the temporary complete. The pause is what makes these tests able to
fail: a writer that wrote straight to the final name would, at either point, have replaced or
half-written the file a reader sees. After the kill every earlier file is as it was, the final
name holds the earlier file (or none); after a rerun of the same command the file is valid and
no temporary is left anywhere. A live writer's temporary survives another writer's cleanup.
"""
from __future__ import annotations

import fnmatch
import hashlib
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from renderer import registry
from reports import schema
from scenes import atomic
from scenes.registry import SCENES
from tests.helpers import REPO, SSGI

from .conftest import complete, partial_files, valid_cache_entries

#: Wall-clock bound on one ``ssgi`` process: generous for a loaded 2-core machine, and only
#: ever reached when something is broken (the waits below end on events, not on time).
PROC_TIMEOUT = 120

#: Big enough that the first 16-row block of its EXR overflows OpenImageIO's 4 KiB write
#: buffer, so ``mid-write`` finds bytes on disk; small enough to render in well under a second.
RES = "128"
REFERENCE = ["reference", "ao-corner", "--component", "ao", "--res", RES, "--spp", "8"]
EARLIER_REFERENCE = ["reference", "ao-corner", "--component", "ao", "--res", "16", "--spp", "8"]
RENDER = ["render", "ao-corner", "--method", "ssao", "--res", RES]
REPORT = ["report", "ao-corner", "--spp", "16"]  # as the two_reports fixture, plus --res
#: The comparisons of an ao-corner report (direct, ssao, ssdo) and the references they share:
#: one per component, each at the pixel centre and box-filtered.
AO_CORNER_METHODS = next(s for s in SCENES if s.name == "ao-corner").methods
#: Their references: one per ground-truth component (SSAO and GTAO share ``ao``, SSDO and SSGI
#: ``indirect1``).
AO_CORNER_COMPONENTS = {registry.get(m).component for m in AO_CORNER_METHODS}


_STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _no_process_outlives_its_test():
    """A failed check must not leave a paused process behind, asleep and holding a lock."""
    yield
    while _STARTED:
        proc = _STARTED.pop()
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=PROC_TIMEOUT)


def _start(args: list[str], env: dict) -> subprocess.Popen:
    full = {k: v for k, v in os.environ.items()
            if k != "PYTEST_CURRENT_TEST" and not k.startswith("SSGI_FAULT_")}
    full.update(env)
    proc = subprocess.Popen([*SSGI, *args], cwd=REPO, env=full, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _STARTED.append(proc)
    return proc


def _run(args: list[str], env: dict) -> None:
    proc = _start(args, env)
    _, err = proc.communicate(timeout=PROC_TIMEOUT)
    assert proc.returncode == 0, f"ssgi {' '.join(args)} exited {proc.returncode}: {err}"


def _wait_for(predicate, timeout: float = PROC_TIMEOUT) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, f"still waiting after {timeout} s"
        time.sleep(0.02)


def _paused(args: list[str], env: dict, stage: str, glob: str, marker: Path):
    """``ssgi args`` started and stopped at ``stage`` of the first write matching ``glob``:
    (process, final, temporary), the temporary checked to be what the stage promises."""
    proc = _start(args, {**env, atomic.PAUSE_VAR: f"{stage}:{glob}",
                         atomic.MARKER_VAR: str(marker)})
    _wait_for(lambda: marker.exists() or proc.poll() is not None)
    if not marker.exists():
        _, err = proc.communicate(timeout=PROC_TIMEOUT)
        pytest.fail(f"ssgi {' '.join(args)} exited {proc.returncode} without pausing at "
                    f"{stage} of a file matching {glob!r}: {err}")
    info = json.loads(marker.read_text())
    final, tmp = Path(info["final"]), Path(info["temp"])
    assert info["pid"] == proc.pid and info["stage"] == stage
    assert fnmatch.fnmatchcase(final.name, glob)
    assert tmp.stat().st_size > 0, f"{stage}: nothing of {tmp} is on disk"
    # The pause is where the stage says: part of the file (unreadable), or all of it.
    assert complete(tmp) == (stage == "before-rename"), (stage, tmp, tmp.stat().st_size)
    return proc, final, tmp


def _kill(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=PROC_TIMEOUT)
    assert proc.returncode == -signal.SIGKILL


def _snapshot(*folders: Path) -> dict[Path, tuple]:
    """Path -> (inode, mtime, digest) of every file but temporaries and the cache's locks
    (taking a lock truncates its empty file): a rename or a write in place changes it."""
    out = {}
    for folder in folders:
        for f in folder.rglob("*"):
            if f.is_file() and f.suffix != ".lock" and not atomic.is_temporary(f.name):
                st = f.stat()
                out[f] = (st.st_ino, st.st_mtime_ns, hashlib.sha256(f.read_bytes()).hexdigest())
    return out


def _check_after_kill(before: dict, folders, final: Path, tmp: Path, replaced=()) -> None:
    """The killed write changed nothing a reader sees: ``final`` is the earlier file (or
    absent), every earlier file is untouched except those the run had finished before the
    pause (``replaced``: globs relative to a folder), which are whole; the killed writer's
    temporary is the only one, but for other workers' beside it in a report's staging folder."""
    now = _snapshot(*folders)
    if final in before:
        assert now.get(final) == before[final], f"{final} changed though its write was killed"
    else:
        assert not final.exists(), f"{final} exists though its write was killed"
    assert atomic.is_temporary(tmp.name) and tmp.parent == final.parent, (final, tmp)
    assert tmp.exists(), "the killed writer's temporary vanished: was it killed at the pause?"
    for f, state in before.items():
        rel = next(str(f.relative_to(d)) for d in folders if f.is_relative_to(d))
        if not any(fnmatch.fnmatchcase(rel, g) for g in replaced):
            assert now.get(f) == state, f"{f} was touched by the killed run"
    from reports import staging

    ignore = {tmp.name}
    if final.parent.name.startswith(staging.PREFIX):
        # A report evaluates a scene's comparisons on a thread per core: another worker may be
        # writing its own image into the same staging folder when the process is killed. That
        # folder is the run's own temporary, which the next run sweeps (_check_report_rerun);
        # only a complete-named file there would be a half-written image in place.
        ignore |= {f.name for f in final.parent.iterdir() if atomic.is_temporary(f.name)}
    assert partial_files(*folders, ignore=ignore) == []


def _check_after_rerun(folders, final: Path, tmp: Path) -> None:
    assert not tmp.exists(), f"the rerun left the killed writer's temporary {tmp}"
    assert final.exists() and complete(final), final
    assert partial_files(*folders) == []


@pytest.fixture(scope="module")
def earlier_cache(tmp_path_factory) -> Path:
    """A cache holding one complete entry, copied by each test that adds another."""
    root = tmp_path_factory.mktemp("earlier-cache")
    _run(EARLIER_REFERENCE, {"SSGI_CACHE_DIR": str(root)})
    assert len(valid_cache_entries(root)) == 1
    return root


@pytest.mark.parametrize("stage", atomic.STAGES)
def test_sigkill_reference_write(earlier_cache, tmp_path, stage):
    cache = tmp_path / "cache"
    shutil.copytree(earlier_cache, cache)
    env, refs = {"SSGI_CACHE_DIR": str(cache)}, cache / "references"
    entries, before = valid_cache_entries(cache), _snapshot(refs)
    proc, final, tmp = _paused(REFERENCE, env, stage, "*.exr", tmp_path / "paused.json")
    assert final.parent == refs and final.stem not in entries
    _kill(proc)
    _check_after_kill(before, [refs], final, tmp)
    assert valid_cache_entries(cache) == entries

    _run(REFERENCE, env)  # takes the key's lock, which the kernel dropped with the killed one
    _check_after_rerun([refs], final, tmp)
    after = valid_cache_entries(cache)
    assert set(after) == set(entries) | {final.stem}
    assert after[final.stem]["width"] == int(RES)


@pytest.fixture(scope="module")
def earlier_render(tmp_path_factory) -> Path:
    """A folder holding a complete ``ssgi render`` (EXR and PNG), copied by each test."""
    out = tmp_path_factory.mktemp("earlier-render")
    _run([*RENDER, "--out", str(out)], {})
    return out


@pytest.mark.parametrize("stage, glob, replaced", [
    ("mid-write", "*.exr", ()),
    ("before-rename", "*.exr", ()),
    ("before-rename", "*.png", ("*.exr",)),  # the EXR is written first
])
def test_sigkill_render_write(earlier_render, tmp_path, stage, glob, replaced):
    out = tmp_path / "out"
    shutil.copytree(earlier_render, out)
    before = _snapshot(out)
    assert len(before) == 2  # the EXR and the PNG preview of an earlier identical run
    proc, final, tmp = _paused([*RENDER, "--out", str(out)], {}, stage, glob,
                               tmp_path / "paused.json")
    assert final in before
    _kill(proc)
    _check_after_kill(before, [out], final, tmp, replaced)

    _run([*RENDER, "--out", str(out)], {})
    _check_after_rerun([out], final, tmp)


@pytest.fixture(scope="module")
def two_reports(tmp_path_factory):
    """Two ``ssgi report`` processes started together on one (empty) cache."""
    root = tmp_path_factory.mktemp("two-reports")
    env = {"SSGI_CACHE_DIR": str(root / "cache")}
    args = [*REPORT, "--res", "32", "--out"]
    procs = [_start([*args, str(root / name)], env) for name in ("a", "b")]
    results = [p.communicate(timeout=PROC_TIMEOUT) for p in procs]
    return root, env, [(p.returncode, err) for p, (_, err) in zip(procs, results)]


def test_two_concurrent_reports_share_the_cache(two_reports):
    root, _, results = two_reports
    for code, err in results:
        assert code == 0, err
    reports = [schema.load(root / name / "report.json") for name in ("a", "b")]
    keys = {c["reference"]["key"] for c in reports[0]["comparisons"]}
    # One valid entry per key (each rendered once, by whichever process took its lock first).
    entries = valid_cache_entries(root / "cache")
    # Each comparison's own (pixel-centre) entry, and the box-filtered one its budget starts from.
    assert keys < set(entries) and len(keys) == len(AO_CORNER_COMPONENTS)
    assert len(entries) == 2 * len(keys)
    assert partial_files(root) == []
    a, b = (json.dumps(schema.stable_view(r), sort_keys=True) for r in reports)
    assert a == b


def _earlier_report(two_reports, tmp_path):
    """A copy of an earlier complete report and of the cache it was made with."""
    root, _, results = two_reports
    assert results[0][0] == 0, results[0][1]
    out, cache = tmp_path / "out", tmp_path / "cache"
    shutil.copytree(root / "a", out)
    shutil.copytree(root / "cache", cache)
    return out, cache, {"SSGI_CACHE_DIR": str(cache)}


def _kill_report(args, env, out, cache, stage, glob, marker, replaced):
    refs = cache / "references"
    entries, before = valid_cache_entries(cache), _snapshot(out, refs)
    proc, final, tmp = _paused(args, env, stage, glob, marker)
    assert final.is_relative_to(refs if glob == "*.exr" else out)
    _kill(proc)
    _check_after_kill(before, [out, refs], final, tmp, replaced)
    # Every earlier entry is as it was and the killed one is absent; an entry completed before
    # the pause (one too small to be on disk mid-write, e.g. a noise-free pixel-centre direct
    # image) is whole, as valid_cache_entries checks.
    after = valid_cache_entries(cache)
    assert {k: after.get(k) for k in entries} == entries and final.stem not in after
    assert schema.load(out / "report.json")["comparisons"][0]["resolution"] == [32, 32]
    return final, tmp


def _check_report_rerun(args, env, out, cache, final, tmp, res):
    from reports import staging

    if final.parent.name.startswith(staging.PREFIX):  # a staged image: the rerun's is in images/
        final = out / "images" / final.name
    _run(args, env)
    _check_after_rerun([out, cache / "references"], final, tmp)
    report = schema.load(out / "report.json")
    assert [c["resolution"] for c in report["comparisons"]] == \
        [[int(res)] * 2] * len(AO_CORNER_METHODS)
    assert not any(c.get("error") for c in report["comparisons"])
    assert {c["reference"]["key"] for c in report["comparisons"]} <= set(valid_cache_entries(cache))


@pytest.mark.parametrize("stage, glob, res", [
    # a reference the report renders into the cache (a new resolution): its first write
    ("mid-write", "*.exr", RES),
    # the first image the report writes, into its staging folder (references all cached)
    ("before-rename", "*.png", "32"),
])
def test_sigkill_report_write(two_reports, tmp_path, stage, glob, res):
    out, cache, env = _earlier_report(two_reports, tmp_path)
    args = [*REPORT, "--res", res, "--out", str(out)]
    final, tmp = _kill_report(args, env, out, cache, stage, glob, tmp_path / "paused.json", ())
    _check_report_rerun(args, env, out, cache, final, tmp, res)


def test_sigkill_report_json_twice(two_reports, tmp_path):
    """report.json is written last, so the images and the HTML/Markdown views are already new
    when it is killed. Killed at both stages in turn: the second run, itself killed later,
    already removes the first one's temporary when it writes into the folder."""
    out, cache, env = _earlier_report(two_reports, tmp_path)
    args = [*REPORT, "--res", "32", "--out", str(out)]
    replaced = ("images/*", "index.html", "summary.md")
    killed = []
    for n, stage in enumerate(atomic.STAGES):
        final, tmp = _kill_report(args, env, out, cache, stage, "report.json",
                                  tmp_path / f"paused-{n}.json", replaced)
        assert not any(t.exists() for _, t in killed), "an earlier killed temporary is left"
        killed.append((final, tmp))
    _check_report_rerun(args, env, out, cache, final, tmp, "32")


def _resume(proc: subprocess.Popen, marker: Path) -> None:
    marker.unlink()
    _, err = proc.communicate(timeout=PROC_TIMEOUT)
    assert proc.returncode == 0, err


def test_live_render_temporary_survives_a_rerun_beside_it(tmp_path):
    out, marker = tmp_path / "out", tmp_path / "paused.json"
    args = [*RENDER, "--out", str(out)]
    proc, final, tmp = _paused(args, {}, "mid-write", "*.exr", marker)
    partial = tmp.read_bytes()
    # The same command into the same folder: it writes the same final names, so it cleans
    # that folder twice while the paused writer is alive.
    _run(args, {})
    assert tmp.exists(), "a live writer's temporary was deleted"
    assert tmp.read_bytes() == partial, "a live writer's temporary was changed"
    _resume(proc, marker)
    _check_after_rerun([out], final, tmp)


def test_live_cache_temporary_survives_another_key(earlier_cache, tmp_path):
    cache, marker = tmp_path / "cache", tmp_path / "paused.json"
    shutil.copytree(earlier_cache, cache)
    env, refs = {"SSGI_CACHE_DIR": str(cache)}, cache / "references"
    proc, final, tmp = _paused(REFERENCE, env, "before-rename", "*.exr", marker)
    # Another key: it takes its own lock and writes, cleaning the whole folder, while the
    # paused writer holds the first key's lock and its complete temporary.
    _run([*REFERENCE[:-2], "--spp", "16"], env)
    assert tmp.exists() and complete(tmp), "a live writer's temporary was deleted"
    _resume(proc, marker)
    _check_after_rerun([refs], final, tmp)
    assert len(valid_cache_entries(cache)) == 3
