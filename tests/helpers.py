"""Small helpers the test packages share: running the real ``ssgi`` CLI in a subprocess."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SSGI = [sys.executable, "-c", "from ssgi import main; main()"]


@dataclass
class CliResult:
    code: int
    stdout: str
    stderr: str

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def run_ssgi(*args: str, env: dict | None = None, timeout: float = 600, cwd=None) -> CliResult:
    full_env = dict(os.environ)
    full_env.pop("PYTEST_CURRENT_TEST", None)
    full_env.update(env or {})
    proc = subprocess.run([*SSGI, *args], capture_output=True, text=True, timeout=timeout,
                          env=full_env, cwd=cwd or REPO)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def assert_bad_input(result: CliResult, *fragments: str) -> None:
    """Exit code 2, exactly one line on stderr, no traceback, naming what was wrong."""
    assert result.code == 2, (result.code, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = [ln for ln in result.stderr_lines if not ln.startswith("ssgi: warning:")]
    assert len(lines) == 1, result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])
