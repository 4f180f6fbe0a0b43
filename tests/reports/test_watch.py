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
