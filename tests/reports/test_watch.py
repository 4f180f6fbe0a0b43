"""``ssgi compare --watch``: an edit to a user method's shader is compared again, a shader that
does not compile is one line and the loop goes on (the real CLI, a real file edit)."""
from __future__ import annotations

import os
import subprocess
import sys
import time

from tests.helpers import REPO, SSGI

from .test_user_method import write_method


def _wait_for(proc, path, count: int, timeout: float = 60.0) -> str:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        text = path.read_text() if path.exists() else ""
        if text.count("watching") >= count:
            return text
        if proc.poll() is not None:
            return path.read_text()
        time.sleep(0.1)
    raise AssertionError(f"no run {count} within {timeout} s:\n{path.read_text()}")


def test_an_edited_shader_is_compared_again_and_a_broken_one_is_one_line(tmp_path):
    folder = write_method(tmp_path / "m")
    shader = folder / "ao.frag"
    log = tmp_path / "log.txt"
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    with open(log, "w") as out:
        proc = subprocess.Popen([*SSGI, "compare", "ao-corner", "--method", str(folder),
                                 "--watch", "--watch-runs", "3", "--out", str(tmp_path / "o")],
                                stdout=out, stderr=subprocess.STDOUT, cwd=REPO, env=env)
        try:
            first = _wait_for(proc, log, 1)
            text = shader.read_text()
            shader.write_text(text.replace("float ao = open / float(u_samples);",
                                           "float ao = 0.5 * open / float(u_samples);"))
            second = _wait_for(proc, log, 2)
            shader.write_text(text.replace("float ao = open", "float ao = open +"))
            third = _wait_for(proc, log, 3)
            assert proc.wait(timeout=60) == 0
        finally:
            if proc.poll() is None:
                proc.kill()

    def rmse(chunk: str) -> float:
        line = next(ln for ln in chunk.splitlines() if ln.strip().startswith("rmse"))
        return float(line.split()[1])

    runs = third.split("watching")
    assert rmse(runs[1]) > 2 * rmse(runs[0])  # half the AO: far from the reference
    assert "ao.frag does not compile" in runs[2]
    assert first and second


def test_a_save_while_a_run_renders_is_compared_next(tmp_path):
    """A file saved during a run (or just after it prints) starts the next run: the loop's
    snapshot is the state the run read, not the state after it."""
    import threading

    from reports.watch import watch

    watched = tmp_path / "shader.frag"
    watched.write_text("v1")
    calls = []

    def run() -> str:
        calls.append(watched.read_text())
        if len(calls) == 1:
            watched.write_text("v2, saved while the first run renders")
        return f"run {len(calls)}"

    out: list[str] = []
    worker = threading.Thread(target=lambda: watch(run, lambda: [watched], out.append, runs=2,
                                                   poll=0.01), daemon=True)
    worker.start()
    worker.join(timeout=10)
    assert not worker.is_alive(), f"the save during run 1 was never compared: {out}"
    assert calls == ["v1", "v2, saved while the first run renders"]
    assert len(out) == 2 and "watching 1 files" in out[-1]


def test_an_edited_scene_file_is_loaded_and_compared_again(tmp_path):
    """The scene is read again for each run: a brighter light is another scene, with its own
    reference (it was compared as the scene first loaded, with a cache hit, and exit 0)."""
    scene = tmp_path / "room.xml"
    text = (REPO / "scenes" / "builtin" / "cornell.xml").read_text()
    assert text.count('<rgb name="intensity" value="3.0"/>') == 1
    scene.write_text(text)
    log = tmp_path / "log.txt"
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    env["SSGI_CACHE_DIR"] = str(tmp_path / "cache")
    with open(log, "w") as out:
        proc = subprocess.Popen([*SSGI, "compare", str(scene), "--method", "direct", "--res", "16",
                                 "--spp", "8", "--watch", "--watch-runs", "2",
                                 "--out", str(tmp_path / "o")],
                                stdout=out, stderr=subprocess.STDOUT, cwd=REPO, env=env)
        try:
            _wait_for(proc, log, 1, timeout=120)
            light = '<rgb name="intensity" value="3.0"/>'
            brighter = text.replace(light, '<rgb name="intensity" value="30.0"/>')
            assert brighter != text
            scene.write_text(brighter)
            both = _wait_for(proc, log, 2, timeout=120)
            assert proc.wait(timeout=60) == 0
        finally:
            if proc.poll() is None:
                proc.kill()

    runs = both.split("watching")
    rmse = [float(next(ln for ln in r.splitlines() if ln.strip().startswith("rmse")).split()[1])
            for r in runs[:2]]
    assert rmse[1] > 5 * rmse[0], both  # 10x the light: 10x the error, against a new reference
