"""A user's own method and a user's own engine, through the real CLI, with no repository change.

The user method is a folder written into a temporary directory (a spec and an AO shader that
uses only the documented interface, ``renderer/common/ssgi_method.glsl``); it is compared,
reported, given proposed bounds and checked exactly as a built-in method. An installed package
offers the same folder through the ``ssgi.methods`` entry point. An engine's image comes back
through ``ssgi compare --image FILE --as METHOD``.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import REPO, assert_bad_input, run_ssgi

SHADER = Path(__file__).parent / "user_method" / "ao.frag"
SPEC = (Path(__file__).parent / "user_method" / "method.toml").read_text()  # a user's AO


def write_method(folder: Path, spec: str = SPEC, shader: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "method.toml").write_text(spec)
    (folder / "ao.frag").write_text(shader if shader is not None else SHADER.read_text())
    return folder


def repo_state() -> str:
    return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO,
                          capture_output=True, text=True, check=True).stdout


@pytest.fixture(scope="module")
def method_dir(tmp_path_factory) -> Path:
    return write_method(tmp_path_factory.mktemp("user") / "my-ao")


def _metrics(rec: dict) -> dict:
    return {m["name"]: m["value"] for m in rec["metrics"]}


def test_compare_report_and_check_run_a_user_method(method_dir, tmp_path):
    before = repo_state()
    cmp = run_ssgi("compare", "ao-corner", "--method", str(method_dir), "--json",
                   "--out", str(tmp_path / "cmp"))
    assert cmp.code == 0, cmp.stderr
    rec = json.loads(cmp.stdout)
    assert rec["method"] == "my-ao" and rec["output"] == "ao"
    assert rec["reference"]["component"] == "ao" and rec["reference"]["layer"] == "ao"
    # an AO reads no lighting: a comparison renders only what its output needs
    assert rec["passes"] == ["gbuffer", "my-ao"]
    assert rec["output_source"]["kind"] == "render"
    assert str(method_dir.resolve()) in rec["output_source"]["origin"]
    assert rec["settings"]["my-ao"]["samples"] == 16
    assert rec["settings"]["my-ao"]["radius"] == 0.5  # the scene's r, as for ssao
    # A real AO: within the ground truth's range and nothing like the broken outputs.
    m = _metrics(rec)
    assert m["rmse"] < 0.5 * rec["nulls"]["black"]["reference"]["rmse"]
    assert m["rmse"] < 0.5 * rec["nulls"]["off"]["reference"]["rmse"]

    out = tmp_path / "report"
    rep = run_ssgi("report", "ao-corner", "--method", str(method_dir), "--out", str(out))
    assert rep.code == 0, rep.stderr
    report = json.loads((out / "report.json").read_text())
    assert [(c["scene"], c["method"]) for c in report["comparisons"]] == [("ao-corner", "my-ao")]
    points = report["comparisons"][0]["timing"]["quality_points"]
    assert [p["setting"] for p in points] == [{"samples": 4}, {"samples": 16}]
    # The shipped gate has no bound for it: ungated fails unless allowed.
    assert run_ssgi("check", "--report", str(out / "report.json"), "--only-present").code == 1
    bounds = tmp_path / "mine.toml"
    prop = run_ssgi("check", "--report", str(out / "report.json"), "--propose", str(bounds))
    assert prop.code == 0, prop.stderr
    assert 'method = "my-ao"' in bounds.read_text()
    ok = run_ssgi("check", "--report", str(out / "report.json"), "--thresholds", str(bounds))
    assert ok.code == 0, ok.stdout + ok.stderr
    assert "broken outputs caught" in ok.stdout
    caught = ok.stdout.split("broken outputs caught ")[1].split()[0:3]
    assert caught[0] == caught[2] and int(caught[0]) > 0, ok.stdout  # every one caught
    assert repo_state() == before


def test_an_entry_point_names_a_user_method(method_dir, tmp_path):
    """An installed package's ``ssgi.methods`` entry point: its name works like a built-in's."""
    site = tmp_path / "site"
    pkg = site / "my_methods"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(f"FOLDER = {str(method_dir)!r}\n")
    dist = site / "my_methods-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-methods\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[ssgi.methods]\nmy-ao = my_methods:FOLDER\n")
    res = run_ssgi("compare", "ao-corner", "--method", "my-ao", "--json",
                   "--out", str(tmp_path / "cmp"), env={"PYTHONPATH": str(site)})
    assert res.code == 0, res.stderr
    rec = json.loads(res.stdout)
    assert rec["method"] == "my-ao"
    assert "entry point my_methods:FOLDER" in rec["output_source"]["origin"]


def test_our_ssdo_fed_back_as_an_image_gives_identical_metrics(tmp_path):
    """Round trip: ``ssgi render`` writes SSDO's outputs to EXR; the file compared
    ``--as ssdo`` gives the very numbers of ``--method ssdo`` (float32 survives the EXR)."""
    r = run_ssgi("render", "cornell", "--method", "ssdo", "--out", str(tmp_path))
    assert r.code == 0, r.stderr
    exr = tmp_path / "cornell.ssdo.exr"
    own = run_ssgi("compare", "cornell", "--method", "ssdo", "--json", "--out", str(tmp_path))
    given = run_ssgi("compare", "cornell", "--image", str(exr), "--as", "ssdo", "--json",
                     "--out", str(tmp_path))
    assert own.code == 0 and given.code == 0, own.stderr + given.stderr
    a, b = json.loads(own.stdout), json.loads(given.stdout)
    assert b["output_source"]["kind"] == "image"
    assert b["output_source"]["channels"] == ["indirect_diffuse.R", "indirect_diffuse.G",
                                              "indirect_diffuse.B"]
    for key in ("metrics", "visible", "budget", "nulls", "blame", "mask_errors", "reference"):
        assert a[key] == b[key], key


def test_an_image_is_compared_at_the_radius_it_was_made_with(tmp_path):
    """The table said "--set radius=R to choose", and --set was refused with --image: an
    engine's AO made at another r could only be compared with the wrong reference."""
    r = run_ssgi("render", "ao-corner", "--method", "ssao", "--res", "16", "--set",
                 "radius=0.25", "--out", str(tmp_path))
    assert r.code == 0, r.stderr
    exr = tmp_path / "ao-corner.ssao.exr"
    args = ("compare", "ao-corner", "--image", str(exr), "--as", "ssao", "--res", "16",
            "--spp", "8", "--out", str(tmp_path / "c"))
    given = run_ssgi(*args, "--set", "radius=0.25", "--json")
    assert given.code == 0, given.stderr
    rec = json.loads(given.stdout)
    ref = rec["reference"]
    assert ref["method_params"]["radius"] == 0.25 and ref["radius_from"] == "--set radius"
    made = rec["output_source"]["rendered_by"]
    assert (made["scene"], made["method"], made["settings"]["ssao"]["radius"]) == \
        ("ao-corner", "ssao", 0.25)
    # without --set the file's own r is not the reference's: it had been scored at 0.5
    assert_bad_input(run_ssgi(*args),
                     f"--image {exr}: it was rendered at radius 0.25 (ssao.radius in its "
                     "ssgi:settings); the reference would be at 0.5 (the scene library's): "
                     "pass --set radius=0.25 to compare it at its own")
    assert_bad_input(run_ssgi(*args, "--set", "samples=4"),
                     "of --set, ssao takes only radius (the r the image was made with); got "
                     "samples")


def test_an_image_ssgi_render_made_of_another_scene_or_method_is_refused(tmp_path, method_dir):
    """GTAO and SSAO both write ``ao``, the Hi-Z walk and the linear march (whose passes share
    the name ``ssr``) ``specular_indirect``: GTAO's file compared --as ssao had been judged by
    SSAO's bounds, and an image of far-wall compared as ao-corner's, each with exit 0. What
    the same pass wrote is accepted (SSDO's file holds SSDO-DO's output), and so is a user
    method's own file. Each refusal comes before any reference is rendered."""
    renders = (("ao-corner", "gtao"), ("ao-corner", "all"), ("far-wall", "ssao"),
               ("mirror-floor", "all"), ("env-sky", "ssdo"), ("ao-corner", str(method_dir)))
    for scene, method in renders:
        r = run_ssgi("render", scene, "--method", method, "--res", "16", "--out", str(tmp_path))
        assert r.code == 0, r.stderr
    cache = tmp_path / "cache"

    def given(scene, name, as_method):
        return run_ssgi("compare", scene, "--image", str(tmp_path / name), "--as", as_method,
                        "--res", "16", "--spp", "8", "--out", str(tmp_path / "c"),
                        env={"SSGI_CACHE_DIR": str(cache)})

    gtao = tmp_path / "ao-corner.gtao.exr"
    assert_bad_input(given("ao-corner", gtao.name, "ssao"),
                     f"--image {gtao}: it is `ssgi render`'s output of gtao, which does not run "
                     "ssao's ssao pass; --as ssao would score it as ssao's, by ssao's bounds: "
                     "give --as gtao")
    every = tmp_path / "ao-corner.all.exr"
    assert_bad_input(given("ao-corner", every.name, "gtao"),
                     f"--image {every}: `ssgi render --method all` made it with ",
                     "not gtao's gtao pass: its ao layer is another method's; render it with "
                     "--method gtao")
    far = tmp_path / "far-wall.ssao.exr"
    assert_bad_input(given("ao-corner", far.name, "ssao"),
                     f"--image {far}: `ssgi render` made it from scene far-wall (hash ")
    mirrors = tmp_path / "mirror-floor.all.exr"
    assert_bad_input(given("mirror-floor", mirrors.name, "ssr-linear"),
                     "ssr-hiz, not ssr-linear's ssr pass: its specular_indirect layer is "
                     "another method's")
    assert not cache.exists() or not any(cache.rglob("*.exr"))  # no reference was rendered
    for scene, name, as_method in (("ao-corner", gtao.name, "gtao"),
                                   ("ao-corner", every.name, "ssao"),
                                   ("mirror-floor", mirrors.name, "ssr-hiz"),
                                   ("env-sky", "env-sky.ssdo.exr", "ssdo-do"),
                                   ("ao-corner", "ao-corner.my-ao.exr", str(method_dir))):
        r = given(scene, name, as_method)
        assert r.code == 0, (name, as_method, r.stderr)


def test_an_image_of_a_user_method_that_was_like_another_built_in_is_refused(tmp_path):
    """A user method is known by its name; the built-in it is like gives its reference and
    bounds. Its file, rendered while it was like SSAO, had been judged by GTAO's bounds once the
    spec said ``like = "gtao"``; the same spec still takes it."""
    then = write_method(tmp_path / "then" / "my-ao")
    now = write_method(tmp_path / "now" / "my-ao", SPEC.replace('like = "ssao"', 'like = "gtao"'))
    r = run_ssgi("render", "ao-corner", "--method", str(then), "--res", "16", "--out",
                 str(tmp_path))
    assert r.code == 0, r.stderr
    image = tmp_path / "ao-corner.my-ao.exr"

    def given(method):
        return run_ssgi("compare", "ao-corner", "--image", str(image), "--as", str(method),
                        "--res", "16", "--spp", "8", "--out", str(tmp_path / "c"),
                        env={"SSGI_CACHE_DIR": str(tmp_path / "cache")})

    assert_bad_input(given(now), f"--image {image}: user method my-ao was like ssao when `ssgi "
                     "render` made it and is like gtao now, which another reference and other "
                     "bounds judge: render it again")
    r = given(then)
    assert r.code == 0, r.stderr


def _write_exr(path: Path, data: np.ndarray, channels: tuple[str, ...]) -> Path:
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(data.shape[1], data.shape[0], data.shape[2], "float")
    spec.channelnames = channels
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec)
    out.write_image(np.ascontiguousarray(data, np.float32))
    out.close()
    return path


@pytest.mark.parametrize("case", ["size", "channels", "nan", "grey", "grey-nan", "missing",
                                  "png", "negative", "device", "folder", "lone-r", "lone-z",
                                  "two-parts"])
def test_a_bad_image_is_one_line(tmp_path, case):
    """Each before any reference is rendered. A lone R was copied to R, G and B, a lone Z or A
    scored as AO, and of a file of two parts only the first read: exit 0 and wrong numbers."""
    w = h = 128  # cornell's film
    img = np.full((h, w, 3), 0.5, np.float32)
    path = tmp_path / "img.exr"
    method, fragment = "ssdo", ""
    if case == "size":
        _write_exr(path, img[:64], ("R", "G", "B"))
        fragment = "the film is 128x128; the image is 128x64"
    elif case == "channels":
        _write_exr(path, img[..., :2], ("U", "V"))
        fragment = "needs channels indirect_diffuse.R/G/B or R, G, B"
    elif case == "nan":
        img[3, 4, 1] = np.nan
        _write_exr(path, img, ("R", "G", "B"))
        fragment = "1 pixels are NaN or Inf"
    elif case == "negative":  # HDR-FLIP had refused it, after the reference was rendered
        img[5:9, 5:9] = -0.5
        _write_exr(path, img, ("R", "G", "B"))
        fragment = f"--image {path}: 16 pixels are negative (min -0.5)"
    elif case == "lone-r":
        _write_exr(path, img[..., :1], ("R",))
        fragment = "needs channels indirect_diffuse.R/G/B or R, G, B; the image has R"
    elif case == "lone-z":
        _write_exr(path, img[..., :1], ("Z",))
        method, fragment = "ssao", "needs channels ao.Y or Y; the image has Z"
    elif case == "two-parts":
        import OpenImageIO as oiio

        depth, ao = oiio.ImageSpec(w, h, 1, "float"), oiio.ImageSpec(w, h, 1, "float")
        depth.channelnames, ao.channelnames = ("Z",), ("ao.Y",)
        out = oiio.ImageOutput.create(str(path))
        assert out.open(str(path), (depth, ao))
        out.write_image(np.full((h, w, 1), 0.75, np.float32))
        assert out.open(str(path), ao, "AppendSubimage")
        out.write_image(np.full((h, w, 1), 0.5, np.float32))
        out.close()
        method, fragment = "ssao", "the file holds 2 parts (subimages)"
    elif case == "device":  # both had been "no such file"
        path, fragment = Path("/dev/zero"), "--image /dev/zero: not a regular file"
    elif case == "folder":
        path, fragment = tmp_path, "a folder, not an image file"
    elif case == "grey":
        img[..., 0] = 0.25
        _write_exr(path, img, ("R", "G", "B"))
        method, fragment = "ssao", "R, G and B differ"
    elif case == "grey-nan":  # NaN equals nothing: it had read as channels that differ
        img[3, 4] = np.nan
        _write_exr(path, img, ("R", "G", "B"))
        method, fragment = "ssao", "1 pixels are NaN or Inf"
    elif case == "png":  # 8-bit values, display-encoded: not radiance
        import OpenImageIO as oiio

        path = tmp_path / "img.png"
        out = oiio.ImageOutput.create(str(path))
        assert out.open(str(path), oiio.ImageSpec(w, h, 3, "uint8"))
        out.write_image(np.full((h, w, 3), 128, np.uint8))
        out.close()
        fragment = "linear float radiance (an OpenEXR, or another float format); this png " \
                   "file stores uint8"
    else:
        fragment = "no such file"
    cache = tmp_path / "cache"
    res = run_ssgi("compare", "cornell", "--image", str(path), "--as", method,
                   env={"SSGI_CACHE_DIR": str(cache)})
    assert_bad_input(res, fragment)
    assert not cache.exists() or not any(cache.rglob("*.exr"))  # no reference was rendered


BAD_SPECS = {
    "unknown key": ("colour = 1\n" + SPEC, "unknown key 'colour'"),
    "like": (SPEC.replace('like = "ssao"', 'like = "hbao"'), "'like' must name a built-in"),
    "input": (SPEC.replace('"normal"]', '"normals"]'), "unknown input 'normals'"),
    "type": (SPEC.replace('type = "int"', 'type = "double"'), "type must be one of"),
    "knob": (SPEC.replace('name = "samples"\nvalues', 'name = "steps"\nvalues'),
             "[knob] name 'steps' is not a setting"),
    # like ssao, r is the scene's: a report scored every value against the reference at one r
    "knob over radius": (SPEC.replace('name = "samples"\nvalues = [4, 16]',
                                      'name = "radius"\nvalues = [0.5, 1.0]'),
                         "[knob] name 'radius' is the scene's r"),
    "default": (SPEC.replace("default = 16", "default = 99"), "must be in [1, 64]; got 99"),
    # beyond any float (OverflowError), and beyond what Python converts (tomllib's ValueError)
    "huge default": (SPEC.replace("default = 16", "default = 1" + "0" * 400),
                     "'samples' must be finite; got an integer of 1329 bits"),
    "digits": (SPEC.replace("default = 16", "default = " + "9" * 5000),
               "a number in it has more than 4300 digits"),
    "builtin name": (SPEC.replace('name = "my-ao"', 'name = "ssao"'),
                     "has the name of a built-in method"),
    "name": (SPEC.replace('name = "my-ao"', 'name = "My AO"'), "a method name is 1-32"),
    "radius": (SPEC.replace("[knob]", '[settings.radius]\ntype = "float"\ndefault = 1.0\n\n[knob]'),
               "'radius' is given by the scene"),
    "toml": ("name = \n", "cannot read the spec"),
    # its pass takes its name: the renderer took it for the frame's shadow pass (its settings:
    # u_samples 0, every pixel 0 / 0) or left it out as the G-buffer
    "frame pass name": (SPEC.replace('name = "my-ao"', 'name = "shadows"'),
                        "has a name the frame's passes or the scene use"),
    # `--param scene.NAME` is a sweep's scene parameter
    "scene name": (SPEC.replace('name = "my-ao"', 'name = "scene"'),
                   "has a name the frame's passes or the scene use"),
    "knob name list": (SPEC.replace('name = "samples"\nvalues', 'name = ["samples"]\nvalues'),
                       "[knob] name must be a setting's name; got ['samples']"),
    # u_<name> of an input or of the camera: the setting's value overwrote the sampler's unit
    # or the camera's value, and the method rendered on (exit 0) from the wrong texture
    "input setting": (SPEC.replace("[knob]", '[settings.position]\ntype = "int"\ndefault = 1\n\n'
                                             "[knob]"),
                      "[settings.position]: u_position is an input's sampler of the interface"),
    "camera setting": (SPEC.replace("[knob]", '[settings.near]\ntype = "float"\ndefault = 0.75\n\n'
                                              "[knob]"),
                       "[settings.near]: u_near is a camera uniform of the interface"),
    # TOML's types are the setting's: true had read as an int's 1, "16" as 16
    "bool default": (SPEC.replace("default = 16", "default = true"),
                     "[settings.samples] default of an int setting must be an integer; got True"),
    "string default": (SPEC.replace("default = 16", 'default = "16"'),
                       "[settings.samples] default of an int setting must be an integer; got '16'"),
    "string knob value": (SPEC.replace("values = [4, 16]", 'values = [4, "16"]'),
                          "[knob] value of an int setting must be an integer; got '16'"),
    # as ssgi sweep refuses them: a report had three identical quality points
    "repeated knob values": (SPEC.replace("values = [4, 16]", "values = [16, 16, 16]"),
                             "[knob] values must differ; got [16, 16, 16]"),
    # a bound the shader's float cannot hold: named as the bound, not found at the default
    "float bound": (SPEC.replace("[knob]", '[settings.reach]\ntype = "float"\ndefault = 1.0\n'
                                           "max = 1e39\n\n[knob]"),
                    "[settings.reach] max of a float setting must fit a 32-bit float"),
}


def test_the_reserved_names_are_the_interfaces_uniforms():
    """Every input has its sampler in common/ssgi_method.glsl, and the names a setting may not
    take are exactly the uniforms declared there (environment_open was an input without one)."""
    import re

    from renderer.glsl import ROOT
    from renderer.usermethod import CAMERA_UNIFORMS, INPUTS

    text = (ROOT / "common" / "ssgi_method.glsl").read_text()
    declared = re.findall(r"^uniform \w+ u_(\w+);", text, re.M)
    assert sorted(declared) == sorted(INPUTS + CAMERA_UNIFORMS)
    for name in INPUTS:
        assert f"#ifdef SSGI_INPUT_{name.upper()}\nuniform sampler2D u_{name};" in text, name


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_a_bad_spec_is_one_line(tmp_path, case):
    spec, fragment = BAD_SPECS[case]
    folder = write_method(tmp_path / "m", spec)
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder)), fragment,
                     "method.toml")


@pytest.mark.parametrize("case", ["syntax", "undeclared input"])
def test_a_shader_that_does_not_compile_is_one_line(tmp_path, case):
    text = SHADER.read_text()
    if case == "syntax":
        text = text.replace("float ao = open", "float ao = open +")
    else:  # the spec does not list albedo: the interface does not declare its sampler
        text = text.replace("vec3 n = normalize(n4.xyz);",
                            "vec3 n = normalize(n4.xyz + texelFetch(u_albedo, px, 0).xyz);")
    folder = write_method(tmp_path / "m", shader=text)
    # the line of the user's own file, not of the text the includes expanded into
    marker = "float ao = open +" if case == "syntax" else "texelFetch(u_albedo"
    line = next(i for i, ln in enumerate(text.split("\n"), 1) if marker in ln)
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder)),
                     "ao.frag does not compile", f"ao.frag:{line}:")


def test_an_error_in_an_included_file_names_that_file_and_line(tmp_path):
    """Mesa reports an undeclared name in an included file under source string 0 (the shader's
    own): the file is read from the line number (glsl.LINE_SPAN), not from the source number."""
    text = SHADER.read_text().replace('#include "common/ssgi_method.glsl"',
                                      '#include "common/ssgi_method.glsl"\n#include "helpers.glsl"')
    assert "helpers.glsl" in text
    folder = write_method(tmp_path / "m", shader=text)
    (folder / "helpers.glsl").write_text("// a user's helpers\n\nfloat broken() { return nope; }\n")
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder)),
                     "ao.frag does not compile", "helpers.glsl:3:")


@pytest.mark.parametrize("where", ["shader", "include"])
def test_a_shader_file_that_is_not_utf8_is_one_line(tmp_path, where):
    """A Latin-1 comment in a user's shader was a UnicodeDecodeError (exit 70)."""
    text = SHADER.read_text().replace('#include "common/ssgi_method.glsl"',
                                      '#include "common/ssgi_method.glsl"\n#include "helpers.glsl"')
    folder = write_method(tmp_path / "m", shader=text)
    helpers = b"// helpers\nfloat twice(float x) { return 2.0 * x; }\n"
    bad = b"// caf\xe9 au lait\n"
    (folder / "helpers.glsl").write_bytes(bad + helpers if where == "include" else helpers)
    if where == "shader":
        (folder / "ao.frag").write_bytes(bad + text.encode())
    name = "helpers.glsl" if where == "include" else "ao.frag"
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder), "--res", "8",
                              "--spp", "8"),
                     f"{name}: GLSL must be UTF-8 text; the byte at offset 6 is 0xe9")


def test_an_include_beside_the_shader_comes_before_a_built_in_of_the_same_name(tmp_path):
    """As C's quoted #include: the user's common/random.glsl had been replaced by the built-in
    one without a word (its function missing, or another one's result used)."""
    text = SHADER.read_text().replace('#include "common/ssgi_method.glsl"',
                                      '#include "common/ssgi_method.glsl"\n'
                                      '#include "common/random.glsl"').replace(
        "float ao = open / float(u_samples);", "float ao = mine() * open / float(u_samples);")
    folder = write_method(tmp_path / "m", shader=text)
    (folder / "common").mkdir()
    (folder / "common" / "random.glsl").write_text("float mine() { return 1.0; }\n")
    r = run_ssgi("render", "ao-corner", "--method", str(folder), "--res", "8",
                 "--out", str(tmp_path / "out"))
    assert r.code == 0, r.stderr
    from renderer import glsl

    expanded = glsl.source(folder / "ao.frag")
    assert "float mine()" in expanded and "float hash01(" not in expanded


def test_an_include_of_itself_by_another_path_is_read_once(tmp_path):
    """Includes are read once per file: "sub/../helpers.glsl" is helpers.glsl (compared as
    written, it recursed until the path was too long for the file system: a 4 KB error line)."""
    text = SHADER.read_text().replace('#include "common/ssgi_method.glsl"',
                                      '#include "common/ssgi_method.glsl"\n#include "helpers.glsl"')
    folder = write_method(tmp_path / "m", shader=text)
    (folder / "sub").mkdir()
    (folder / "helpers.glsl").write_text('#include "sub/../helpers.glsl"\n'
                                         "float twice(float x) { return 2.0 * x; }\n")
    r = run_ssgi("render", "ao-corner", "--method", str(folder), "--res", "8",
                 "--out", str(tmp_path / "out"))
    assert r.code == 0, r.stderr
    from renderer import glsl

    expanded = glsl.source(folder / "ao.frag")
    assert expanded.count("float twice(float x)") == 1


def test_a_missing_folder_and_a_missing_shader_are_one_line(tmp_path):
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(tmp_path / "nope/")),
                     "no such file")
    folder = write_method(tmp_path / "m")
    (folder / "ao.frag").unlink()
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder)),
                     "shader 'ao.frag' is not a file")


def test_the_shader_is_named_inside_the_spec_folder(tmp_path):
    """The shader is a file in the spec's folder by the path written there: an absolute path
    or one that climbs out is refused (a review found /etc/passwd compiled as one), and a link
    in the folder, wherever it points, is the user's own layout and loads."""
    from renderer import registry
    from renderer.usermethod import load_spec

    for written in ("/etc/hostname", "../elsewhere/ao.frag"):
        folder = write_method(tmp_path / "m", SPEC.replace('shader = "ao.frag"',
                                                           f'shader = "{written}"'))
        (tmp_path / "elsewhere").mkdir(exist_ok=True)
        shutil.copy(SHADER, tmp_path / "elsewhere" / "ao.frag")
        assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder)),
                         f"shader '{written}' is not a file beside the spec")
    linked = write_method(tmp_path / "linked")
    (linked / "ao.frag").unlink()
    (linked / "ao.frag").symlink_to(tmp_path / "elsewhere" / "ao.frag")
    assert load_spec(linked, registry.builtin()).name == "my-ao"


def test_a_user_method_renders_into_an_exr(method_dir, tmp_path):
    res = run_ssgi("render", "ao-corner", "--method", str(method_dir), "--out", str(tmp_path))
    assert res.code == 0, res.stderr
    assert (tmp_path / "ao-corner.my-ao.exr").is_file()


def test_a_user_method_that_does_not_apply_is_refused(tmp_path):
    """Like SSR it needs glossy materials; cornell has none."""
    folder = write_method(tmp_path / "m", SPEC.replace('like = "ssao"', 'like = "ssr-hiz"'))
    assert_bad_input(run_ssgi("compare", "cornell", "--method", str(folder)), "does not apply")


def test_copying_the_spec_elsewhere_under_the_same_name_is_refused(method_dir, tmp_path):
    """Two folders with one name in one run would make records ambiguous."""
    other = write_method(tmp_path / "copy")
    shutil.copy(method_dir / "ao.frag", other / "ao.frag")
    res = run_ssgi("report", "ao-corner", "--method", str(method_dir), "--method", str(other),
                   "--out", str(tmp_path / "r"))
    assert_bad_input(res, "two user methods are named 'my-ao'")


def test_one_folder_named_two_ways_is_one_method(method_dir, tmp_path):
    """./um and ./um/method.toml are one method: the report had two comparisons of it, which
    ssgi check then refused ("a second comparison of ao-corner my-ao")."""
    out = tmp_path / "r"
    res = run_ssgi("report", "ao-corner", "--method", str(method_dir), "--method",
                   str(method_dir / "method.toml"), "--res", "16", "--spp", "8", "--out", str(out))
    assert res.code == 0, res.stderr
    rep = json.loads((out / "report.json").read_text())
    assert [c["method"] for c in rep["comparisons"]] == ["my-ao"]


def test_an_entry_point_that_gives_no_folder_is_one_line(tmp_path):
    site = tmp_path / "site"
    (site / "broken_methods").mkdir(parents=True)
    (site / "broken_methods" / "__init__.py").write_text(
        "def folder():\n    raise LookupError('no such method here')\n")
    dist = site / "broken_methods-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-methods\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[ssgi.methods]\nbroken = broken_methods:folder\n")
    res = run_ssgi("compare", "ao-corner", "--method", "broken", "--out", str(tmp_path / "c"),
                   env={"PYTHONPATH": str(site)})
    assert_bad_input(res, "entry point ssgi.methods:broken (broken_methods:folder) must give a "
                          "method folder; it gave LookupError: no such method here")


#: Shaders that disagree with their spec: the setting or uniform changed nothing, or read 0, or
#: moderngl's own TypeError escaped as an internal error (exit 70).
SPEC_SHADER_MISMATCHES = {
    "setting never read": (SPEC.replace("[knob]", '[settings.gain]\ntype = "float"\n'
                                        'default = 2.0\n\n[knob]'), None,
                           "[settings.gain]: ao.frag never reads u_gain"),
    "uniform never set": (SPEC, ("uniform float u_radius;", "uniform float u_radius;\n"
                                 "uniform float u_gain;", "float ao = open / float(u_samples);",
                                 "float ao = u_gain * open / float(u_samples);"),
                          "ao.frag reads uniform u_gain, which no setting, input or camera"),
    # an initializer in a comment is none: it had passed, and u_gain read 0 (a black AO)
    "uniform never set, its old initializer commented out": (
        SPEC, ("uniform float u_radius;", "uniform float u_radius;\n"
               "// uniform float u_gain = 1.0;  (old)\nuniform float u_gain;",
               "float ao = open / float(u_samples);", "float ao = u_gain * open / float(u_samples);"),
        "ao.frag reads uniform u_gain, which no setting, input or camera"),
    "type": (SPEC, ("uniform float u_radius;", "uniform int u_radius;",
                    "u_radius * float(s)", "float(u_radius) * float(s)",
                    "depth + u_radius", "depth + float(u_radius)"),
             "[settings.radius] is a float setting, read by uniform float u_radius; ao.frag "
             "declares it int"),
    # neither raised on assignment: an int's value read as a float's bits was fine for
    # moderngl, and a bool read every count but 0 as true (a knob over it: one error, two costs)
    "int as float": (SPEC, ("uniform int u_samples;", "uniform float u_samples;",
                            "i < u_samples", "float(i) < u_samples",
                            "float(u_samples)", "u_samples"),
                     "[settings.samples] is an int setting, read by uniform int u_samples; ao.frag "
                     "declares it float"),
    "int as bool": (SPEC, ("uniform int u_samples;", "uniform bool u_samples;",
                           "i < u_samples", "i < (u_samples ? 16 : 4)",
                           "float(u_samples)", "float(u_samples ? 16 : 4)"),
                    "read by uniform int u_samples; ao.frag declares it bool"),
}


@pytest.mark.parametrize("case", sorted(SPEC_SHADER_MISMATCHES))
def test_a_shader_that_disagrees_with_its_spec_is_one_line(tmp_path, case):
    spec, edits, fragment = SPEC_SHADER_MISMATCHES[case]
    text = SHADER.read_text()
    for old, new in zip(*(iter(edits or ()),) * 2):
        assert old in text, old
        text = text.replace(old, new)
    folder = write_method(tmp_path / "m", spec, text)
    assert_bad_input(run_ssgi("compare", "ao-corner", "--method", str(folder), "--res", "8",
                              "--spp", "8", "--out", str(tmp_path / "c")), fragment, "method.toml")


def test_an_initialized_uniform_and_an_interface_declared_by_hand_are_accepted(tmp_path):
    """A uniform with an initializer has its value (the check had refused it as reading 0);
    a shader that declares the interface itself, not including it, keeps its own main()."""
    text = SHADER.read_text().replace(
        "uniform float u_radius;", "uniform float u_radius;\nuniform float u_gain = 1.0;"
    ).replace("float ao = open / float(u_samples);", "float ao = u_gain * open / float(u_samples);")
    by_hand = (REPO / "renderer" / "common" / "ssgi_method.glsl").read_text().replace(
        "SSGI_METHOD_GLSL", "MY_INTERFACE").replace("#define main ssgi_user_main\n", "")
    assert "ssgi_user_main" not in by_hand
    qualified = text.replace("uniform float u_gain = 1.0;", "uniform highp float u_gain = 1.0;")
    assert qualified != text  # a qualifier before the type had been read as no initializer
    bom = "\ufeff" + text  # an editor's byte-order mark had been a syntax error at 1:1
    for name, shader in (("initialized", text), ("qualified", qualified), ("bom", bom),
                         ("by hand", by_hand.replace("#ifdef SSGI_INPUT_POSITION", "#if 1", 1)
                          .replace("#ifdef SSGI_INPUT_NORMAL", "#if 1", 1) + text.replace(
                              '#include "common/ssgi_method.glsl"', ""))):
        folder = write_method(tmp_path / name.replace(" ", "-"), shader=shader)
        r = run_ssgi("compare", "ao-corner", "--method", str(folder), "--res", "8", "--spp",
                     "8", "--out", str(tmp_path / "c"))
        assert r.code == 0, (name, r.stderr)


def test_pixels_the_shader_leaves_unwritten_fail(tmp_path):
    """An early return that leaves o_output unwritten: the pass's target held whatever the last
    run left (0 at first), scored as a black output with exit 0."""
    text = SHADER.read_text().replace(
        "if (n4.w < 0.5) { o_output = vec4(0.0); return; }",
        "if (n4.w < 0.5 || px.x < 4) { return; }")
    folder = write_method(tmp_path / "m", shader=text)
    r = run_ssgi("compare", "ao-corner", "--method", str(folder), "--res", "8", "--spp", "8",
                 "--out", str(tmp_path / "c"))
    assert r.code == 1, r.stderr
    assert r.stderr_lines == ["ssgi: failed: 'ao' of method 'my-ao' has 32 non-finite values"]


def test_an_edited_include_is_another_origin(tmp_path):
    """The origin's digest is of the shader as compiled: an edited include changed the output
    and left the method's identity as it was."""
    folder = write_method(tmp_path / "m", shader=SHADER.read_text().replace(
        '#include "common/ssgi_method.glsl"',
        '#include "common/ssgi_method.glsl"\n#include "scale.glsl"').replace(
        "float ao = open / float(u_samples);", "float ao = SCALE * open / float(u_samples);"))
    origins = []
    for scale in ("1.0", "0.5"):
        (folder / "scale.glsl").write_text(f"#define SCALE {scale}\n")
        r = run_ssgi("compare", "ao-corner", "--method", str(folder), "--res", "8", "--spp", "8",
                     "--json", "--out", str(tmp_path / "c"))
        assert r.code == 0, r.stderr
        origins.append(json.loads(r.stdout)["output_source"]["origin"])
    assert origins[0] != origins[1]


def test_nan_at_a_knob_value_fails_that_comparison_only(tmp_path):
    """NaN at a knob value the report times (samples 4, not the default 16) had ended the whole
    report (exit 1, an empty folder, the other comparisons lost)."""
    text = SHADER.read_text().replace(
        "o_output = vec4(ao, ao, ao, 1.0);",
        "float z = u_samples < 8 ? 0.0 : 1.0; o_output = vec4(ao * z / z);")
    folder = write_method(tmp_path / "nan-at-4", shader=text)
    out = tmp_path / "r"
    res = run_ssgi("report", "ao-corner", "--method", "ssao", "--method", str(folder),
                   "--res", "16", "--spp", "8", "--out", str(out))
    assert res.code == 1, res.stderr
    rep = json.loads((out / "report.json").read_text())
    by = {c["method"]: c for c in rep["comparisons"]}
    assert not by["ssao"].get("error") and by["ssao"]["timing"]["quality_points"]
    mine = by["my-ao"]
    assert mine["error"] == ("at its knob's value samples = 4: 'ao' of method 'my-ao' has 256 "
                             "non-finite values")
    assert _metrics(mine)["rmse"] > 0  # its own comparison, at the default, is kept


def test_a_radius_of_its_own_keeps_its_default_where_the_method_has_no_r(tmp_path):
    """A method like ssgi (no r: its reach is max_distance) may declare a setting named radius;
    the scene's r had replaced its default (2.0 -> 0.5), and moved the reference's r too."""
    spec = (SPEC.replace('like = "ssao"', 'like = "ssgi"')
            .replace('inputs = ["position", "normal"]',
                     'inputs = ["position", "normal", "direct_diffuse"]')
            .replace("[knob]", '[settings.radius]\ntype = "float"\ndefault = 2.0\n\n[knob]'))
    text = SHADER.read_text().replace(
        "o_output = vec4(ao, ao, ao, 1.0);",
        "o_output = vec4(texelFetch(u_direct_diffuse, px, 0).rgb * ao * 0.1, 1.0);")
    folder = write_method(tmp_path / "gi", spec, text)
    r = run_ssgi("compare", "cornell", "--method", str(folder), "--res", "8", "--spp", "8",
                 "--json", "--out", str(tmp_path / "c"))
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["settings"]["my-ao"]["radius"] == 2.0
    assert rec["reference"]["method_params"]["radius"] != 2.0  # the scene's r, as for ssgi
    r = run_ssgi("compare", "cornell", "--method", str(folder), "--res", "8", "--spp", "8",
                 "--set", "radius=3", "--json", "--out", str(tmp_path / "c"))
    assert r.code == 0, r.stderr
    again = json.loads(r.stdout)
    assert again["settings"]["my-ao"]["radius"] == 3.0
    assert again["reference"]["method_params"] == rec["reference"]["method_params"]
    assert again["reference"]["radius_from"] == rec["reference"]["radius_from"] != "--set radius"


def test_negative_output_fails_the_comparison_in_every_command(tmp_path):
    """AO - 0.5: ssgi compare had called it bad input (exit 2, from HDR-FLIP, naming neither the
    method nor the output), a sweep had given numbers (exit 0)."""
    text = SHADER.read_text().replace("o_output = vec4(ao, ao, ao, 1.0);",
                                      "o_output = vec4(vec3(ao - 0.5), 1.0);")
    folder = write_method(tmp_path / "neg", shader=text)
    line = "ssgi: failed: 'ao' of method 'my-ao' has"
    for args in (["compare", "ao-corner", "--out", str(tmp_path / "c")],
                 ["sweep", "ao-corner", "--param", "samples=4,16", "--no-mitsuba",
                  "--repeats", "1"]):
        r = run_ssgi(*args, "--method", str(folder), "--res", "8", "--spp", "8")
        assert r.code == 1 and "Traceback" not in r.stderr, (args, r.stderr)
        [got] = r.stderr_lines
        assert got.startswith(line) and "pixels with negative values" in got, got


def test_negative_output_at_a_knob_value_fails_that_comparison(tmp_path):
    text = SHADER.read_text().replace(
        "o_output = vec4(ao, ao, ao, 1.0);",
        "o_output = vec4(vec3(u_samples < 8 ? ao - 2.0 : ao), 1.0);")
    folder = write_method(tmp_path / "neg-at-4", shader=text)
    out = tmp_path / "r"
    res = run_ssgi("report", "ao-corner", "--method", str(folder), "--res", "16", "--spp", "8",
                   "--out", str(out))
    assert res.code == 1, res.stderr
    [mine] = json.loads((out / "report.json").read_text())["comparisons"]
    assert mine["error"].startswith("at its knob's value samples = 4: 'ao' of method 'my-ao' "
                                    "has 256 pixels with negative values"), mine["error"]


def test_a_user_shader_that_writes_nan_fails_in_one_line(tmp_path):
    """NaN is a failure, not a statistic and not an internal error: exit 1, as a report records
    the comparison as failed."""
    text = SHADER.read_text()
    nan = text.replace("o_output = vec4(ao, ao, ao, 1.0);",
                       # 0 / 0 at ao-corner's r = 0.5, where no compiler can see it
                       "float z = u_radius - 0.5; o_output = vec4(ao * z / z);")
    assert nan != text
    folder = write_method(tmp_path / "nan-ao", shader=nan)
    for args in (["compare", "ao-corner", "--spp", "8", "--out", str(tmp_path / "c")],
                 ["render", "ao-corner", "--out", str(tmp_path / "r")]):
        r = run_ssgi(*args, "--method", str(folder), "--res", "8")
        assert r.code == 1 and "Traceback" not in r.stderr, (args, r.stderr)
        assert r.stderr_lines == ["ssgi: failed: 'ao' of method 'my-ao' has 64 non-finite values"]


def test_a_user_method_is_compared_exactly_as_the_built_in_it_is_like(tmp_path, monkeypatch):
    """Reference, layers, budget chain, broken outputs, composite: the built-in's, for every
    built-in a spec may name (an environment method's user twin had lost its budget chain, so
    its budget folded the occluders beyond r, off screen and hidden into 'algorithm')."""
    import dataclasses

    from renderer import registry
    from renderer.errors import RendererError
    from renderer.usermethod import load_spec

    monkeypatch.setattr(registry, "_USER", {})  # this test's registrations stay its own
    builtin = registry.builtin()
    own = {"name", "description", "passes", "knob", "bench_settings", "in_all", "origin",
           "like", "spec_path", "composite"}
    checked = []
    for name, ms in sorted(builtin.items()):
        spec = SPEC.replace('like = "ssao"', f'like = "{name}"').replace(
            'name = "my-ao"', f'name = "my-{name}"')
        folder = write_method(tmp_path / name, spec)
        try:
            user = load_spec(folder, builtin)
        except RendererError:
            continue  # a built-in a user method cannot be like (said in one line elsewhere)
        # what --method FOLDER does: registered, or refused in one line (the composite's
        # terms it does not write made every environment method's and SSDO's twin refused)
        assert registry.register(user) is user
        for f in dataclasses.fields(ms):
            if f.name not in own:
                assert getattr(user, f.name) == getattr(ms, f.name), (name, f.name)
        assert {user.composite.term, *user.composite.add} - {None} <= {user.output}
        checked.append(name)
    assert {"ssao", "ssdo", "ssdo-do", "ssao-ibl", "gtao-ibl", "ssr-hiz"} <= set(checked), checked
