"""Scene identity for bounds and baselines: the scene file's content and film size (its hash),
not its file name. A user's file called ``cornell.xml`` is not the library's cornell; ``ssgi
check --propose`` writes bounds that ``ssgi check`` then applies to exactly the scene they were
measured on; a baseline of another film size or of other settings is never given deltas."""
from __future__ import annotations

import json
import tomllib

import pytest

from reports import schema
from scenes.registry import BUILTIN_DIR
from tests.helpers import assert_bad_input, run_ssgi

ARGS = ["--res", "16", "--spp", "8", "--method", "ssao"]


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Reports of two user files (a copy of ao-corner called cornell.xml, one called base.xml)
    at 16x16, and of base.xml at 24x24, in one cache."""
    root = tmp_path_factory.mktemp("identity")
    env = {"SSGI_CACHE_DIR": str(root / "cache")}
    for name in ("cornell", "base"):
        (root / f"{name}.xml").write_text((BUILTIN_DIR / "ao-corner.xml").read_text())
    made = {}
    for key, scene, res in (("cornell", "cornell", "16"), ("base", "base", "16"),
                            ("base24", "base", "24")):
        out = root / key
        args = [a if a != "16" else res for a in ARGS]
        r = run_ssgi("report", str(root / f"{scene}.xml"), *args, "--out", str(out), env=env)
        assert r.code == 0, r.stderr
        made[key] = out / "report.json"
    return root, env, made


def test_a_user_file_named_cornell_is_not_judged_by_the_library_bounds(reports):
    _, _, made = reports
    r = run_ssgi("check", "--report", str(made["cornell"]))
    assert r.code == 1
    assert "  ok    " not in r.stdout and "  FAIL  cornell" not in r.stdout
    assert len(r.stderr_lines) == 1
    line = r.stderr_lines[0]
    assert "of them name a scene the report holds with other content" in line
    assert "1 comparisons have no bound (cornell ssao)" in line
    only = run_ssgi("check", "--report", str(made["cornell"]), "--only-present")
    assert only.code == 1
    assert only.stderr_lines == ["ssgi: check: no bound judges a comparison of the report "
                                 "(scenes: cornell)"]
    # Nor with --allow-ungated: it passes comparisons without bounds beside judged ones, and
    # here nothing would be judged at all (the line says so; it had looked ignored).
    allowed = run_ssgi("check", "--report", str(made["cornell"]), "--only-present",
                       "--allow-ungated")
    assert allowed.code == 1
    assert allowed.stderr_lines == [only.stderr_lines[0] + "; --allow-ungated passes comparisons "
                                    "without bounds beside judged ones, not a check that judges "
                                    "none"]


@pytest.mark.parametrize("key", ["cornell", "base"])
def test_proposed_bounds_judge_the_user_scene_they_were_measured_on(reports, tmp_path, key):
    _, _, made = reports
    bounds = tmp_path / "mine.toml"
    p = run_ssgi("check", "--report", str(made[key]), "--propose", str(bounds))
    assert p.code == 0, p.stderr
    rows = tomllib.loads(bounds.read_text())["bound"]
    record = schema.load(made[key])["comparisons"][0]
    assert rows and all(b["scene_hash"] == record["scene_hash"] for b in rows)
    ok = run_ssgi("check", "--report", str(made[key]), "--thresholds", str(bounds))
    assert ok.code == 0, ok.stdout + ok.stderr
    assert f"check: {len(rows)} passed, 0 failed" in ok.stdout and ok.stderr == ""


def test_bounds_of_one_film_size_match_nothing_at_another(reports, tmp_path):
    _, _, made = reports
    bounds = tmp_path / "base16.toml"
    assert run_ssgi("check", "--report", str(made["base"]), "--propose", str(bounds)).code == 0
    r = run_ssgi("check", "--report", str(made["base24"]), "--thresholds", str(bounds))
    assert r.code == 1
    assert "bounds have no comparison in the report" in r.stderr
    assert "1 comparisons have no bound (base ssao)" in r.stderr


def test_a_baseline_of_another_film_size_is_refused_before_any_work(reports):
    root, env, made = reports
    r = run_ssgi("report", str(root / "base.xml"), *[a if a != "16" else "24" for a in ARGS],
                 "--out", str(root / "vs"), "--baseline", str(made["base"]), env=env)
    assert_bad_input(r, "holds no comparison of this report's scenes", "base 16x16",
                     "base 24x24")
    assert not (root / "vs" / "report.json").exists()


def test_a_baseline_of_other_settings_is_not_compared(reports, tmp_path):
    root, env, made = reports
    other = json.loads(made["base"].read_text())
    other["comparisons"][0]["settings"]["ssao"]["samples"] += 1
    (tmp_path / "other.json").write_text(json.dumps(other))
    r = run_ssgi("report", str(root / "base.xml"), *ARGS, "--out", str(tmp_path / "vs"),
                 "--baseline", str(tmp_path / "other.json"), env=env)
    # its one comparison not compared: the baseline checked nothing, which fails the report
    assert r.code == 1 and "a baseline that compared nothing" in r.stderr, r.stderr
    assert "1 comparisons not compared with the baseline" in r.stdout
    assert "other method settings (ssao)" in r.stdout
    rec = schema.load(tmp_path / "vs" / "report.json")["comparisons"][0]
    assert rec["baseline_delta"] is None and "settings" in rec["baseline_not_comparable"]
    same = run_ssgi("report", str(root / "base.xml"), *ARGS, "--out", str(tmp_path / "same"),
                    "--baseline", str(made["base"]), env=env)
    assert same.code == 0 and "not compared" not in same.stdout
    rec = schema.load(tmp_path / "same" / "report.json")["comparisons"][0]
    assert rec["baseline_delta"] and not rec.get("baseline_not_comparable")


@pytest.mark.parametrize("edit, said", [
    (lambda ref: ref["estimator"].update(cache_format=3), "cache format 3, integrator version 1"),
    (lambda ref: ref.pop("estimator"), "none recorded"),  # a baseline from before it was kept
])
def test_a_baseline_of_another_reference_estimator_is_not_compared(reports, tmp_path, edit,
                                                                   said):
    """Another estimate of the reference (the centre rays' square changed cornell's direct
    relMSE from 1.37e-3 to 9.9e-4 under an unchanged scene) is not a change of the method."""
    root, env, made = reports
    other = json.loads(made["base"].read_text())
    rec = other["comparisons"][0]
    assert rec["reference"]["estimator"]["cache_format"] >= 4
    edit(rec["reference"])
    (tmp_path / "other.json").write_text(json.dumps(other))
    r = run_ssgi("report", str(root / "base.xml"), *ARGS, "--out", str(tmp_path / "vs"),
                 "--baseline", str(tmp_path / "other.json"), env=env)
    assert r.code == 1 and "a baseline that compared nothing" in r.stderr, r.stderr  # its one
    rec = schema.load(tmp_path / "vs" / "report.json")["comparisons"][0]
    assert rec["baseline_delta"] is None
    assert f"another reference estimator ({said} against" in rec["baseline_not_comparable"]
