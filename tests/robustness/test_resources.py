"""The machine's faults through the real commands: a full disk (the file size limit of
``ulimit -f``), out of memory (``ulimit -v``), GPU memory and driver errors, a bug, Ctrl-C and
SIGTERM, a read-only cache, a cache entry or lock that is a directory.

Each gives its own exit code (README, "Exit codes"), exactly one line on stderr besides
warnings and no traceback, leaves no temporary or incomplete file, keeps the cache valid, and
a rerun without the fault succeeds.
"""
from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.helpers import REPO, SSGI, CliResult, run_ssgi

from .conftest import partial_files, valid_cache_entries

FAULT_CLI = [SSGI[0], "-m", "tests.robustness.fault_cli"]
AO = ["reference", "ao-corner", "--component", "ao", "--res", "64", "--spp", "8", "--json"]
#: An entry larger than FSIZE (cornell's AO does not compress to nothing, ao-corner's does).
BIG_AO = ["reference", "cornell", "--component", "ao", "--res", "64", "--spp", "8", "--json"]
SMALL_REPORT = ["report", "ao-corner", "--res", "16", "--spp", "8", "--method", "ssao"]
FSIZE = 8 << 10  # bytes: less than one 64x64 AO entry, more than any text the commands print
#: Address space: above what the interpreter, Mitsuba, Dr.Jit and LLVM map at start-up
#: (about 1.1 GiB), below what a 1024x1024 indirect1 reference's statistics need.
ADDRESS_SPACE = 2500 << 20


def run(args, *, env=None, limits=None, prefix=None, timeout=300, user=None) -> CliResult:
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full.update(env or {})

    def preexec():
        for which, value in (limits or {}).items():
            resource.setrlimit(which, (value, value))

    command = [*(prefix or SSGI), *args]
    if user is not None:  # (uid, gid): run as another user (a cache root cannot write)
        command = ["setpriv", f"--reuid={user[0]}", f"--regid={user[1]}", "--clear-groups",
                   *command]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=full,
                          cwd=REPO, preexec_fn=preexec if limits else None)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def one_line(result: CliResult, code: int, *fragments: str) -> str:
    assert result.code == code, (result.code, result.stderr)
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    lines = [ln for ln in result.stderr_lines if not ln.startswith("ssgi: warning:")]
    assert len(lines) == 1, result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    return lines[0]


def test_a_full_disk_leaves_no_entry_and_a_rerun_succeeds(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    r = run(BIG_AO, env=env, limits={resource.RLIMIT_FSIZE: FSIZE})
    one_line(r, 3, "ssgi: out of resources:", "file size limit", f"{FSIZE} bytes")
    assert valid_cache_entries(tmp_path / "cache") == {}
    assert partial_files(tmp_path) == []
    again = run(BIG_AO, env=env)
    assert again.code == 0, again.stderr
    assert len(valid_cache_entries(tmp_path / "cache")) == 1


def test_a_full_disk_during_a_report(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    out = tmp_path / "out"
    r = run([*SMALL_REPORT, "--out", str(out)], env=env, limits={resource.RLIMIT_FSIZE: FSIZE})
    one_line(r, 3, "ssgi: out of resources:", "file size limit")
    assert not (out / "report.json").exists()
    valid_cache_entries(tmp_path / "cache")  # every entry written is whole
    assert partial_files(tmp_path) == []
    again = run([*SMALL_REPORT, "--out", str(out)], env=env)
    assert again.code == 0, again.stderr
    assert (out / "report.json").is_file() and partial_files(tmp_path) == []


#: 64x64 images: the side-by-side strip (some 23 KB) does not fit FSIZE, the single images do
COMPARE_64 = ["compare", "cornell", "--method", "ssao", "--res", "64", "--spp", "8"]


def test_a_full_disk_during_compare_keeps_the_earlier_images(tmp_path):
    # It had left the new reference and method PNGs beside the old difference and FLIP maps,
    # and printed libpng's own line ("libpng error: IDAT: Read error") beside ours.
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    out = tmp_path / "out"
    first = run([*COMPARE_64, "--out", str(out)], env=env)
    assert first.code == 0, first.stderr
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    # only the strip, written last, is over the limit: the four before it are written whole
    assert {k for k, b in before.items() if len(b) > FSIZE} == {"cornell.ssao.side_by_side.png"}
    assert len(before) == 5
    r = run([*COMPARE_64, "--set", "samples=4", "--out", str(out)], env=env,
            limits={resource.RLIMIT_FSIZE: FSIZE})
    line = one_line(r, 3, "ssgi: out of resources:", "file size limit", "before its IEND chunk")
    assert f"cannot write {out}/cornell.ssao.side_by_side.png:" in line, line
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before  # none new, none gone
    assert partial_files(tmp_path) == []


def test_a_full_disk_at_a_report_image_names_the_image(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    out = tmp_path / "out"
    args = ["report", "cornell", "--method", "ssao", "--res", "64", "--spp", "8", "--out", str(out)]
    first = run(args, env=env)  # the references are in the cache now: the images hit the limit
    assert first.code == 0, first.stderr

    def files():
        return {str(f.relative_to(out)): f.read_bytes() for f in out.rglob("*") if f.is_file()}

    before = files()
    r = run(args, env=env, limits={resource.RLIMIT_FSIZE: FSIZE})
    line = one_line(r, 3, "ssgi: out of resources:", "file size limit")
    # the folder it was going to, not the staging folder the user never sees
    assert f"cannot write {out / 'images'}/cornell.ssao." in line, line
    assert files() == before  # the last report whole (its report.json has another timestamp)
    assert partial_files(tmp_path) == []


def test_out_of_memory_is_one_line(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    big = ["reference", "cornell", "--component", "indirect1", "--res", "1024", "--spp", "8",
           "--passes", "2"]
    r = run(big, env=env, limits={resource.RLIMIT_AS: ADDRESS_SPACE})
    one_line(r, 3, "ssgi: out of resources: out of memory", "--res")
    assert valid_cache_entries(tmp_path / "cache") == {} and partial_files(tmp_path) == []
    small = run(AO, env=env)
    assert small.code == 0, small.stderr


def test_gpu_out_of_memory_and_driver_errors(tmp_path):
    args = ["render", "cornell", "--res", "16", "--out", str(tmp_path / "out")]
    r = run(["gl-out-of-memory", *args], prefix=FAULT_CLI)
    one_line(r, 3, "ssgi: out of resources: GPU memory", "GL_OUT_OF_MEMORY")
    r = run(["gl-error", *args], prefix=FAULT_CLI)
    one_line(r, 70, "ssgi: internal error: Error: the framebuffer is not complete",
             "SSGI_DEBUG=1")
    assert partial_files(tmp_path) == []


def test_a_bug_is_an_internal_error_with_its_traceback_on_request():
    r = run(["bug", "scenes", "cornell"], prefix=FAULT_CLI)
    line = one_line(r, 70, "ssgi: internal error: ZeroDivisionError: division by zero")
    assert line.endswith("(set SSGI_DEBUG=1 for the traceback)")
    debug = run(["bug", "scenes", "cornell"], prefix=FAULT_CLI, env={"SSGI_DEBUG": "1"})
    assert debug.code == 70 and "Traceback (most recent call last)" in debug.stderr
    assert debug.stderr_lines[-1].startswith("ssgi: internal error: ZeroDivisionError")


def _start(args, env):
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full.update(env)
    # SIGINT as a terminal gives it: a suite started in the background of a non-interactive
    # shell would hand it on ignored.
    return subprocess.Popen([*SSGI, *args], cwd=REPO, env=full, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_signal_during_a_reference_render(tmp_path, sig):
    """Ctrl-C while Mitsuba renders: exit 130, one line, no entry. SIGTERM keeps its default
    action (it must end the process even inside native code): killed at once, no entry. The
    key's lock is free for the rerun either way."""
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    long = ["reference", "cornell", "--component", "indirect1", "--res", "64", "--spp", "16384",
            "--passes", "64"]
    proc = _start(long, env)
    time.sleep(4.0)  # start-up is about 1 s; the render itself takes minutes
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    if sig == signal.SIGINT:
        one_line(CliResult(proc.returncode, out, err), 130, "ssgi: interrupted")
        # exactly: click had put a blank line before it (stderr_lines leaves blank lines out)
        assert err == "ssgi: interrupted\n", repr(err)
    else:
        assert proc.returncode == -signal.SIGTERM and "Traceback" not in err, err
    assert valid_cache_entries(tmp_path / "cache") == {}
    again = run(AO, env=env)
    assert again.code == 0, again.stderr
    assert partial_files(tmp_path) == []


def test_ctrl_c_during_a_reports_render_stops_the_report(tmp_path):
    """A report records a comparison's RuntimeError and goes on; Dr.Jit hands Ctrl-C during a
    render back wrapped in one. That was taken for a failed comparison: the report rendered on
    and wrote report.json (in about half the runs before the fix: where the signal lands
    decides). Now it stops: exit 130, one line, nothing written."""
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    out_dir = tmp_path / "out"
    # Many small references: most of a render's time is Python tracing the integrators inside
    # Mitsuba's render operation, where the KeyboardInterrupt is raised and wrapped.
    proc = _start(["report", "env-sky", "glossy-ramp", "cornell", "corner-bleed", "far-wall",
                   "--res", "48", "--spp", "64", "--out", str(out_dir)], env)
    time.sleep(6.0)  # start-up is about 2 s; the references take some 40 s
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    one_line(CliResult(proc.returncode, out, err), 130, "ssgi: interrupted")
    assert not (out_dir / "report.json").exists() and not (out_dir / "index.html").exists()
    assert partial_files(tmp_path) == []


@pytest.mark.slow
def test_ctrl_c_from_a_terminal_on_a_local_cluster_is_one_line(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group, the embedded workers too: each
    printed a KeyboardInterrupt traceback (72 lines on stderr here), and Mitsuba's "winding
    down" warning with its source line. Now the workers start with SIGINT ignored and this
    process alone reports it."""
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full["SSGI_CACHE_DIR"] = str(tmp_path / "cache")

    def session():
        os.setsid()  # a process group of its own, as a terminal's foreground job
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = subprocess.Popen([*SSGI, "report", "cornell", "far-wall", "--res", "48", "--spp",
                             "4096", "--workers", "2", "--out", str(tmp_path / "out")],
                            cwd=REPO, env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=session)
    refs = tmp_path / "cache" / "references"
    end = time.monotonic() + 180
    while not list(refs.glob("*.exr")):  # a reference came back: the workers are up
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.1)
    assert proc.poll() is None, proc.communicate()  # the others render for minutes
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    one_line(CliResult(proc.returncode, out, err), 130, "ssgi: interrupted")
    assert [ln for ln in err.splitlines() if ln.strip()] == ["ssgi: interrupted"], err
    assert not (tmp_path / "out" / "report.json").exists()


def test_a_wrapped_interrupt_in_a_comparison_is_re_raised(tmp_path, monkeypatch):
    """The same rule without a race: a comparison that raises Dr.Jit's wrapping of a
    KeyboardInterrupt ends the report, which writes nothing, where another RuntimeError is a
    failed comparison the report records."""
    from reports import report

    def interrupted(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("drjit.custom(<_RenderOp>): error while performing") from exc

    monkeypatch.setattr(report, "stage", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report.build(["cornell"], tmp_path / "a", resolution=(8, 8), spp=8, repeats=1,
                     cache_dir=tmp_path / "cache", methods=["direct"])
    assert not (tmp_path / "a" / "report.json").exists()

    def broken(*args, **kwargs):
        raise RuntimeError("a GL error")

    monkeypatch.setattr(report, "stage", broken)
    rep = report.build(["cornell"], tmp_path / "b", resolution=(8, 8), spp=8, repeats=1,
                       cache_dir=tmp_path / "cache", methods=["direct"])
    assert [c["error"] for c in rep["comparisons"]] == ["a GL error"]


def test_ctrl_c_in_the_middle_of_writing_an_entry(tmp_path):
    """Interrupted with part of the entry on disk: the temporary is removed on the way out."""
    marker = tmp_path / "paused.json"
    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache"), "SSGI_FAULT_PAUSE": "mid-write:*.exr",
           "SSGI_FAULT_MARKER": str(marker)}
    proc = _start(["reference", "ao-corner", "--component", "ao", "--res", "128", "--spp", "8"],
                  env)
    end = time.monotonic() + 120
    while not marker.exists():
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert [ln for ln in err.splitlines() if ln.strip() and "paused at" not in ln] == \
        ["ssgi: interrupted"]
    assert valid_cache_entries(tmp_path / "cache") == {} and partial_files(tmp_path) == []


def _nobody() -> tuple[int, int] | None:
    """Who to run as so that a folder without write permission cannot be written: nobody
    when these tests run as root (root writes anywhere), else the user itself."""
    if os.geteuid() != 0:
        return None
    if shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: no user would be refused the write")
    return 65534, 65534


def test_a_read_only_cache_serves_its_valid_entries():
    import tempfile

    root = Path(tempfile.mkdtemp(prefix="ssgi-read-only-"))  # outside pytest's 0700 folder
    root.chmod(0o755)
    cache, home = root / "cache", root / "home"
    try:
        r = run(AO, env={"SSGI_CACHE_DIR": str(cache)})
        assert r.code == 0, r.stderr
        entries = valid_cache_entries(cache)
        home.mkdir()
        user = _nobody()
        if user is not None:
            os.chown(home, *user)
        for p in [cache, *cache.rglob("*")]:
            p.chmod(0o555 if p.is_dir() else 0o444)
        env = {"SSGI_CACHE_DIR": str(cache), "HOME": str(home)}
        hit = run(AO, env=env, user=user)
        assert hit.code == 0 and hit.stderr == "", hit.stderr
        assert '"cache": "hit"' in hit.stdout
        miss = run([*AO[:-2], "16", "--json"], env=env, user=user)
        one_line(miss, 2, "cache directory", "not writable", "holds no valid entry")
        for p in [cache, *cache.rglob("*")]:
            p.chmod(0o755 if p.is_dir() else 0o644)
        assert valid_cache_entries(cache) == entries
    finally:
        for p in [root, *root.rglob("*")]:
            p.chmod(0o755 if p.is_dir() else 0o644)
        shutil.rmtree(root)


@pytest.mark.parametrize("which", ["exr", "lock"])
def test_a_cache_entry_or_lock_that_is_a_directory(tmp_path, which):
    from groundtruth.reference import prepare

    cache = tmp_path / "cache"
    p = prepare("ao-corner", "ao", resolution=(64, 64), spp=8, cache_dir=cache,
                footprint="centre")  # what ssgi reference renders by default
    target = p.path if which == "exr" else p.path.with_suffix(".lock")
    (target / "inside").mkdir(parents=True)
    r = run(AO, env={"SSGI_CACHE_DIR": str(cache)})
    one_line(r, 2, f"cache entry {target}", "not a regular file", "remove it")
    assert (target / "inside").is_dir()  # never deleted
    assert partial_files(tmp_path) == []
    shutil.rmtree(target)
    assert run(AO, env={"SSGI_CACHE_DIR": str(cache)}).code == 0


def test_a_png_is_whole_only_with_every_chunk_up_to_its_end(tmp_path):
    """The check that runs before libpng reads a written PNG back (scenes.atomic._png_problem)."""
    import numpy as np

    from reports.images import write_png
    from scenes.atomic import _png_problem

    path = write_png(tmp_path / "a.png", np.arange(48 * 32 * 3, dtype=np.uint8).reshape(32, 48, 3))
    whole = path.read_bytes()
    assert _png_problem(path) is None
    cases = {"cut": whole[:len(whole) // 2], "no-end": whole[:-12], "extra": whole + b"\0",
             "flipped": whole[:40] + bytes([whole[40] ^ 1]) + whole[41:], "other": b"GIF89a" * 4}
    want = {"cut": "before its IEND chunk", "no-end": "before its IEND chunk",
            "extra": "1 bytes follow its end", "flipped": "fails its CRC",
            "other": "do not start with the PNG signature"}
    for name, data in cases.items():
        bad = tmp_path / f"{name}.png"
        bad.write_bytes(data)
        assert want[name] in (_png_problem(bad) or ""), name
