"""The bad-input and fault catalogue: one table over every command (scenes, reference, render,
compare, sweep, report, check). Each row runs the real ``ssgi`` CLI in a subprocess (some
under a resource limit, one machine fault of :mod:`tests.robustness.fault_cli`, a signal or
another user) and must give its exit code (2, bad input, unless the row says otherwise: README
"Exit codes"), exactly one line on stderr naming what was wrong (none on exit 0, where the
fragments are in stdout), no traceback, and leave no partial file in the output or cache
folder; a refused or interrupted command writes nothing at all. Corrupt cache entries are not
bad input: DESIGN says they are detected and re-rendered (with a warning), never silently
used; they are their own rows below the table.

Rows marked "fuzzer" are the violations the contract fuzzer (tests/robustness/fuzz.py) found
while it was built, each kept here as the smallest input that showed it.

The subprocesses of all rows run concurrently in one module fixture (most of their time is
interpreter and Mitsuba start-up); each row's test then judges its own result.
"""
from __future__ import annotations

import json
import os
import re
import resource
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from groundtruth import exr
from groundtruth.reference import META_FIELDS
from scenes.assets import write_exr
from scenes.registry import BUILTIN_DIR
from tests.helpers import REPO, SSGI, CliResult, run_ssgi

from .conftest import partial_files, valid_cache_entries

NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json",
          "LIBGL_DRIVERS_PATH": "/nonexistent", "EGL_PLATFORM": "surfaceless"}
FAULT_CLI = [SSGI[0], "-m", "tests.robustness.fault_cli"]


@dataclass
class Case:
    id: str
    args: list  # "{d}" is replaced by the case's own folder
    fragments: tuple  # must appear in the one stderr line (in stdout on exit 0)
    env: dict = field(default_factory=dict)
    code: int = 2
    setup: Callable | None = None  # setup(d) -> extra env, before the run
    limits: dict = field(default_factory=dict)  # resource -> limit, in the subprocess
    fault: str | None = None  # a tests.robustness.fault_cli fault
    signal: int | None = None  # sent when the SSGI_FAULT_PAUSE marker appears
    as_nobody: bool = False  # run as user nobody (root writes any folder)


def _report(*records) -> str:
    return json.dumps({"schema": "ssgi-validate/report", "schema_version": 1,
                       "comparisons": list(records)}) + "\n"


def _metric(name="rmse", value=0.1, floor=0.001) -> dict:
    return {"name": name, "value": value, "params": {}, "noise_floor": floor, "mask_pixels": 64,
            "lower_is_better": True, "signed": False, "floor_method": "analytic"}


def _record(scene="base", method="ssao", **extra) -> dict:
    return {"scene": scene, "method": method, "metrics": [_metric()], "resolution": [16, 16],
            "nulls": {"black": {"reference": {"rmse": 0.5}},
                      **{n: {"equals_output": True} for n in ("half", "double", "shifted", "off")}},
            **extra}


def _files(d: Path) -> None:
    """The inputs the rows refer to, written into the case folder ``d``."""
    near = (BUILTIN_DIR / "hard-near-mirror.xml").read_text()
    cornell = (BUILTIN_DIR / "cornell.xml").read_text()
    (d / "malformed.xml").write_text('<scene version="3.0.0"><shape type="sphere"')
    # cornell without its light: an SSDO comparison is not judged, so a sweep has nothing
    (d / "dark.xml").write_text(re.sub(r'<emitter type="point">.*?</emitter>', "", cornell,
                                       flags=re.S))
    (d / "zero_samples.xml").write_text(cornell.replace('<default name="spp" value="64"/>',
                                                        '<default name="spp" value="0"/>'))
    # Mitsuba takes the first of two defaults of one name
    (d / "zero_samples_first.xml").write_text(cornell.replace(
        '<default name="spp" value="64"/>', '<default name="spp" value="0"/>'
                                            '<default name="spp" value="5"/>'))
    (d / "unknown_plugin.xml").write_text(near.replace('<shape type="sphere"', '<shape type="teapotx"'))
    (d / "dielectric.xml").write_text(near.replace('<bsdf type="conductor"/>',
                                                   '<bsdf type="dielectric"/>', 1))
    (d / "nan_radius.xml").write_text(near.replace('name="radius" value="0.45"',
                                                   'name="radius" value="nan"'))
    (d / "inf_light.xml").write_text(near.replace('name="intensity" value="8"',
                                                  'name="intensity" value="inf"'))
    # beyond float32: Mitsuba reads it as inf, so the file's text cannot be echoed
    (d / "huge_position.xml").write_text(cornell.replace('x="0" y="$light_y" z="0.2"',
                                                         'x="1e300" y="$light_y" z="0.2"'))
    (d / "huge_light.xml").write_text(cornell.replace('name="intensity" value="3.0"',
                                                      'name="intensity" value="1e30"'))
    (d / "negative_light.xml").write_text(cornell.replace('name="intensity" value="3.0"',
                                                          'name="intensity" value="-5"'))
    (d / "zero_light.xml").write_text(cornell.replace('name="intensity" value="3.0"',
                                                      'name="intensity" value="0"'))
    (d / "dark.xml").write_text(cornell[:cornell.index("    <emitter")] + "</scene>\n")
    (d / "negative_point_light.xml").write_text((BUILTIN_DIR / "hard-albedo.xml").read_text()
                                                .replace("</scene>", '<emitter type="point">'
                                                         '<rgb name="intensity" value="1, -1e9, 1"/>'
                                                         "</emitter></scene>"))
    grazing = (BUILTIN_DIR / "grazing.xml").read_text()
    (d / "added_negative_emitter.xml").write_text(grazing.replace(
        "</scene>", '<emitter type="directional"><rgb name="irradiance" value="-1, 1, 1"/>'
                    "</emitter></scene>"))
    (d / "dev_zero_mesh.xml").write_text(cornell.replace(
        "</scene>", '<shape type="obj"><string name="filename" value="/dev/zero"/></shape>'
                    "</scene>"))
    deep, wrapped = '<bsdf type="diffuse"/>', '<bsdf type="diffuse"/>'
    for i in range(50):  # twosided and spheres nested in turn, as the fuzzer made them
        deep = f'<shape type="sphere">{deep}</shape>' if i % 3 else \
            f'<bsdf type="twosided">{deep}</bsdf>'
    for _ in range(5):
        wrapped = f'<bsdf type="twosided">{wrapped}</bsdf>'
    (d / "deep.xml").write_text(cornell.replace("</scene>", f'<shape type="sphere">{deep}'
                                                            "</shape></scene>"))
    (d / "wrappers.xml").write_text(cornell.replace("</scene>", f'<shape type="sphere">{wrapped}'
                                                                "</shape></scene>"))
    (d / "principled_missing_texture.xml").write_text(cornell.replace(
        "</scene>", '<shape type="sphere"><bsdf type="principled"><texture type="bitmap" '
                    'name="base_color"><string name="filename" value="textures/no_base.exr"/>'
                    "</texture></bsdf></shape></scene>"))
    (d / "dielectric_in_blend.xml").write_text(cornell.replace(
        "</scene>", '<shape type="sphere"><bsdf type="blendbsdf"><float name="weight" '
                    'value="0.5"/><bsdf type="diffuse"/><bsdf type="dielectric"/></bsdf>'
                    "</shape></scene>"))
    (d / "principled_clearcoat.xml").write_text(cornell.replace(
        "</scene>", '<shape type="sphere"><bsdf type="principled"><float name="clearcoat" '
                    'value="0.3"/></bsdf></shape></scene>'))
    (d / "huge_film.xml").write_text(cornell.replace('name="width" value="128"',
                                                     'name="width" value="100000"'))
    (d / ("n" * 200 + ".xml")).write_text(cornell)
    (d / "cornell.xml").write_text((BUILTIN_DIR / "ao-corner.xml").read_text())
    (d / "copy.xml").write_text((BUILTIN_DIR / "ao-corner.xml").read_text())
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
    (d / "bound_list.toml").write_text("version = 1\nbound = [1, 2]\n")
    (d / "base.toml").write_text(bound.format(s="base", m="rmse").replace("ssdo", "ssao")
                                 .replace("0.5", "0.2"))
    (d / "no_nulls.json").write_text(
        '{"schema": "ssgi-validate/report", "schema_version": 1, "comparisons": [{"scene": '
        '"cornell", "method": "ssdo", "metrics": []}]}\n')
    (d / "good.json").write_text(_report(_record()))
    (d / "numbers.json").write_text(_report().replace("[]", "[1, 2, 3]"))
    (d / "no_metrics.json").write_text(_report({"scene": "base", "method": "ssao"}))
    (d / "null_value.json").write_text(_report(_record(metrics=[_metric(value=None)])))
    # the fuzzer's case (seed 14, case 146): a list where the metric's name goes was a TypeError
    (d / "list_name.json").write_text(_report(_record(metrics=[{**_metric(), "name": []}])))
    (d / "text_value.json").write_text(_report(_record(metrics=[_metric(value="x")])))
    (d / "scene_number.json").write_text(_report(_record(scene=1)))
    (d / "scene_table.json").write_text(_report(_record(scene={"a": 1})))
    (d / "null_text.json").write_text(_report(_record(nulls={"black": "x"})))
    # integers beyond any float, and beyond what Python converts (4300 digits): exit 70 before
    (d / "huge_value.json").write_text(_report(_record(metrics=[_metric(value=10 ** 400)])))
    (d / "digits_value.json").write_text(_report(_record()).replace('"value": 0.1', '"value": '
                                                                     + "9" * 5000))
    (d / "digits.toml").write_text(bound.format(s="cornell", m="rmse").replace("0.5", "9" * 5000))
    (d / "null_negative.json").write_text(_report(_record(
        nulls={"black": {"reference": {"rmse": -1}}})))
    (d / "null_unknown_metric.json").write_text(_report(_record(
        nulls={"black": {"reference": {"speed": 3}}})))
    (d / "mask_text.json").write_text(_report(_record(metrics=[{**_metric(), "mask_pixels": "x"}])))
    (d / "user_cornell.json").write_text(_report(_record(scene="cornell",
                                                         scene_hash="ab" * 32)))
    (d / "other_size_baseline.json").write_text(_report(_record(scene="ao-corner",
                                                                scene_hash="cd" * 32)))
    (d / "other_scenes_baseline.json").write_text(_report(_record(scene="cornell")))
    (d / "unhashed_baseline.json").write_text(_report(_record(scene="ao-corner",
                                                              resolution=[8, 8])))
    (d / "other_content_baseline.json").write_text(_report(_record(
        scene="ao-corner", resolution=[8, 8], scene_hash="ef" * 32)))
    (d / "a_file").write_text("a regular file: nothing can be created below it\n")
    (d / "not_a_report.json").write_text('{"schema": "something-else"}\n')
    (d / "truncated.json").write_text('{"schema": "ssgi-validate/report", "compar')
    # -- the CLI review's inputs (session 16)
    ao = (BUILTIN_DIR / "ao-corner.xml").read_text()
    (d / "sphere_radius_zero.xml").write_text(ao.replace(
        "</scene>", '<shape type="sphere"><float name="radius" value="0"/></shape></scene>'))
    (d / "tiny_direction.xml").write_text(ao.replace(
        "</scene>", '<emitter type="directional"><vector name="direction" x="1e-30" y="0" '
                    'z="0"/></emitter></scene>'))
    (d / "scaled_directional.xml").write_text(ao.replace(
        "</scene>", '<emitter type="directional"><transform name="to_world"><scale value="2"/>'
                    '<lookat origin="0,3,0" target="0,0,0" up="0,0,1"/></transform></emitter>'
                    "</scene>"))
    texels = np.full((4, 4, 3), 0.5, np.float32)
    texels[1, 2] = np.nan
    write_exr(d / "nan_texels.exr", texels)
    (d / "nan_texture.xml").write_text(ao.replace(
        "</scene>", '<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" '
                    'name="reflectance"><string name="filename" value="nan_texels.exr"/>'
                    '<boolean name="raw" value="true"/></texture></bsdf></shape></scene>'))
    (d / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (d / "deep.toml").write_text("version = 1\nx = " + "[" * 100_000 + "]" * 100_000 + "\n")
    (d / "scene_newline.json").write_text(_report(_record(scene="x\ny")))
    (d / "version_true.toml").write_text(bound.format(s="cornell", m="rmse")
                                         .replace("version = 1", "version = true"))
    spec = oiio.ImageSpec(8, 8, 3, "float")
    spec.x, spec.y = 2, 3  # pixels displaced inside their display window
    spec.full_x, spec.full_y, spec.full_width, spec.full_height = 0, 0, 8, 8
    out = oiio.ImageOutput.create(str(d / "window.exr"))
    out.open(str(d / "window.exr"), spec)
    out.write_image(np.full((8, 8, 3), 0.5, np.float32))
    out.close()
    for name, attrs in (("gtao_as_ssao.exr", {"ssgi:method": "gtao"}),
                        ("settings_not_json.exr", {"ssgi:settings": "{oops"}),
                        ("settings_deep.exr", {"ssgi:settings": "[" * 5000}),
                        ("settings_nan.exr", {"ssgi:settings": '{"ssao": {"radius": NaN}}'}),
                        ("settings_inf.exr", {"ssgi:settings": '{"ssao": {"radius": 1e999}}'}),
                        ("settings_nested.exr", {"ssgi:settings": '{"ssao": {"note": ' +
                                                 "[" * 600 + "]" * 600 + "}}"}),
                        ("radius_huge.exr",
                         {"ssgi:settings": '{"ssao": {"radius": 1' + "0" * 400 + "}}"})):
        spec = oiio.ImageSpec(8, 8, 1, "float")
        spec.channelnames = ("ao.Y",)
        for k, v in attrs.items():
            spec.attribute(k, v)
        out = oiio.ImageOutput.create(str(d / name))
        out.open(str(d / name), spec)
        out.write_image(np.full((8, 8, 1), 0.5, np.float32))
        out.close()
    (d / "unbounded").mkdir()  # an int setting with no max: --set takes what a uniform takes
    user = REPO / "tests" / "reports" / "user_method"
    (d / "unbounded" / "method.toml").write_text(
        (user / "method.toml").read_text().replace("max = 64\n", ""))
    shutil.copy(user / "ao.frag", d / "unbounded" / "ao.frag")
    (d / "outside").mkdir()
    (d / "outside" / "method.toml").write_text(
        'name = "my-ao"\nlike = "ssao"\nshader = "/etc/hostname"\ninputs = ["position"]\n')


def _an_empty_folder(d: Path) -> dict:
    (d / "empty").mkdir()
    return {}


def _images_is_a_file(d: Path) -> dict:
    (d / "rep").mkdir()
    (d / "rep" / "images").write_text("not a folder\n")
    return {}


def _baseline_in_the_output(d: Path) -> dict:
    (d / "rep").mkdir()
    shutil.copy(d / "other_size_baseline.json", d / "rep" / "report.json")
    return {}


def _cache_name_is_a_folder(suffix: str):
    def setup(d: Path) -> dict:
        from groundtruth.reference import prepare

        p = prepare("ao-corner", "ao", resolution=(8, 8), spp=8, cache_dir=d / "cache",
                    footprint="centre")
        (p.path.with_suffix(suffix) / "inside").mkdir(parents=True)
        return {}
    return setup


_READ_ONLY: list[Path] = []  # folders outside pytest's 0700 one, removed at the end


def _read_only_cache(d: Path) -> dict:
    root = Path(tempfile.mkdtemp(prefix="ssgi-read-only-"))
    _READ_ONLY.append(root)
    root.chmod(0o755)
    cache, home = root / "cache", root / "home"
    r = run_ssgi("reference", "ao-corner", "--component", "ao", "--res", "8", "--spp", "8",
                 env={"SSGI_CACHE_DIR": str(cache)})
    assert r.code == 0, r.stderr
    home.mkdir()
    if os.geteuid() == 0:
        os.chown(home, 65534, 65534)
    for p in [cache, *cache.rglob("*")]:
        p.chmod(0o555 if p.is_dir() else 0o444)
    return {"SSGI_CACHE_DIR": str(cache), "HOME": str(home)}


CASES = [
    # scenes: files Mitsuba or the translator refuse
    Case("scenes-malformed-xml", ["scenes", "{d}/malformed.xml"], ("malformed XML",)),
    Case("scenes-unknown-plugin", ["scenes", "{d}/unknown_plugin.xml"], ("teapotx",)),
    Case("scenes-unsupported-bsdf", ["scenes", "{d}/dielectric.xml"], ("SmoothDielectric", "not supported")),
    Case("scenes-missing-mesh", ["scenes", "{d}/missing_mesh.xml"], ("degenerate.obj",)),
    Case("scenes-missing-texture", ["scenes", "{d}/missing_texture.xml"], ("bumps_normal.exr",)),
    Case("scenes-nan-in-file", ["scenes", "{d}/nan_radius.xml"], ("near_mirror", "finite")),
    Case("scenes-inf-in-file", ["scenes", "{d}/inf_light.xml"], ("emitter", "intensity", "finite")),
    # had said "got NaN or Inf", echoing no value and not why a finite number was infinite
    Case("scenes-position-beyond-float32", ["scenes", "{d}/huge_position.xml"],
         ("emitter 0 (point), parameter 'position': must be finite; got inf (written so, or a "
          "number beyond float32's", "such as 1e300, which Mitsuba reads as inf)")),
    Case("scenes-unknown-scene", ["scenes", "no-such-scene"], ("unknown scene 'no-such-scene'",)),
    Case("scenes-missing-file", ["scenes", "{d}/absent.xml"], ("does not exist",)),
    # Mitsuba's multijitter divides by the file's count: 0 would kill the process (SIGFPE)
    Case("scenes-zero-sample-count", ["scenes", "{d}/zero_samples.xml"],
         ("sample_count must be at least 1", "got 0", "multijitter")),
    Case("scenes-zero-sample-count-first-default", ["scenes", "{d}/zero_samples_first.xml"],
         ("sample_count must be at least 1", "got 0 (default 'spp')")),
    Case("render-zero-sample-count-parameter", ["render", "cornell", "--res", "8", "--scene-set",
                                                "spp=0", "--out", "{d}/out"],
         ("sample_count must be at least 1", "got 0")),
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
    Case("render-unknown-method", ["render", "cornell", "--method", "rtgi", "--res", "8", "--out", "{d}/out"],
         ("--method", "'rtgi'")),
    # the refused run must leave the user's own empty folder (reached through a missing one)
    Case("compare-out-through-a-missing-folder", ["compare", "cornell", "--method", "rtgi",
                                                  "--out", "{d}/new/../empty"],
         ("--method", "'rtgi'"), setup=_an_empty_folder),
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
    Case("compare-int-setting-infinite", ["compare", "cornell", "--method", "ssao", "--res", "8",
                                          "--spp", "8", "--set", "samples=-inf", "--out", "{d}/out"],
         ("'samples'", "finite", "'-inf'")),
    Case("report-a-scene-twice", ["report", "ao-corner", "ao-corner", "--res", "8", "--spp", "8",
                                  "--out", "{d}/rep"], ("'ao-corner' is given twice",)),
    Case("report-method-for-no-scene", ["report", "ao-corner", "--method", "ssr-hiz", "--res", "8",
                                        "--spp", "8", "--out", "{d}/rep"],
         ("--method ssr-hiz applies to none of the scenes (ao-corner)",)),
    Case("report-out-empty", ["report", "ao-corner", "--res", "8", "--out", ""],
         ("'--out'", "empty path")),
    Case("compare-method-empty", ["compare", "cornell", "--method", "", "--res", "8",
                                  "--out", "{d}/new/folder"], ("unknown method ''",)),
    Case("compare-method-not-applicable", ["compare", "cornell", "--method", "ssr-hiz", "--res", "8"],
         ("does not apply",)),
    Case("compare-spp-zero", ["compare", "cornell", "--method", "ssao", "--res", "8", "--spp", "0",
                              "--out", "{d}/out"], ("--spp",)),
    Case("compare-out-below-a-file", ["compare", "cornell", "--method", "ssao", "--res", "8", "--spp", "8",
                                      "--out", "{d}/a_file/cmp"], ("a_file/cmp", "not writable")),
    Case("sweep-unknown-param", ["sweep", "cornell", "--method", "ssao", "--param", "nope=1,2", "--res", "8",
                                 "--spp", "8"], ("'nope'",)),
    Case("sweep-zero-spp", ["sweep", "cornell", "--method", "ssao", "--param", "samples=4,8",
                            "--spp", "0", "--res", "8"], ("--spp must be positive; got 0",)),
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
                                          "--baseline", "{d}/not_a_report.json"],
         ("ssgi: error: --baseline ", "not_a_report.json is not an ssgi report")),
    Case("report-baseline-missing", ["report", "cornell", "--res", "8", "--out", "{d}/rep",
                                     "--baseline", "{d}/nowhere.json"],
         ("ssgi: error: --baseline ", "nowhere.json does not exist")),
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
    # -- issue 19: tracebacks -----------------------------------------------------------------
    Case("reference-huge-light", ["reference", "{d}/huge_light.xml", "--component", "indirect1",
                                  "--res", "8", "--spp", "8"],
         ("huge_light.xml", "emitter 0 ('point')", "'intensity'", "[0, 1e+09]", "1e+30")),
    Case("reference-out-of-memory", ["reference", "cornell", "--component", "indirect1", "--res",
                                     "1024", "--spp", "8", "--passes", "2"],
         ("out of resources: out of memory", "--res"), code=3,
         limits={resource.RLIMIT_AS: 2500 << 20}),
    Case("render-gpu-out-of-memory", ["render", "cornell", "--res", "8", "--out", "{d}/out"],
         ("out of resources: GPU memory", "GL_OUT_OF_MEMORY"), code=3, fault="gl-out-of-memory"),
    Case("render-gl-driver-error", ["render", "cornell", "--res", "8", "--out", "{d}/out"],
         ("internal error: Error:", "SSGI_DEBUG=1"), code=70, fault="gl-error"),
    Case("reference-cache-entry-is-a-folder", ["reference", "ao-corner", "--component", "ao",
                                               "--res", "8", "--spp", "8"],
         (".exr is not a regular file", "remove it"), setup=_cache_name_is_a_folder(".exr")),
    Case("reference-cache-lock-is-a-folder", ["reference", "ao-corner", "--component", "ao",
                                              "--res", "8", "--spp", "8"],
         (".lock is not a regular file", "remove it"), setup=_cache_name_is_a_folder(".lock")),
    # -- issue 19: output paths of the wrong kind, found before the work ----------------------
    Case("sweep-out-is-a-folder", ["sweep", "cornell", "--method", "ssao", "--param",
                                   "radius=0.2,0.4", "--res", "8", "--spp", "8", "--no-mitsuba",
                                   "--out", "{d}"], ("--out", "is a directory")),
    Case("check-junit-is-a-folder", ["check", "--thresholds", "{d}/base.toml", "--report",
                                     "{d}/good.json", "--junit", "{d}"], ("--junit", "is a directory")),
    Case("check-propose-is-a-folder", ["check", "--report", "{d}/good.json", "--propose", "{d}"],
         ("--propose", "is a directory")),
    Case("report-images-is-a-file", ["report", "ao-corner", "--res", "8", "--spp", "8", "--out",
                                     "{d}/rep"], ("rep/images", "not a directory"),
         setup=_images_is_a_file),
    # -- issue 19: an output over an input ----------------------------------------------------
    Case("check-junit-over-the-report", ["check", "--thresholds", "{d}/base.toml", "--report",
                                         "{d}/good.json", "--junit", "{d}/good.json"],
         ("--junit", "good.json is also an input")),
    Case("check-propose-over-the-report", ["check", "--report", "{d}/good.json", "--propose",
                                           "{d}/good.json"], ("--propose", "also an input")),
    Case("sweep-not-judged", ["sweep", "{d}/dark.xml", "--method", "ssdo", "--param",
                              "samples=4,8", "--res", "8", "--spp", "8", "--repeats", "1",
                              "--no-mitsuba"],
         ("dark ssdo is not judged (the scene emits no light", "a sweep has no error to measure")),
    Case("sweep-out-over-the-scene", ["sweep", "{d}/copy.xml", "--method", "ssao", "--param",
                                      "radius=0.2", "--res", "8", "--spp", "8", "--no-mitsuba",
                                      "--out", "{d}/copy.xml"], ("--out", "copy.xml is also an input")),
    Case("report-baseline-is-the-output", ["report", "ao-corner", "--res", "8", "--spp", "8",
                                           "--out", "{d}/rep", "--baseline", "{d}/rep/report.json"],
         ("report.json is also an input",), setup=_baseline_in_the_output),
    # -- issue 19: a full disk (the file size limit) ------------------------------------------
    Case("reference-file-size-limit", ["reference", "cornell", "--component", "ao", "--res", "64",
                                       "--spp", "8"], ("out of resources", "file size limit"),
         code=3, limits={resource.RLIMIT_FSIZE: 8 << 10}),
    Case("report-file-size-limit", ["report", "ao-corner", "--res", "16", "--spp", "8",
                                    "--method", "ssao", "--out", "{d}/rep"],
         ("out of resources", "file size limit"), code=3,
         limits={resource.RLIMIT_FSIZE: 8 << 10}),
    # -- issue 19: reports and thresholds of the right schema tag but the wrong structure ------
    Case("check-comparisons-are-numbers", ["check", "--report", "{d}/numbers.json"],
         ("comparisons[0] must be a comparison", "got int 1")),
    Case("check-comparison-without-metrics", ["check", "--report", "{d}/no_metrics.json"],
         ("comparisons[0] (base ssao) has no 'metrics'",)),
    Case("check-metric-value-null", ["check", "--report", "{d}/null_value.json"],
         ("comparisons[0].metrics[0].value (rmse) must be a finite number", "got null")),
    Case("check-metric-name-a-list", ["check", "--report", "{d}/list_name.json"],
         ("comparisons[0].metrics[0].name must be one of", "got list []")),
    Case("check-bound-is-a-number", ["check", "--thresholds", "{d}/bound_list.toml", "--report",
                                     "{d}/good.json"], ("bound 1 must be a table",)),
    # -- issue 19: identity: the scene's content and film size, not its file name -------------
    Case("check-user-cornell-is-not-the-library-cornell", ["check", "--report",
                                                           "{d}/user_cornell.json"],
         ("bounds have no comparison", "other content", "1 comparisons have no bound"), code=1),
    Case("check-user-scene-bounds-judge-it", ["check", "--report", "{d}/good.json", "--thresholds",
                                              "{d}/base.toml"], ("check: 1 passed, 0 failed",),
         code=0),
    Case("report-baseline-of-another-film-size", ["report", "ao-corner", "--res", "8", "--spp", "8",
                                                  "--out", "{d}/rep", "--baseline",
                                                  "{d}/other_size_baseline.json"],
         ("holds no comparison of this report's scenes", "ao-corner 16x16", "ao-corner 8x8")),
    Case("report-baseline-without-scene-hash", ["report", "ao-corner", "--res", "8", "--spp",
                                                "8", "--out", "{d}/rep", "--baseline",
                                                "{d}/unhashed_baseline.json"],
         ("its ao-corner has no scene_hash",)),
    Case("report-baseline-of-other-content", ["report", "ao-corner", "--res", "8", "--spp", "8",
                                              "--out", "{d}/rep", "--baseline",
                                              "{d}/other_content_baseline.json"],
         ("its ao-corner has scene_hash efefefefefef, this one", "a file it references differs")),
    Case("report-baseline-of-other-scenes", ["report", "ao-corner", "--res", "8", "--spp", "8",
                                             "--out", "{d}/rep", "--baseline",
                                             "{d}/other_scenes_baseline.json"],
         ("holds no comparison of this report's scenes", "cornell 16x16")),
    Case("report-two-scenes-of-one-name", ["report", "cornell", "{d}/cornell.xml", "--res", "8",
                                           "--spp", "8", "--out", "{d}/rep"],
         ("two scenes are named 'cornell'", "rename one file")),
    # -- issue 19: misleading success --------------------------------------------------------
    Case("compare-no-light-is-not-judged", ["compare", "{d}/dark.xml", "--method", "direct",
                                            "--res", "8", "--spp", "8", "--out", "{d}/cmp"],
         ("not judged: the scene emits no light",), code=0),
    Case("compare-zero-intensity-is-not-judged", ["compare", "{d}/zero_light.xml", "--method",
                                                  "ssdo", "--res", "8", "--spp", "8", "--out",
                                                  "{d}/cmp"],
         ("not judged: the scene emits no light",), code=0),
    Case("scenes-negative-intensity", ["scenes", "{d}/negative_light.xml"],
         ("emitter 0 ('point')", "'intensity'", "[0, 1e+09]", "got -5")),
    Case("reference-negative-intensity-caches-nothing", ["reference", "{d}/negative_light.xml",
                                                         "--component", "direct", "--res", "8",
                                                         "--spp", "8"], ("got -5",)),
    Case("render-ssr-on-a-diffuse-scene", ["render", "cornell", "--method", "ssr-linear", "--res",
                                           "8", "--out", "{d}/out"], ("needs glossy materials",)),
    Case("render-set-a-key-twice", ["render", "cornell", "--res", "8", "--set", "radius=0.3",
                                    "--set", "radius=0.4", "--out", "{d}/out"],
         ("--set 'radius' is given twice", "'0.3' and '0.4'")),
    Case("render-scene-set-a-key-twice", ["render", "cornell", "--res", "8", "--scene-set",
                                          "light_y=1", "--scene-set", "light_y=2", "--out",
                                          "{d}/out"], ("--scene-set 'light_y' is given twice",)),
    # -- issue 19: Ctrl-C and a read-only cache ------------------------------------------------
    Case("reference-ctrl-c", ["reference", "ao-corner", "--component", "ao", "--res", "128",
                              "--spp", "8"], ("ssgi: interrupted",), code=130,
         env={"SSGI_FAULT_PAUSE": "mid-write:*.exr"}, signal=signal.SIGINT),
    Case("reference-read-only-cache-hit", ["reference", "ao-corner", "--component", "ao", "--res",
                                           "8", "--spp", "8", "--json"], ('"cache": "hit"',),
         code=0, setup=_read_only_cache, as_nobody=True),
    Case("reference-read-only-cache-miss", ["reference", "ao-corner", "--component", "ao", "--res",
                                            "8", "--spp", "16"],
         ("not writable", "holds no valid entry"), setup=_read_only_cache, as_nobody=True),
    # -- found by the fuzzer -----------------------------------------------------------------
    Case("check-scene-is-a-number", ["check", "--report", "{d}/scene_number.json"],  # fuzzer
         ("comparisons[0].scene must be a non-empty string", "got int 1")),
    Case("check-scene-is-a-table", ["check", "--report", "{d}/scene_table.json"],  # fuzzer
         ("comparisons[0].scene must be a non-empty string", "got dict")),
    Case("check-null-output-is-text", ["check", "--report", "{d}/null_text.json"],  # fuzzer
         ("comparisons[0].nulls.black must be a table", "got str")),
    Case("check-metric-beyond-any-float", ["check", "--report", "{d}/huge_value.json"],
         ("metrics[0].value (rmse) must be a finite number", "got int")),
    Case("check-report-too-many-digits", ["check", "--report", "{d}/digits_value.json"],
         ("digits_value.json: a number in it has more than 4300 digits",)),
    Case("check-thresholds-too-many-digits", ["check", "--thresholds", "{d}/digits.toml",
                                              "--report", "{d}/good.json"],
         ("digits.toml: a number in it has more than 4300 digits",)),
    # a null's values decide what counts as caught: an impossible one made caught outputs blind
    Case("check-null-value-out-of-range", ["check", "--report", "{d}/null_negative.json"],
         ("comparisons[0].nulls.black.reference.rmse must lie in [0, inf]", "got -1")),
    Case("check-null-metric-unknown", ["check", "--report", "{d}/null_unknown_metric.json"],
         ("nulls.black.reference: metric must be one of", "got 'speed'")),
    Case("check-mask-pixels-is-text", ["check", "--report", "{d}/mask_text.json"],  # fuzzer
         ("mask_pixels must be a whole number",)),
    Case("check-metric-value-is-text", ["check", "--report", "{d}/text_value.json"],  # fuzzer
         ("metrics[0].value (rmse) must be a finite number", "got str")),
    Case("check-junit-over-the-thresholds", ["check", "--thresholds", "{d}/base.toml",  # fuzzer
                                             "--report", "{d}/good.json", "--junit",
                                             "{d}/base.toml"], ("base.toml is also an input",)),
    Case("reference-added-negative-emitter", ["reference", "{d}/added_negative_emitter.xml",  # fuzzer
                                              "--component", "direct", "--res", "8", "--spp", "8",
                                              "--footprint", "area"],
         ("emitter 1 ('directional')", "'irradiance'", "got -1")),
    Case("render-added-negative-point-light", ["render", "{d}/negative_point_light.xml",  # fuzzer
                                               "--res", "8", "--method", "ssao", "--out",
                                               "{d}/out"], ("('point')", "'intensity'", "got -1e+09")),
    Case("render-multi-layer-exr-reads-back", ["render", "hidden-panel", "--res", "16",  # fuzzer
                                               "--out", "{d}/out"], ("hidden-panel.all.exr",),
         code=0),
    Case("scenes-home-without-a-kernel-cache", ["scenes", "cornell", "--json"],  # fuzzer
         ('"name": "cornell"',), code=0, env={"HOME": "{d}/a_file"}),
    Case("scenes-mesh-is-a-device", ["scenes", "{d}/dev_zero_mesh.xml"],
         ("/dev/zero is not a regular file",)),
    Case("scenes-name-too-long", ["scenes", "{d}/" + "n" * 200 + ".xml"],
         ("named by its file's stem", "160 bytes; got 200")),
    Case("scenes-film-too-large", ["scenes", "{d}/huge_film.xml"],
         ("'hdrfilm'", "between 1 and 16384", "100000x128")),
    Case("sweep-out-name-too-long", ["sweep", "cornell", "--method", "ssao", "--param",
                                     "radius=0.2", "--res", "8", "--no-mitsuba",
                                     "--out", "{d}/" + "y" * 300 + ".json"],
         ("--out", "the file name is 305 bytes; at most 255")),
    # -- found by a CLI review (session 16): exit 70, a hang of stderr lines, a silent misreading
    Case("scenes-sphere-of-radius-zero", ["scenes", "{d}/sphere_radius_zero.xml"],
         ("shape 'sphere", "'to_world'", "must be invertible", "scale factors 0")),
    Case("scenes-directional-of-a-vanishing-direction", ["scenes", "{d}/tiny_direction.xml"],
         ("'directional'", "'to_world'", "must be finite")),
    Case("scenes-directional-scaled", ["scenes", "{d}/scaled_directional.xml"],
         ("'directional'", "may only rotate", "scale factors 2, 2, 2")),
    Case("scenes-texture-with-a-nan-texel", ["scenes", "{d}/nan_texture.xml"],
         ("'reflectance'", "texels must be finite", "got 3 NaN")),
    Case("check-report-nested-too-deeply", ["check", "--report", "{d}/deep.json"],
         ("deep.json", "nest too deeply")),
    Case("check-thresholds-nested-too-deeply", ["check", "--thresholds", "{d}/deep.toml",
                                                "--report", "{d}/good.json"],
         ("deep.toml", "nest too deeply")),
    Case("bench-compare-nested-too-deeply", ["bench", "--compare", "{d}/deep.json", "--new",
                                             "{d}/deep.json"], ("--compare", "nest too deeply")),
    Case("check-scene-name-with-a-newline", ["check", "--report", "{d}/scene_newline.json"],
         ("comparisons[0].scene must be printable", "'x\\ny'")),
    Case("check-thresholds-version-true", ["check", "--thresholds", "{d}/version_true.toml",
                                           "--report", "{d}/good.json"],
         ("version must be 1", "got True")),
    Case("compare-image-displaced-in-its-window", ["compare", "ao-corner", "--image",
                                                   "{d}/window.exr", "--as", "ssao", "--res", "8"],
         ("--image", "data window must be the whole image", "at (2, 3)")),
    Case("compare-image-of-another-method", ["compare", "ao-corner", "--image",
                                             "{d}/gtao_as_ssao.exr", "--as", "ssao", "--res",
                                             "8"],  # GTAO's ao had been judged as SSAO's
         ("--image", "output of gtao", "give --as gtao")),
    Case("compare-image-settings-not-json", ["compare", "ao-corner", "--image",
                                             "{d}/settings_not_json.exr", "--as", "ssao",
                                             "--res", "8"],
         ("--image", "ssgi:settings must be a JSON table", "'{oops'")),
    # A RecursionError, not a ValueError: had exited 70, an internal error
    Case("compare-image-settings-nested-too-deeply", ["compare", "ao-corner", "--image",
                                                      "{d}/settings_deep.exr", "--as", "ssao",
                                                      "--res", "8"],
         ("--image", "ssgi:settings must be a JSON table", "got '[[[[", "[[...")),
    # json.loads takes NaN, which the --json record cannot hold: had failed after the work
    Case("compare-image-settings-nan", ["compare", "ao-corner", "--image",
                                        "{d}/settings_nan.exr", "--as", "ssao", "--res", "8"],
         ("--image", "ssgi:settings must be a JSON table", "NaN")),
    # 1e999 reads as inf, which the --json record cannot hold; a pass's settings are numbers,
    # strings and booleans, as `ssgi render` writes them, not a list nested 600 deep
    Case("compare-image-settings-inf", ["compare", "ao-corner", "--image",
                                        "{d}/settings_inf.exr", "--as", "ssao", "--res", "8"],
         ("--image", "each a number, string or boolean", "1e999")),
    Case("compare-image-settings-nested", ["compare", "ao-corner", "--image",
                                           "{d}/settings_nested.exr", "--as", "ssao", "--res",
                                           "8"],
         ("--image", "each a number, string or boolean", "[[[")),
    # float() of a 401-digit int overflows: had exited 70; the value is clipped in the line
    Case("compare-image-radius-beyond-float", ["compare", "ao-corner", "--image",
                                               "{d}/radius_huge.exr", "--as", "ssao", "--res",
                                               "8"],
         ("--image", "it was rendered at radius 10000", "0000... (ssao.radius")),
    Case("compare-setting-beyond-32-bits", ["compare", "ao-corner", "--method", "{d}/unbounded",
                                            "--res", "8", "--set", "samples=3000000000"],
         ("'samples'", "must fit a 32-bit int", "3000000000")),
    Case("compare-radius-beyond-float32", ["compare", "ao-corner", "--method", "ssao", "--res",
                                           "8", "--set", "radius=1e39"],  # SSDO's had drawn black
         ("'radius'", "must fit a 32-bit float", "1e39")),
    Case("reference-radius-beyond-float32", ["reference", "ao-corner", "--component", "ao",
                                             "--res", "8", "--radius", "1e39"],
         ("--radius must fit a 32-bit float", "got 1e+39")),
    Case("ssgi-without-a-command", [], ("a command is needed", "compare", "report")),
    Case("bench-all-without-compare", ["bench", "--quick", "--all"],  # had run, ignoring --all
         ("--all", "needs --compare")),
    Case("scenes-set-without-a-scene", ["scenes", "--set", "a=1"],  # had listed, ignoring --set
         ("--set applies to SCENE arguments", "a=1")),
    Case("sweep-param-with-an-empty-value", ["sweep", "ao-corner", "--method", "ssao", "--param",
                                             "samples=4,,8", "--res", "8", "--no-mitsuba"],
         ("--param 'samples' has an empty value",)),
    Case("render-user-shader-outside-its-folder", ["render", "ao-corner", "--method",
                                                   "{d}/outside", "--res", "8", "--out",
                                                   "{d}/out"],
         ("'/etc/hostname' is not a file beside the spec",)),
    Case("reference-seed-beyond-32-bits", ["reference", "cornell", "--res", "1x1", "--component",  # fuzzer
                                           "ao", "--spp", "4", "--seed", "18446744073709551616"],
         ("--seed must be in 0..2147483647",)),
    Case("scenes-nesting-too-deep", ["scenes", "{d}/deep.xml"],  # fuzzer: Mitsuba took 15 GB
         ("elements nest more than 12 deep",)),
    Case("scenes-wrappers-nested-too-deep", ["scenes", "{d}/wrappers.xml"],
         ("wrapper BSDFs nest at most 3 deep", "'twosided'")),
    # -- issue 14: real scenes' materials --------------------------------------------------
    Case("scenes-principled-missing-texture", ["scenes", "{d}/principled_missing_texture.xml"],
         ("no_base.exr",)),
    Case("render-dielectric-in-a-blendbsdf", ["render", "{d}/dielectric_in_blend.xml", "--res",
                                              "8", "--out", "{d}/out"],
         ("blendbsdf's nested BSDF 'bsdf_1'", "'SmoothDielectric' (dielectric) is not supported",
          "--scene-set glass=plastic")),
    Case("reference-principled-clearcoat", ["reference", "{d}/principled_clearcoat.xml",
                                            "--component", "direct", "--res", "8", "--spp", "8"],
         ("plugin 'principled', parameter 'clearcoat'", "must be 0", "got 0.3")),
    Case("check-propose-with-junit", ["check", "--report", "{d}/good.json", "--propose",
                                      "{d}/p.toml", "--junit", "{d}/j.xml"],
         ("--junit does not apply",)),
]


def _fill(value: str, d: Path) -> str:
    return value.replace("{d}", str(d))


def _execute(case: Case, d: Path, env: dict) -> CliResult:
    """The row's command: under its resource limits, fault, signal and user."""
    command = [*(FAULT_CLI + [case.fault] if case.fault else SSGI),
               *[_fill(a, d) for a in case.args]]
    if case.as_nobody and os.geteuid() == 0:
        command = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *command]
    full = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full.update(env)

    def preexec():
        for which, value in case.limits.items():
            resource.setrlimit(which, (value, value))
        if case.signal is not None:
            # A suite started in the background of a non-interactive shell hands its children
            # SIGINT ignored, and a Ctrl-C could never reach the command.
            signal.signal(case.signal, signal.SIG_DFL)

    proc = subprocess.Popen(command, cwd=REPO, env=full, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=preexec if case.limits or case.signal else None)
    if case.signal is not None:
        marker = Path(env["SSGI_FAULT_MARKER"])
        end = time.monotonic() + 300
        while not marker.exists() and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.02)
        if proc.poll() is None:
            proc.send_signal(case.signal)
    out, err = proc.communicate(timeout=300)
    return CliResult(proc.returncode, out, err)


def _listing(d: Path) -> set:
    """Files and folders (a refused command leaves no empty output folder either)."""
    return {p for p in d.rglob("*") if (p.is_file() and p.suffix != ".lock") or p.is_dir()}


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory, cache_dir):
    """case id -> (CliResult, case folder, cache folder, files before the run), all rows run
    four at a time."""
    setup_lock = threading.Lock()

    def run(case: Case):
        d = tmp_path_factory.mktemp(case.id)
        _files(d)
        cache = d / "cache"
        env = {"SSGI_CACHE_DIR": str(cache), **{k: _fill(v, d) for k, v in case.env.items()}}
        if case.signal is not None:
            env["SSGI_FAULT_MARKER"] = str(d / "paused.json")
        if case.setup is not None:
            with setup_lock:  # one at a time: a setup may load a scene with Mitsuba in-process
                env.update(case.setup(d))
        before = _listing(d)
        return case.id, (_execute(case, d, env), d, cache, before)

    try:
        with ThreadPoolExecutor(max_workers=4) as pool:
            yield dict(pool.map(run, CASES))
    finally:
        for root in _READ_ONLY:
            for p in [root, *root.rglob("*")]:
                p.chmod(0o755 if p.is_dir() else 0o644)
            shutil.rmtree(root, ignore_errors=True)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(outcomes, case):
    result, d, cache, before = outcomes[case.id]
    assert result.code == case.code, (result.code, result.stderr)
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    lines = [ln for ln in result.stderr_lines
             if not ln.startswith("ssgi: warning:") and "ssgi: paused at" not in ln]
    if case.code == 0:
        assert lines == [], result.stderr
        for f in case.fragments:
            assert f in result.stdout, (f, result.stdout[-2000:])
    else:
        assert len(lines) == 1, result.stderr
        for f in case.fragments:
            assert f in lines[0], (f, lines[0])
    # Nothing half-written: no temporaries, no unreadable image or JSON.
    inputs = ("truncated.json", "paused.json", "digits_value.json", "deep.json")  # on purpose
    assert partial_files(d, cache, ignore=inputs) == []
    valid_cache_entries(cache)  # every entry complete and matching its key
    if case.code in (2, 70, 130):  # refused or interrupted: nothing at all was written
        produced = sorted(str(p) for p in _listing(d) - before if p.name != "paused.json"
                          # an interrupted render has made its cache folder, and may keep it
                          and (case.code == 2 or not p.is_dir()))
        assert produced == [], produced


def test_catalogue_covers_every_command():
    commands = {c.args[0] if c.args else "" for c in CASES}  # "": a bare `ssgi`
    assert commands >= {"", "scenes", "reference", "render", "compare", "sweep", "report", "check",
                        "bench"}
    # Exactly: a row dropped by an edit must be a decision, not an accident.
    assert len(CASES) == 151 and len({c.id for c in CASES}) == len(CASES)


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
