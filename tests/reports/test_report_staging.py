"""A report's images replace the last run's only when every comparison is done
(reports/staging.py): Ctrl-C half-way leaves the old folder as it was, byte for byte, and no
staging folder; one left by a killed run is removed by the next."""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import time

from tests.helpers import REPO, SSGI, run_ssgi

ARGS = ("report", "cornell", "--spp", "8", "--method", "direct", "--method", "ssao")


def _files(folder) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def test_an_interrupted_report_leaves_the_last_runs_images_as_they_were(tmp_path):
    out, cache = tmp_path / "out", tmp_path / "cache"
    env = {"SSGI_CACHE_DIR": str(cache)}
    first = run_ssgi(*ARGS, "--res", "16", "--out", str(out), env=env)
    assert first.code == 0, first.stderr
    before, report_before = _files(out / "images"), (out / "report.json").read_bytes()
    assert before

    marker = tmp_path / "paused.json"
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    # paused once the direct comparison's images are written and ssao's first is complete
    full.update(env, SSGI_FAULT_PAUSE="before-rename:cornell.ssao.reference.png",
                SSGI_FAULT_MARKER=str(marker))
    proc = subprocess.Popen([*SSGI, *ARGS, "--res", "24", "--out", str(out)], cwd=REPO,
                            env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    end = time.monotonic() + 180
    while not marker.exists():
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.05)
    staged = [p for p in out.iterdir() if p.name.startswith(".tmp-images-")]
    assert len(staged) == 1 and any(staged[0].iterdir())  # the new images so far: beside
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert _files(out / "images") == before
    assert (out / "report.json").read_bytes() == report_before
    assert sorted(p.name for p in out.iterdir()) == ["images", "index.html", "report.json",
                                                     "summary.md"]


def test_a_staging_folder_of_a_killed_run_is_removed_and_a_live_ones_kept(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    pid_max = int(open("/proc/sys/kernel/pid_max").read())
    gone = out / f".tmp-images-{pid_max + 1}-deadbeef"  # no process can have that PID
    alive = out / f".tmp-images-{os.getpid()}-0badf00d"  # this one's: a run still writing
    for d in (gone, alive):
        d.mkdir()
        (d / "x.png").write_bytes(b"partial")
    r = run_ssgi("report", "cornell", "--res", "16", "--spp", "8", "--method", "direct",
                 "--out", str(out), env={"SSGI_CACHE_DIR": str(tmp_path / "cache")})
    assert r.code == 0, r.stderr
    assert not gone.exists() and alive.exists()
    assert {p.name for p in (out / "images").iterdir()} >= {"cornell.direct.reference.png"}


def test_an_input_inside_the_images_folder_is_refused_before_any_work(tmp_path):
    """images/ is replaced whole when a report is done, so a baseline, a scene file or a user
    method's folder inside it was deleted, exit 0 (a CLI exploration found all three)."""
    import shutil

    from tests.helpers import assert_bad_input
    from tests.reports.test_user_method import write_method

    out, env = tmp_path / "out", {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    first = run_ssgi(*ARGS, "--res", "16", "--out", str(out), env=env)
    assert first.code == 0, first.stderr
    images = out / "images"
    baseline = images / "base.json"
    shutil.copy(out / "report.json", baseline)
    scene = images / "mine.xml"
    shutil.copy(REPO / "scenes" / "builtin" / "cornell.xml", scene)
    method = write_method(images / "um")
    cases = [("--baseline", str(baseline)), ("--method", str(method))]
    for args, given in [(("report", "cornell", "--spp", "8", "--res", "16", *case), case[1])
                        for case in cases] + [(("report", str(scene), "--spp", "8", "--res", "16",
                                                "--method", "direct"), str(scene))]:
        r = run_ssgi(*args, "--out", str(out), env=env)
        assert_bad_input(r, f"--out {out}: {given}", "which a report replaces whole")
    assert baseline.is_file() and scene.is_file() and (method / "method.toml").is_file()
