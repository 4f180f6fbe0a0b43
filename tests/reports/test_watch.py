"""``ssgi compare --watch``: an edit to a user method's shader is compared again, a shader that
does not compile, a deleted shader and an output that is not finite are one line each and the
loop goes on, an included file in another folder and the built-in passes' shared shaders are
watched, and a touch is not run again (the real CLI, real file edits)."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from contextlib import contextmanager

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
            assert proc.wait(timeout=60) == 2  # the last run's: its shader does not compile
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
    runs = [o for o in out if "watching" in o]
    assert len(runs) == 2 and "watching 1 files" in runs[-1]
    assert "  (changed: shader.frag)" in out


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


def _rmse(chunk: str) -> float:
    line = next(ln for ln in chunk.splitlines() if ln.strip().startswith("rmse"))
    return float(line.split()[1])


@contextmanager
def _watch(tmp_path, folder, runs: int):
    """(the watch process, its log) for the block; the log is closed and the process killed
    after it, however it ends."""
    log = tmp_path / "log.txt"
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    out = open(log, "w")
    proc = subprocess.Popen([*SSGI, "compare", "ao-corner", "--method", str(folder), "--res", "64",
                             "--watch", "--watch-runs", str(runs), "--out", str(tmp_path / "o")],
                            stdout=out, stderr=subprocess.STDOUT, cwd=REPO, env=env)
    try:
        yield proc, log
    finally:
        out.close()
        if proc.poll() is None:
            proc.kill()


def test_a_deleted_shader_and_a_non_finite_output_are_one_line_each_and_the_loop_goes_on(
        tmp_path):
    """Both had ended the loop: the deleted file (exit 2, from reading the watch list) and the
    NaN output (exit 1, a RuntimeError the loop did not catch)."""
    folder = write_method(tmp_path / "m")
    shader = folder / "ao.frag"
    text = shader.read_text()
    assert "o_output = vec4(ao, ao, ao, 1.0);" in text
    with _watch(tmp_path, folder, 4) as (proc, log):
        _wait_for(proc, log, 1)
        shader.unlink()
        _wait_for(proc, log, 2)
        # 0 / 0 at ao-corner's r = 0.5, where no compiler can see it (ao stays read, and so
        # does u_samples: a setting the shader never reads is refused)
        nan = "float z = u_radius - 0.5; o_output = vec4(ao * z / z);"
        shader.write_text(text.replace("o_output = vec4(ao, ao, ao, 1.0);", nan))
        _wait_for(proc, log, 3)
        shader.write_text(text)
        done = _wait_for(proc, log, 4)
        assert proc.wait(timeout=60) == 0, done  # the last run's: the shader restored
    runs = done.split("watching")
    assert "ao.frag" in runs[1] and "is not a file" in runs[1] and "rmse" not in runs[1]
    assert "non-finite" in runs[2] and "rmse" not in runs[2]
    assert _rmse(runs[3]) == _rmse(runs[0])  # the same files: the same numbers
    assert "Traceback" not in done


def test_an_include_in_another_folder_is_watched_and_a_touch_is_not_run(tmp_path):
    folder = write_method(tmp_path / "m")
    shader = folder / "ao.frag"
    good = "float ao = open / float(u_samples);"
    lib = folder / "lib" / "scale.glsl"
    lib.parent.mkdir()
    lib.write_text("float ao_scale() { return 1.0; }\n")
    text = shader.read_text()
    head, rest = text.split("\n", 1)  # after the first line (a comment): the include
    shader.write_text(head + '\n#include "lib/scale.glsl"\n'
                      + rest.replace(good, "float ao = ao_scale() * open / float(u_samples);"))
    with _watch(tmp_path, folder, 2) as (proc, log):
        _wait_for(proc, log, 1)
        lib.touch()  # the same bytes: named, not run
        deadline = time.monotonic() + 30
        while "touched" not in log.read_text():
            assert time.monotonic() < deadline and proc.poll() is None, log.read_text()
            time.sleep(0.1)
        lib.write_text("float ao_scale() { return 0.5; }\n")
        both = _wait_for(proc, log, 2)
        assert proc.wait(timeout=60) == 0, both
    assert "scale.glsl: touched, the same bytes; not run again" in both
    assert "(changed: scale.glsl)" in both
    runs = both.split("watching")
    assert _rmse(runs[1]) > 2 * _rmse(runs[0])  # half the AO, from the included file


def test_the_shaders_a_render_reads_are_recorded_wherever_they_are():
    """The watch list adds what a run read: SSGI's tracer and min-Z pyramid, SSAO's blur."""
    import scenes
    from renderer import glsl
    from renderer.pipeline import forget_renderers, render

    data = scenes.load("ao-corner", resolution=(16, 16)).data
    forget_renderers()
    with glsl.recording() as read:
        render(data, "ssao")
    assert glsl.ROOT.resolve() / "denoise" / "blur.frag" in read
    forget_renderers()
    with glsl.recording() as read:
        render(data, "ssgi")
    names = {f.relative_to(glsl.ROOT.resolve()).as_posix() for f in read}
    assert {"ssr/trace.glsl", "hiz/reduce.comp", "hiz/copy_depth.comp"} <= names, names


def test_a_renamed_method_writes_its_images_under_its_new_name(tmp_path):
    """The image names were fixed before the loop: a spec renamed to my-ao-v2 still wrote
    ao-corner.my-ao.*.png, outside the collision check of the names it then had."""
    folder = write_method(tmp_path / "m")
    spec = folder / "method.toml"
    with _watch(tmp_path, folder, 2) as (proc, log):
        _wait_for(proc, log, 1)
        spec.write_text(spec.read_text().replace('name = "my-ao"', 'name = "my-ao-v2"'))
        done = _wait_for(proc, log, 2)
        assert proc.wait(timeout=60) == 0, done
    images = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert "ao-corner.my-ao-v2.side_by_side.png" in images, images
    assert "my-ao-v2" in done.split("watching")[1]


def test_a_bad_setting_is_bad_input_at_once_not_a_run_the_loop_waits_out(tmp_path):
    """No file edit mends a NaN radius or a key the method does not declare: --watch exits 2
    with the setting's line before it watches anything (it had printed the line and waited
    for an edit forever)."""
    from tests.helpers import run_ssgi

    for bad, says in (("radius=nan", "setting 'radius' must be finite"),
                      ("nosuch=1", "unknown setting 'nosuch'")):
        r = run_ssgi("compare", "ao-corner", "--method", "ssao", "--res", "8", "--spp", "8",
                     "--watch", "--set", bad, "--out", str(tmp_path / "o"), timeout=120)
        assert r.code == 2, (bad, r.stdout, r.stderr)
        assert len(r.stderr.splitlines()) == 1 and says in r.stderr, r.stderr
        assert "watching" not in r.stdout
