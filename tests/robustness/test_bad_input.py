"""The bad-input catalogue: one table over every command (scenes, reference, render, compare,
sweep, report, check). Each row runs the real ``ssgi`` CLI in a subprocess and must give exit
code 2, exactly one line on stderr naming what was wrong, no traceback, and leave no partial
file in the output or cache folder. Corrupt cache entries are not bad input: DESIGN says they
are detected and re-rendered (with a warning), never silently used; they are their own rows.

The subprocesses of all rows run concurrently in one module fixture (most of their time is
interpreter and Mitsuba start-up); each row's test then judges its own result.
"""
from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from groundtruth import exr
from groundtruth.reference import META_FIELDS
from scenes.registry import BUILTIN_DIR
from tests.helpers import assert_bad_input, run_ssgi

from .conftest import partial_files, valid_cache_entries

NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json",
          "LIBGL_DRIVERS_PATH": "/nonexistent", "EGL_PLATFORM": "surfaceless"}


@dataclass
class Case:
    id: str
    args: list  # "{d}" is replaced by the case's own folder
    fragments: tuple  # must appear in the one stderr line
    env: dict = field(default_factory=dict)


def _files(d: Path) -> None:
    """The inputs the rows refer to, written into the case folder ``d``."""
    near = (BUILTIN_DIR / "hard-near-mirror.xml").read_text()
    (d / "malformed.xml").write_text('<scene version="3.0.0"><shape type="sphere"')
    (d / "unknown_plugin.xml").write_text(near.replace('<shape type="sphere"', '<shape type="teapotx"'))
    (d / "dielectric.xml").write_text(near.replace('<bsdf type="conductor"/>',
                                                   '<bsdf type="dielectric"/>', 1))
    (d / "nan_radius.xml").write_text(near.replace('name="radius" value="0.45"',
                                                   'name="radius" value="nan"'))
    (d / "inf_light.xml").write_text(near.replace('name="intensity" value="8"',
                                                  'name="intensity" value="inf"'))
    # Copied away from their meshes/ and textures/ folders: the referenced files are missing.
    shutil.copy(BUILTIN_DIR / "hard-degenerate.xml", d / "missing_mesh.xml")
    shutil.copy(BUILTIN_DIR / "normal-mapped.xml", d / "missing_texture.xml")
    (d / "bad.toml").write_text("version = 1\n[[bound]\nscene = 'cornell'\n")
    bound = ('version = 1\n[[bound]]\nscene = "{s}"\nmethod = "ssdo"\nmetric = "{m}"\n'
             'max = 0.5\nreason = "test"\n')
    (d / "unknown_scene.toml").write_text(bound.format(s="no-such-scene", m="rmse"))
    (d / "unknown_metric.toml").write_text(bound.format(s="cornell", m="no_such_metric"))
    (d / "ok.toml").write_text(bound.format(s="cornell", m="rmse"))
    (d / "vacuous.toml").write_text(bound.format(s="cornell", m="flip_hdr").replace("0.5", "1.156"))
    (d / "no_nulls.json").write_text(
        '{"schema": "ssgi-validate/report", "schema_version": 1, "comparisons": [{"scene": '
        '"cornell", "method": "ssdo", "metrics": []}]}\n')
    (d / "a_file").write_text("a regular file: nothing can be created below it\n")
    (d / "not_a_report.json").write_text('{"schema": "something-else"}\n')
    (d / "truncated.json").write_text('{"schema": "ssgi-validate/report", "compar')


CASES = [
    # scenes: files Mitsuba or the translator refuse
    Case("scenes-malformed-xml", ["scenes", "{d}/malformed.xml"], ("malformed XML",)),
    Case("scenes-unknown-plugin", ["scenes", "{d}/unknown_plugin.xml"], ("teapotx",)),
    Case("scenes-unsupported-bsdf", ["scenes", "{d}/dielectric.xml"], ("SmoothDielectric", "not supported")),
    Case("scenes-missing-mesh", ["scenes", "{d}/missing_mesh.xml"], ("degenerate.obj",)),
    Case("scenes-missing-texture", ["scenes", "{d}/missing_texture.xml"], ("bumps_normal.exr",)),
    Case("scenes-nan-in-file", ["scenes", "{d}/nan_radius.xml"], ("near_mirror", "finite")),
    Case("scenes-inf-in-file", ["scenes", "{d}/inf_light.xml"], ("emitter", "intensity", "finite")),
    Case("scenes-unknown-scene", ["scenes", "no-such-scene"], ("unknown scene 'no-such-scene'",)),
    Case("scenes-missing-file", ["scenes", "{d}/absent.xml"], ("does not exist",)),
    # render: sizes, parameters, settings, output folder, EGL
    Case("render-res-zero", ["render", "cornell", "--res", "0", "--out", "{d}/out"], ("got 0x0",)),
    Case("render-res-negative", ["render", "cornell", "--res", "-8x8", "--out", "{d}/out"], ("got -8x8",)),
    Case("render-res-beyond-gl-limit", ["render", "cornell", "--res", "16385x4", "--out", "{d}/out"],
         ("16384", "16385x4")),
    Case("render-res-garbage", ["render", "cornell", "--res", "big", "--out", "{d}/out"], ("'big'",)),
    Case("render-nan-scene-parameter", ["render", "cornell", "--res", "8", "--scene-set", "light_y=nan",
                                        "--out", "{d}/out"], ("light_y", "finite", "nan")),
    Case("render-inf-scene-parameter", ["render", "cornell", "--res", "8", "--scene-set", "light_y=-inf",
                                        "--out", "{d}/out"], ("light_y", "finite")),
    Case("render-unknown-scene-parameter", ["render", "cornell", "--res", "8", "--scene-set", "nope=1",
                                            "--out", "{d}/out"], ("'nope'", "light_y")),
    Case("render-unknown-set-key", ["render", "cornell", "--res", "8", "--set", "nope=1", "--out", "{d}/out"],
         ("unknown setting 'nope'",)),
    Case("render-malformed-set", ["render", "cornell", "--res", "8", "--set", "radius", "--out", "{d}/out"],
         ("KEY=VALUE",)),
    Case("render-unknown-method", ["render", "cornell", "--method", "ssgi", "--res", "8", "--out", "{d}/out"],
         ("--method", "'ssgi'")),
    Case("render-out-below-a-file", ["render", "cornell", "--res", "8", "--out", "{d}/a_file/sub"],
         ("a_file/sub", "not writable")),
    Case("render-out-in-proc", ["render", "cornell", "--res", "8", "--out", "/proc/ssgi-out"],
         ("/proc/ssgi-out", "not writable")),
    Case("render-egl-unavailable", ["render", "cornell", "--res", "8", "--out", "{d}/out"],
         ("EGL", "libegl1 libegl-mesa0 libgl1-mesa-dri"), env=NO_EGL),
    # reference: components, spp, cache folder
    Case("reference-unknown-component", ["reference", "cornell", "--component", "glow", "--res", "8"],
         ("'glow'",)),
    Case("reference-spp-zero", ["reference", "cornell", "--component", "ao", "--res", "8", "--spp", "0"],
         ("--spp", "0")),
    Case("reference-spp-negative", ["reference", "cornell", "--component", "ao", "--res", "8", "--spp", "-4"],
         ("--spp", "-4")),
    Case("reference-unwritable-cache", ["reference", "cornell", "--component", "ao", "--res", "8",
                                        "--spp", "8"], ("cache directory", "not writable"),
         env={"SSGI_CACHE_DIR": "{d}/a_file/cache"}),
    # compare / sweep
    Case("compare-unknown-method", ["compare", "cornell", "--method", "rtgi", "--res", "8"], ("'rtgi'",)),
    Case("compare-unknown-set-key", ["compare", "cornell", "--method", "ssdo", "--res", "8", "--spp", "8",
                                     "--set", "ssdo.nope=2", "--out", "{d}/out"], ("'ssdo.nope'",)),
    Case("compare-bad-set-value", ["compare", "cornell", "--method", "ssao", "--res", "8", "--spp", "8",
                                   "--set", "radius=many", "--out", "{d}/out"], ("'radius'", "'many'")),
    Case("compare-nan-radius", ["compare", "cornell", "--method", "ssdo", "--res", "8", "--spp", "8",
                                "--set", "radius=nan", "--out", "{d}/out"], ("'radius'", "finite")),
    Case("compare-method-not-applicable", ["compare", "cornell", "--method", "ssr-hiz", "--res", "8"],
         ("does not apply",)),
    Case("compare-spp-zero", ["compare", "cornell", "--method", "ssao", "--res", "8", "--spp", "0",
                              "--out", "{d}/out"], ("--spp",)),
    Case("compare-out-below-a-file", ["compare", "cornell", "--method", "ssao", "--res", "8", "--spp", "8",
                                      "--out", "{d}/a_file/cmp"], ("a_file/cmp", "not writable")),
    Case("sweep-unknown-param", ["sweep", "cornell", "--method", "ssao", "--param", "nope=1,2", "--res", "8",
                                 "--spp", "8"], ("'nope'",)),
    Case("sweep-malformed-param", ["sweep", "cornell", "--method", "ssao", "--param", "radius=", "--res", "8"],
         ("NAME=V1,V2",)),
    Case("sweep-out-below-a-file", ["sweep", "cornell", "--method", "ssao", "--param", "radius=0.2,0.4",
                                    "--res", "8", "--spp", "8", "--no-mitsuba", "--out",
                                    "{d}/a_file/s.json"], ("a_file", "not a directory")),
    # report / check
    Case("report-spp-zero", ["report", "cornell", "--res", "8", "--spp", "0", "--out", "{d}/rep"], ("--spp",)),
    Case("report-unknown-scene", ["report", "no-such-scene", "--res", "8", "--out", "{d}/rep"],
         ("no-such-scene",)),
    Case("report-out-in-proc", ["report", "cornell", "--res", "8", "--out", "/proc/ssgi-report"],
         ("not writable",)),
    Case("report-baseline-not-a-report", ["report", "cornell", "--res", "8", "--out", "{d}/rep",
                                          "--baseline", "{d}/not_a_report.json"], ("not an ssgi report",)),
    Case("check-malformed-toml", ["check", "--thresholds", "{d}/bad.toml", "--report", "{d}/r.json"],
         ("malformed TOML",)),
    Case("check-thresholds-unknown-scene", ["check", "--thresholds", "{d}/unknown_scene.toml",
                                            "--report", "{d}/r.json"], ("unknown scene 'no-such-scene'",)),
    Case("check-thresholds-unknown-metric", ["check", "--thresholds", "{d}/unknown_metric.toml",
                                             "--report", "{d}/r.json"], ("unknown metric 'no_such_metric'",)),
    Case("check-missing-thresholds", ["check", "--thresholds", "{d}/absent.toml", "--report", "{d}/r.json"],
         ("does not exist",)),
    Case("check-missing-report", ["check", "--thresholds", "{d}/ok.toml", "--report", "{d}/absent.json"],
         ("does not exist",)),
    Case("check-truncated-report", ["check", "--thresholds", "{d}/ok.toml", "--report", "{d}/truncated.json"],
         ("not valid JSON",)),
    Case("check-vacuous-bound", ["check", "--thresholds", "{d}/vacuous.toml", "--report",
                                 "{d}/truncated.json"], ("flip_hdr max 1.156 >= 1",)),
    Case("check-propose-without-nulls", ["check", "--report", "{d}/no_nulls.json", "--propose",
                                         "{d}/out/p.toml"], ("no null outputs",)),
    Case("check-junit-below-a-file", ["check", "--thresholds", "{d}/ok.toml", "--report",
                                      "{d}/truncated.json", "--junit", "{d}/a_file/j.xml"],
         ("not a directory",)),
]


def _fill(value: str, d: Path) -> str:
    return value.replace("{d}", str(d))


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory, cache_dir):
    """case id -> (CliResult, case folder, cache folder), all rows run four at a time."""
    def run(case: Case):
        d = tmp_path_factory.mktemp(case.id)
        _files(d)
        cache = d / "cache"
        env = {"SSGI_CACHE_DIR": str(cache), **{k: _fill(v, d) for k, v in case.env.items()}}
        return case.id, (run_ssgi(*[_fill(a, d) for a in case.args], env=env, timeout=300), d, cache)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(run, CASES))


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(outcomes, case):
    result, d, cache = outcomes[case.id]
    assert_bad_input(result, *case.fragments)
    assert "Traceback" not in result.stdout
    # Nothing half-written: no temporaries, no unreadable image or JSON; no output at all.
    assert partial_files(d, cache, ignore=("truncated.json",)) == []  # that one is an input
    for out in ("out", "rep", "cmp"):
        produced = [p for p in (d / out).rglob("*") if p.is_file()] if (d / out).exists() else []
        assert produced == [], produced
    assert not (cache / "references").exists() or not any((cache / "references").glob("*.exr"))


def test_catalogue_covers_every_command():
    commands = {c.args[0] for c in CASES}
    assert commands >= {"scenes", "reference", "render", "compare", "sweep", "report", "check"}
    # Exactly: a row dropped by an edit must be a decision, not an accident.
    assert len(CASES) == 49 and len({c.id for c in CASES}) == len(CASES)


# -- corrupt cache entries: re-rendered with a warning, never used, never exit 2 ---------------

REF = ["reference", "ao-corner", "--component", "ao", "--res", "16", "--spp", "8"]
OTHER = ["reference", "cornell", "--component", "ao", "--res", "16", "--spp", "8"]


def _corrupt_truncate(entry: Path, other: Path) -> None:
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2])


def _corrupt_wrong_hash(entry: Path, other: Path) -> None:
    # A complete, readable EXR whose header is another scene's (its key and scene hash differ).
    shutil.copy(other, entry)


def _corrupt_garbage(entry: Path, other: Path) -> None:
    entry.write_bytes(b"\x76\x2f\x31\x01" + b"\0" * 100)  # EXR magic, then nothing valid


@pytest.fixture(scope="module")
def template_cache(tmp_path_factory):
    """A cache holding two valid entries (ao-corner and cornell ao at 16x16), copied per row."""
    path = tmp_path_factory.mktemp("template-cache")
    for args in (REF, OTHER):
        r = run_ssgi(*args, env={"SSGI_CACHE_DIR": str(path)})
        assert r.code == 0, r.stderr
    return path


@pytest.mark.parametrize("corrupt", [_corrupt_truncate, _corrupt_wrong_hash, _corrupt_garbage],
                         ids=["truncated-exr", "hash-mismatch", "garbage-after-magic"])
def test_corrupt_cache_entry_is_rerendered_with_a_warning(tmp_path, template_cache, corrupt):
    tmp_path = tmp_path / "cache"
    shutil.copytree(template_cache, tmp_path)
    env = {"SSGI_CACHE_DIR": str(tmp_path)}
    entries = valid_cache_entries(tmp_path)
    assert len(entries) == 2
    key = next(k for k, m in entries.items() if m["scene"] == "ao-corner")
    entry = tmp_path / "references" / f"{key}.exr"
    good = entry.read_bytes()
    corrupt(entry, tmp_path / "references" / f"{next(k for k in entries if k != key)}.exr")

    again = run_ssgi(*REF, env=env)
    assert again.code == 0, again.stderr
    assert "Traceback" not in again.stderr
    warnings = [ln for ln in again.stderr_lines if ln.startswith("ssgi: warning:")]
    assert len(warnings) == 1 and "unusable" in warnings[0] and key in warnings[0], again.stderr
    # The entry is whole again, its header matches its key, and it is the same render.
    after = valid_cache_entries(tmp_path)
    assert set(after) == set(entries)
    path_good = tmp_path.parent / "good.exr"
    path_good.write_bytes(good)
    m0, _, _ = exr.read(path_good, META_FIELDS)
    m1, _, _ = exr.read(entry, META_FIELDS)
    for name in m0:
        np.testing.assert_array_equal(m0[name], m1[name])
    path_good.unlink()
    assert partial_files(tmp_path) == []
    # And the next run is a plain cache hit: no warning.
    hit = run_ssgi(*REF, env=env)
    assert hit.code == 0 and not [ln for ln in hit.stderr_lines if "warning" in ln], hit.stderr
