"""``ssgi reference`` through the real CLI: summaries, bad input, SIGKILL, two processes."""
from __future__ import annotations

import json
import os
import signal
import time

import pytest

from tests.helpers import assert_bad_input
from tests.helpers import run_ssgi as run_cli

from .helpers import popen_ssgi, run_ssgi


def _summary(proc_stdout: str) -> list[dict]:
    return json.loads(proc_stdout)["references"]


def test_summary_lines_when_piped(corner_xml, tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    args = (str(corner_xml), "--component", "ao", "--res", "24x20", "--spp", "16")
    first = run_ssgi("reference", *args, env=env)
    assert first.returncode == 0, first.stderr
    assert first.stderr == ""  # no progress bar, no warnings when piped
    line, = first.stdout.splitlines()
    assert "corner ao: cache miss, 24x20 x 16 spp (8 passes), pixel centre," in line
    assert "samples/s" in line and line.endswith(".exr")
    second = run_ssgi("reference", *args, env=env)
    assert "cache hit" in second.stdout and second.stdout.split()[-1] == line.split()[-1]
    js = run_ssgi("reference", *args, "--json", env=env)
    (s,) = _summary(js.stdout)
    assert s["cache"] == "hit" and s["resolution"] == [24, 20] and s["spp"] == 16
    assert s["samples_per_second"] > 0 and os.path.exists(s["path"])
    # The default is what ssgi compare reads; the box-filtered pixel is another entry.
    assert s["footprint"] == "centre"
    area = run_ssgi("reference", *args, "--footprint", "area", "--json", env=env)
    (a,) = _summary(area.stdout)
    assert a["cache"] == "miss" and a["footprint"] == "area" and a["path"] != s["path"]


def test_all_components(corner_xml, tmp_path):
    r = run_ssgi("reference", str(corner_xml), "--res", "16", "--spp", "8", "--json",
                 env={"SSGI_CACHE_DIR": str(tmp_path)})
    assert r.returncode == 0, r.stderr
    refs = _summary(r.stdout)
    assert [s["component"] for s in refs] == ["full", "direct", "ao", "indirect1"]
    assert len(refs[3]["layers"]) == 45 and all(s["cache"] == "miss" for s in refs)


def _bad(result, *fragments):
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


@pytest.mark.parametrize("args, fragment", [
    (["--component", "glossy"],
     "--component must be one of full, direct, ao, indirect1, env, all; got 'glossy'"),
    (["--spp", "0"], "--spp must be > 0"),
    (["--spp", "-8"], "--spp must be > 0"),
    (["--spp", "100000000"], "spp must be a whole number in 1..1048576"),
    (["--spp", "many"], "'many' is not a valid integer"),
    (["--res", "0"], "resolution must be between 1 and 16384"),
    (["--res", "100000x64"], "resolution must be between 1 and 16384"),
    (["--passes", "1"], "passes must be a whole number in 2..1024"),
    (["--res", "16384", "--component", "indirect1", "--spp", "8"], "GiB for its layer statistics"),
    (["--res", "16384", "--spp", "4096"], "samples per pass"),
    (["--radius", "0"], "--radius must be > 0"),
    # a radius shapes no full or direct image: it had been ignored without a word
    (["--component", "direct", "--radius", "0.5"],
     "--radius shapes the ao, indirect1, env components only; --component direct takes none"),
    (["--component", "full", "--radius", "0.5"], "--component full takes none"),
    (["--footprint", "box"], "footprint must be one of centre, area"),
    (["--set", "nope=1"], "no scene parameter 'nope'"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, fragment):
    _bad(run_ssgi("reference", "cornell", "--res", "8", *args,
                  env={"SSGI_CACHE_DIR": str(tmp_path)}), fragment)


def test_unknown_scene_and_unwritable_cache(tmp_path):
    _bad(run_ssgi("reference", "no-such-scene", env={"SSGI_CACHE_DIR": str(tmp_path)}),
         "unknown scene")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    _bad(run_ssgi("reference", "cornell", "--res", "8", "--spp", "8",
                  env={"SSGI_CACHE_DIR": str(blocker / "cache")}), "is not writable")


def _wait_for(pattern_dir, glob, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = list(pattern_dir.glob(glob)) if pattern_dir.exists() else []
        if found:
            return found
        time.sleep(0.05)
    raise AssertionError(f"nothing matched {glob} in {pattern_dir} within {timeout} s")


def _slow_args():
    """A render of a few seconds on this machine's CPUs (much more work on a GPU)."""
    from scenes.mitsuba_variant import choose_variant

    if choose_variant().startswith("cuda"):
        return ("cornell", "--component", "full", "--res", "512", "--spp", "16384",
                "--passes", "128", "--json")
    return ("cornell", "--component", "full", "--res", "96", "--spp", "2048", "--json")


def test_sigkill_mid_render_leaves_no_entry(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    refs = tmp_path / "references"
    slow = _slow_args()
    proc = popen_ssgi("reference", *slow, env=env)
    try:
        lock, = _wait_for(refs, "*.lock")  # taken just before rendering starts
        time.sleep(0.3)
        assert proc.poll() is None, "the render finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
    key = lock.stem
    assert not (refs / f"{key}.exr").exists()
    # A temporary left by a killed writer (if it got that far) is never an entry, and the
    # next holder of the key's lock removes it.
    (refs / f".tmp-{key}-{proc.pid}-00000000.exr").write_bytes(b"partial")
    rerun = run_ssgi("reference", *slow, env=env)
    assert rerun.returncode == 0, rerun.stderr
    (s,) = _summary(rerun.stdout)
    assert s["cache"] == "miss" and s["path"] == str(refs / f"{key}.exr")
    assert not list(refs.glob(".tmp-*"))


def test_two_processes_render_once(tmp_path):
    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    args = ("reference", "cornell", "--component", "full", "--res", "64", "--spp", "1024",
            "--json")
    procs = [popen_ssgi(*args, env=env) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    summaries = [_summary(out)[0] for out, _ in outs]
    assert sorted(s["cache"] for s in summaries) == ["hit", "miss"]
    assert summaries[0]["path"] == summaries[1]["path"]
    # the hit is the render the other process made
    assert summaries[0]["render_seconds"] == pytest.approx(summaries[1]["render_seconds"])


def test_scalar_variant_renders_the_same_expectation(corner_xml, tmp_path, reference):
    """SSGI_VARIANT=scalar_rgb runs the Python integrators too (slowly): another noise
    realisation (another cache key) of the same expectation."""
    import numpy as np

    from groundtruth import exr
    from groundtruth.reference import META_FIELDS
    from scenes import load

    from .helpers import z_of_mean

    r = run_ssgi("reference", str(corner_xml), "--component", "indirect1", "--res", "16",
                 "--spp", "32", "--footprint", "area", "--json",
                 env={"SSGI_CACHE_DIR": str(tmp_path), "SSGI_VARIANT": "scalar_rgb"})
    assert r.returncode == 0, r.stderr
    (s,) = _summary(r.stdout)
    assert s["variant"] == "scalar_rgb" and "one sample at a time" in r.stderr
    means, variances, meta = exr.read(s["path"], META_FIELDS)
    assert meta["variant_family"] == "scalar"
    jit = reference(load(corner_xml, resolution=(16, 16)), "indirect1", spp=32, footprint="area")
    assert jit.path.name != os.path.basename(s["path"])
    assert meta["footprint"] == jit.meta["footprint"] == "area"
    for name in ("indirect1", "indirect1.near", "indirect1.diffuse", "indirect1.screen"):
        m = np.ones((16, 16), bool)
        z = z_of_mean(means[name][m], jit.layer(name)[m], (variances[name] + jit.variance(name))[m])
        assert abs(z) <= 4.0, (name, z)


def test_a_forced_variant_this_machine_cannot_run_is_bad_input(tmp_path):
    """SSGI_VARIANT=cuda_ad_rgb without a usable CUDA device had been an internal error (exit
    70) in every command that loads a scene; llvm_ad_rgb without a libLLVM Dr.Jit can load
    (a path that names none) is refused the same way."""
    from scenes.mitsuba_variant import _cuda_usable

    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    if not _cuda_usable():
        r = run_cli("scenes", "cornell", env={**env, "SSGI_VARIANT": "cuda_ad_rgb"})
        assert_bad_input(r, "SSGI_VARIANT=cuda_ad_rgb needs a CUDA device Dr.Jit can use")
    r = run_cli("scenes", "cornell", env={**env, "SSGI_VARIANT": "llvm_ad_rgb",
                                           "DRJIT_LIBLLVM_PATH": str(tmp_path / "no-libLLVM.so")})
    assert r.code == 2, r.stderr
    assert "Traceback" not in r.stderr
    # Dr.Jit's own two lines about the library it could not load come before ours
    assert r.stderr_lines[-1] == ("ssgi: error: SSGI_VARIANT=llvm_ad_rgb cannot run here: Dr.Jit "
                                  "found no libLLVM (install Debian's libllvm19 or set "
                                  "DRJIT_LIBLLVM_PATH)"), r.stderr
