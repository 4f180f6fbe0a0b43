"""``ssgi scenes`` and the bad-input contract of the CLI for scene arguments."""
from __future__ import annotations

import json

from scenes import registry
from tests.helpers import assert_bad_input, run_ssgi


def test_scenes_json_lists_the_library():
    r = run_ssgi("scenes", "--json")
    assert r.code == 0, r.stderr
    data = json.loads(r.stdout)
    assert [s["name"] for s in data["scenes"]] == registry.names()
    assert "leaked" not in r.stderr


def test_scenes_table():
    r = run_ssgi("scenes")
    assert r.code == 0
    for name in registry.names():
        assert name in r.stdout


def test_scene_summary_of_a_builtin_and_a_path():
    r = run_ssgi("scenes", "cornell", str(registry.get("furnace").path), "--json")
    assert r.code == 0, r.stderr
    data = json.loads(r.stdout)["scenes"]
    assert data[0]["name"] == "cornell" and data[0]["triangles"] == 34
    assert data[1]["name"] == "furnace" and data[1]["emitters"] == ["constant"]


SCENE_HEAD = ('<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">'
              '<integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>')


def test_unknown_scene_name(tmp_path):
    assert_bad_input(run_ssgi("scenes", "no-such-scene"), "unknown scene 'no-such-scene'")


def test_malformed_xml(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text(SCENE_HEAD + '<shape type="sphere">')
    assert_bad_input(run_ssgi("scenes", str(path)), "broken.xml", "malformed XML")


def test_unsupported_plugin(tmp_path):
    path = tmp_path / "glass.xml"
    path.write_text(SCENE_HEAD + '<shape type="sphere"><bsdf type="dielectric"/></shape></scene>')
    assert_bad_input(run_ssgi("scenes", str(path)), "glass.xml", "SmoothDielectric", "not supported")


def test_unknown_plugin(tmp_path):
    path = tmp_path / "odd.xml"
    path.write_text(SCENE_HEAD + '<shape type="teapot"/></scene>')
    assert_bad_input(run_ssgi("scenes", str(path)), "odd.xml", "teapot")


def test_missing_mesh_file(tmp_path):
    path = tmp_path / "mesh.xml"
    path.write_text(SCENE_HEAD + '<shape type="obj"><string name="filename" value="gone.obj"/>'
                    '</shape></scene>')
    assert_bad_input(run_ssgi("scenes", str(path)), "gone.obj")


def test_missing_scene_file(tmp_path):
    assert_bad_input(run_ssgi("scenes", str(tmp_path / "nowhere.xml")), "does not exist")


def test_bad_scene_parameter():
    assert_bad_input(run_ssgi("scenes", "far-wall", "--set", "d=nan"), "must be finite")
    assert_bad_input(run_ssgi("scenes", "far-wall", "--set", "dd=1"), "no scene parameter 'dd'")
    assert_bad_input(run_ssgi("scenes", "far-wall", "--set", "d"), "KEY=VALUE")


def _with_stdout_closed(*args: str) -> tuple[int, str]:
    """(exit code, stderr) of ``ssgi ARGS`` whose stdout is a pipe nobody reads any more, as in
    ``ssgi scenes | head -1`` once head has gone."""
    import os
    import subprocess

    from tests.helpers import REPO, SSGI

    read, write = os.pipe()
    os.close(read)  # before the child starts: its first write finds no reader
    try:
        proc = subprocess.run([*SSGI, *args], stdout=write, stderr=subprocess.PIPE, text=True,
                              timeout=120, cwd=REPO)
    finally:
        os.close(write)
    return proc.returncode, proc.stderr


def test_a_closed_stdout_exits_141_for_the_table_and_the_json():
    # The table had exited 1 (rich's console answers a broken pipe so), the code of a failed
    # gate; the README gives 141 for a reader that went away.
    for args in (("scenes",), ("scenes", "--json")):
        code, err = _with_stdout_closed(*args)
        assert code == 141, (args, code, err)
        assert "Traceback" not in err and not err.strip(), (args, err)


def test_a_stdout_closed_from_the_start_is_no_crash():
    # `ssgi scenes >&-`: Python starts with sys.stdout None, and the exit's flush of it had
    # ended in a traceback
    import os
    import subprocess

    from tests.helpers import REPO, SSGI

    proc = subprocess.run([*SSGI, "scenes"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          text=True, timeout=120, cwd=REPO, preexec_fn=lambda: os.close(1))
    assert proc.returncode == 0 and proc.stderr == "", (proc.returncode, proc.stderr)
