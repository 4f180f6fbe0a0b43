"""The shader-edit loop measured: seconds from saving a shader to ``ssgi compare --watch``
printing the new numbers.

    .venv/bin/python -m reports.watch_latency [--scene ao-corner] [--saves 6] [--json FILE]

A user AO method (the shader of ``tests/reports/user_method``, a spec of its own) is copied into
a temporary folder and compared on the scene with ``--watch``; after the first run, each save
rewrites the shader with another constant (a real change: another program) and the clock runs
until the loop's next "watching" line. The loop's poll (``reports.watch.POLL_SECONDS``) and
its settle poll are inside the figure, as a user waits for them too.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
METHOD = REPO / "tests" / "reports" / "user_method"  # the tests' user AO: method.toml, ao.frag
SHADER = METHOD / "ao.frag"
EDITED = "float ao = open / float(u_samples);"  # the line each save changes
START_TIMEOUT_S = 120.0
RUN_TIMEOUT_S = 60.0


def _runs(log: Path) -> int:
    return log.read_text().count("watching") if log.exists() else 0


def _wait(log: Path, proc, count: int, timeout: float) -> None:
    end = time.monotonic() + timeout
    while _runs(log) < count:
        if proc.poll() is not None or time.monotonic() > end:
            raise RuntimeError(f"no run {count} of the watch loop; its output:\n{log.read_text()}")
        time.sleep(0.005)


def measure(scene: str = "ao-corner", saves: int = 6, pause: float = 1.0) -> dict:
    """{"scene", "saves", "seconds": [one per save], "median"}."""
    text = SHADER.read_text()
    if EDITED not in text:
        raise RuntimeError(f"{SHADER} no longer holds the line the measurement edits: {EDITED}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "watched-ao"
        folder.mkdir()
        (folder / "method.toml").write_text((METHOD / "method.toml").read_text())
        shader = folder / "ao.frag"
        shader.write_text(text)
        log = Path(tmp) / "log.txt"
        with open(log, "w") as out:
            proc = subprocess.Popen(
                [sys.executable, "-c", "from ssgi import main; main()", "compare", scene,
                 "--method", str(folder), "--watch", "--watch-runs", str(saves + 1),
                 "--out", str(Path(tmp) / "out")],
                stdout=out, stderr=subprocess.STDOUT, cwd=REPO)
            try:
                _wait(log, proc, 1, START_TIMEOUT_S)
                seconds = []
                for i in range(saves):
                    time.sleep(pause)  # the loop is idle again, as between two edits
                    t0 = time.monotonic()
                    shader.write_text(text.replace(
                        EDITED, f"float ao = {0.5 + 0.05 * i} * open / float(u_samples);"))
                    _wait(log, proc, i + 2, RUN_TIMEOUT_S)
                    seconds.append(time.monotonic() - t0)
                proc.wait(timeout=RUN_TIMEOUT_S)
            finally:
                if proc.poll() is None:
                    proc.kill()
    return {"scene": scene, "saves": saves, "seconds": seconds,
            "median": statistics.median(seconds)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.watch_latency", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="ao-corner")
    ap.add_argument("--saves", type=int, default=6)
    ap.add_argument("--json", type=Path, help="also write the result here")
    args = ap.parse_args(argv)
    if args.saves < 1:
        ap.error(f"--saves must be at least 1; got {args.saves}")
    from .machine import describe

    result = {"machine": describe(), **measure(args.scene, args.saves)}
    print(f"{args.scene}: save -> new numbers "
          f"{', '.join(f'{s:.3f}' for s in result['seconds'])} s; median {result['median']:.3f} s")
    if args.json:
        from scenes.atomic import write_text

        write_text(args.json, json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
