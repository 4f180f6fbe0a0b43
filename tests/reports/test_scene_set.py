"""``--scene-set``: a scene's ``<default>`` values in every command that loads a scene, so the
README's substitution for glass (``glass=plastic``, "Materials") works in a report and a sweep
as in ``ssgi compare``; ``ssgi report`` had no such option and ``ssgi sweep`` loaded the
scene at its defaults first, so a glass scene could not be reported, swept or gated."""
from __future__ import annotations

import json

import pytest

from tests.helpers import run_ssgi

GLASS = """<scene version="3.0.0"><default name="glass" value="dielectric"/>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,1.5,4" target="0,0.4,0" up="0,1,0"/></transform>
    <sampler type="multijitter"/>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
      <rfilter type="box"/></film></sensor>
  <shape type="rectangle"><transform name="to_world"><scale value="3"/>
    <rotate x="1" angle="-90"/></transform><bsdf type="diffuse"/></shape>
  <shape type="sphere"><point name="center" x="0" y="0.4" z="0"/><float name="radius" value="0.4"/>
    <bsdf type="$glass"/></shape>
  <emitter type="point"><point name="position" x="1" y="3" z="2"/><rgb name="intensity" value="20"/></emitter>
</scene>"""


@pytest.fixture
def glass(tmp_path):
    path = tmp_path / "glass.xml"
    path.write_text(GLASS)
    return path


def test_the_glass_substitution_works_in_a_report(glass, tmp_path):
    out = tmp_path / "rep"
    refused = run_ssgi("report", str(glass), "--method", "ssao", "--spp", "8", "--out", str(out))
    assert refused.code == 2 and "--scene-set glass=plastic" in refused.stderr, refused.stderr
    r = run_ssgi("report", str(glass), "--scene-set", "glass=plastic", "--method", "ssao",
                 "--spp", "8", "--out", str(out))
    assert r.code == 0, r.stderr
    rep = json.loads((out / "report.json").read_text())
    assert [(c["method"], c["scene_params"]) for c in rep["comparisons"]] == [
        ("ssao", {"glass": "plastic"})]
    # the baseline's command makes the same report
    assert "--scene-set glass=plastic" in (out / "summary.md").read_text()
    # every scene must declare it: one that does not is named
    other = run_ssgi("report", str(glass), "cornell", "--scene-set", "glass=plastic",
                     "--method", "ssao", "--out", str(tmp_path / "two"))
    assert other.code == 2 and "cornell.xml: no scene parameter 'glass'" in other.stderr


def test_the_glass_substitution_works_in_a_sweep(glass):
    r = run_ssgi("sweep", str(glass), "--method", "ssao", "--scene-set", "glass=plastic",
                 "--param", "samples=4,8", "--spp", "8", "--repeats", "1", "--no-mitsuba",
                 "--json")
    assert r.code == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["scene_params"] == {"glass": "plastic"}
    assert [p["setting"] for p in result["points"]] == [{"samples": "4"}, {"samples": "8"}]


@pytest.mark.parametrize("command", ["scenes", "reference"])
def test_the_same_option_name_in_every_command(glass, command, tmp_path):
    """The refusal says --scene-set; `ssgi scenes` and `ssgi reference` had called it --set."""
    extra = ["--res", "8", "--spp", "8", "--component", "ao",
             "--cache-dir", str(tmp_path)] if command == "reference" else []
    r = run_ssgi(command, str(glass), "--scene-set", "glass=plastic", *extra)
    assert r.code == 0, r.stderr


def test_a_built_in_scene_with_other_parameters_is_not_judged_by_the_library_bounds(tmp_path):
    """The library's bounds were measured at its scenes' defaults; a far-wall report with the
    wall moved had been judged by them (and --propose wrote its bounds without a scene hash,
    so that they would then have judged the default scene too)."""
    out = tmp_path / "rep"
    r = run_ssgi("report", "far-wall", "--scene-set", "d=0.3", "--method", "ssao", "--res", "32",
                 "--spp", "8", "--out", str(out))
    assert r.code == 0, r.stderr
    report = str(out / "report.json")
    check = run_ssgi("check", "--report", report, "--only-present")
    assert check.code == 1
    assert "no bound judges a comparison of the report (scenes: far-wall)" in check.stderr
    proposed = tmp_path / "mine.toml"
    assert run_ssgi("check", "--report", report, "--propose", str(proposed)).code == 0
    assert "scene_hash = " in proposed.read_text()
    ok = run_ssgi("check", "--report", report, "--thresholds", str(proposed))
    assert ok.code == 0, ok.stdout[-1500:] + ok.stderr
