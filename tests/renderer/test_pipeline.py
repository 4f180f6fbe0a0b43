"""The pipeline: which passes are built, finite outputs everywhere, bit-identical repeats,
settings validation, timings, and ``ssgi render``."""
import subprocess
import sys

import numpy as np
import pytest

from conftest import ALL_SCENES
from renderer.errors import RendererError
from renderer.pipeline import Renderer, pass_names, render

RES = 32


@pytest.mark.parametrize("name", ALL_SCENES)
def test_every_output_finite_on_every_scene(ctx, loaded, name):
    res = render(loaded(name, RES).data, "all")
    assert {"direct", "composite", "ao", "indirect_diffuse"} <= set(res.outputs)
    for key, arr in res.outputs.items():
        assert arr.dtype == np.float32 and arr.shape[:2] == (RES, RES), key
        assert np.isfinite(arr).all(), key
    assert (res.outputs["direct"] >= 0).all()


def test_non_finite_texture_is_refused(ctx, loaded):
    from renderer.errors import NonFiniteError
    from renderer.pipeline import check_finite

    r = Renderer(loaded("cornell", RES).data)
    r.render("direct")
    tex = r.frame().textures["direct"]
    data = np.zeros((RES, RES, 4), np.float32)
    data[3, 5, 1] = np.nan
    tex.write(data.tobytes())
    with pytest.raises(NonFiniteError, match="frame.direct"):
        check_finite({"frame.direct": r.frame().read("direct")}, "direct")


def test_only_needed_passes_are_built(ctx, loaded):
    cornell = loaded("cornell", RES).data
    assert render(cornell, "all").passes == ["gbuffer", "shadows", "direct", "ssao", "ssdo",
                                             "composite"]
    # no glossy material: SSR is never built; asked for by name it is an error (an EXR without
    # its layer and exit 0 would read as success)
    with pytest.raises(RendererError, match="'ssr-hiz' needs glossy materials"):
        render(cornell, "ssr-hiz")
    # an environment casts shadows through its regions' maps, unless it is left unshadowed
    furnace = loaded("furnace", RES).data
    assert render(furnace, "direct").passes == ["gbuffer", "shadows", "direct", "composite"]
    assert render(furnace, "direct", {"env_lights": 0}).passes == ["gbuffer", "direct",
                                                                   "composite"]
    assert "shadows" in pass_names(furnace, "all")
    glossy = loaded("glossy-ramp", RES).data
    assert "ssr" in pass_names(glossy, "ssr-linear")
    assert "ssao" not in pass_names(glossy, "ssr-linear")


def test_two_renders_are_bit_identical(ctx, loaded):
    data = loaded("cornell", RES).data
    a = render(data, "all", {"samples": 8})
    b = Renderer(data).render("all", {"samples": 8}, repeats=2, warmup=1)
    assert a.digest() == b.digest()
    c = render(data, "all", {"samples": 8, "seed": 3})
    assert c.digest() != a.digest()


def test_settings_are_validated(ctx, loaded):
    data = loaded("cornell", RES).data
    with pytest.raises(RendererError, match="unknown setting 'nope'"):
        render(data, "ssao", {"nope": 1})
    res = render(data, "all", {"radius": 0.3, "samples": 4})
    assert res.settings["ssao"]["radius"] == res.settings["ssdo"]["radius"] == 0.3
    with pytest.raises(RendererError, match="'samples' must be in"):
        render(data, "ssao", {"samples": 0})
    with pytest.raises(RendererError, match="unknown method"):
        render(data, "rtx")
    # an integer beyond any float (a user method.toml's default): float() overflowed (exit 70)
    with pytest.raises(RendererError, match="'samples' must be finite; got an integer of 1329 bits"):
        render(data, "ssao", {"samples": 10 ** 400})
    res = render(data, "all", {"ssao.radius": 0.25, "ssdo.samples": 4})
    assert res.settings["ssao"]["radius"] == 0.25 and res.settings["ssdo"]["radius"] == 0.5
    assert res.settings["ssdo"]["samples"] == 4


def test_timings_per_pass(ctx, loaded):
    res = Renderer(loaded("cornell", RES).data).render("ssdo", repeats=3, warmup=1)
    assert set(res.timings) == set(res.passes)
    for t in res.timings.values():
        assert t["repeats"] == 3 and t["wall_ms"] > 0
    assert res.gl_info["GL_RENDERER"]


def test_furnace_is_rho_times_l(ctx, loaded):
    """A constant environment on a convex diffuse sphere: rho * L exactly, AO = 1, no bounce."""
    res = render(loaded("furnace", RES).data, "all")
    cov = res.outputs["ao"][..., 0] > 0
    np.testing.assert_allclose(res.outputs["direct"][cov], 0.8, rtol=1e-5)
    np.testing.assert_allclose(res.outputs["direct"][~cov], 1.0, rtol=1e-6)
    assert np.allclose(res.outputs["indirect_diffuse"], 0.0)
    assert np.median(res.outputs["ao"][cov]) == 1.0


def _ssgi(*args):
    code = "import sys; from ssgi import main; main(sys.argv[1:])"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=120)


def test_cli_render_writes_exr_and_png(tmp_path):
    p = _ssgi("render", "cornell", "--method", "ssdo", "--res", "24", "--set", "samples=4",
              "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(tmp_path / "cornell.ssdo.exr"))
    names = set(inp.spec().channelnames)
    inp.close()
    assert {"direct.R", "indirect_diffuse.G", "composite.B"} <= names
    assert (tmp_path / "cornell.ssdo.png").stat().st_size > 0
    assert not list(tmp_path.glob(".*tmp*"))


def test_the_cli_preview_is_the_methods_own_output(tmp_path):
    # It had been the composite: on ao-corner (no ambient light) that is the direct light for
    # every AO method, so SSAO's and GTAO's previews were the same picture.
    import OpenImageIO as oiio

    from renderer.output import tonemap

    def read(path, channels=None):
        inp = oiio.ImageInput.open(str(path))
        spec = inp.spec()
        data = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, "float" if channels else
                                         "uint8")).reshape(spec.height, spec.width, -1)
        names = list(spec.channelnames)
        inp.close()
        return data if channels is None else data[..., [names.index(c) for c in channels]]

    previews = {}
    for method in ("ssao", "gtao"):
        p = _ssgi("render", "ao-corner", "--method", method, "--res", "24", "--out", str(tmp_path))
        assert p.returncode == 0, p.stderr
        ao = read(tmp_path / f"ao-corner.{method}.exr", ["ao.Y"])
        previews[method] = read(tmp_path / f"ao-corner.{method}.png")
        assert np.array_equal(previews[method], tonemap(np.repeat(ao, 3, axis=2)))
    assert not np.array_equal(previews["ssao"], previews["gtao"])


@pytest.mark.parametrize("args,needle", [
    (("render", "cornell", "--set", "bogus=1", "--res", "16"), "unknown setting 'bogus'"),
    (("render", "cornell", "--set", "samples", "--res", "16"), "KEY=VALUE"),
    (("render", "no-such-scene"), "unknown scene"),
    (("render", "far-wall", "--scene-set", "nope=1", "--res", "16"), "nope"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, args, needle):
    p = _ssgi(*args, "--out", str(tmp_path))
    assert p.returncode == 2
    assert needle in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_unlit_methods_skip_the_lighting_when_asked(ctx, loaded):
    from renderer.pipeline import Renderer

    cornell = loaded("cornell", RES).data
    r = Renderer(cornell)
    full = r.render("ssao")
    bare = r.render("ssao", lighting=False)
    assert bare.passes == ["gbuffer", "ssao"] and set(bare.outputs) == {"ao"}
    assert np.array_equal(bare.outputs["ao"], full.outputs["ao"])
    assert set(bare.timings) == {"gbuffer", "ssao"}
    # a method that reads the lighting keeps it: its output needs it
    lit = r.render("ssdo", lighting=False)
    assert "direct" in lit.passes and np.array_equal(
        lit.outputs["indirect_diffuse"], r.render("ssdo").outputs["indirect_diffuse"])


def test_kept_frame_passes_render_what_fresh_ones_do(ctx, loaded):
    """Static frame passes: a renderer reuses its G-buffer, its shadow atlas while the tiles
    are unchanged and its direct light while its settings and atlas are. The outputs are
    bit-identical to running every pass every render; the reused runs are counted and carry
    the cost of a real run. The atlas and the direct light are reused from their second run
    on (a one-pixel probe before the first paid llvmpipe's first-draw costs outside the
    timing: ShadowPass.prepare, Renderer._run_static), the G-buffer from its third (its first
    run may pay them). ``keep_static=False`` (``ssgi bench``) runs every pass every time."""
    data = loaded("env-sky", RES).data
    kept, fresh = Renderer(data), Renderer(data, keep_static=False)
    a = kept.render("ssdo", repeats=3, warmup=1)
    b = fresh.render("ssdo", repeats=3, warmup=1)
    assert a.digest() == b.digest()
    for name, reused in (("gbuffer", 2), ("shadows", 3), ("direct", 3)):
        assert a.timings[name]["reused"] == reused and "reused" not in b.timings[name], name
        assert a.timings[name]["wall_ms"] > 0
    assert "reused" not in a.timings["ssdo"]  # a method pass always runs
    (shadows,) = [p for k, p in kept._passes.items() if k[0] == "shadows"]
    assert shadows.draws == 1
    c = kept.render("ssdo", {"samples": 4})  # another method setting: the same frame
    assert all(c.timings[n]["reused"] == 1 for n in ("gbuffer", "shadows", "direct"))
    assert shadows.draws == 1
    assert c.digest() == fresh.render("ssdo", {"samples": 4}).digest()
    d = kept.render("direct", {"env_lights": 16})  # other lights: another atlas, drawn
    assert "reused" not in d.timings["shadows"] and "reused" not in d.timings["direct"]
    assert d.timings["gbuffer"]["reused"] == 1
    # Back to the first lights: their atlas is kept, but the frame holds the other lights'
    # direct light, so it runs again once before it is reused.
    e = kept.render("ssdo", repeats=3)
    assert e.timings["shadows"]["reused"] == 3 and e.timings["direct"]["reused"] == 2
    assert e.digest() == a.digest()
    (fresh_shadows,) = [p for k, p in fresh._passes.items() if k[0] == "shadows"]
    assert fresh_shadows.draws == 5


def test_passes_of_the_same_shader_text_share_one_program(ctx, loaded):
    """A knob value's new pass compiles nothing (glsl.program shares programs by text), so its
    render needs no warm-up run; a second renderer of the scene compiles nothing either. Their
    outputs are the ones passes with programs of their own give (shared programs carry no
    state from one pass to the next: every pass sets its uniforms in each run)."""
    from renderer import glsl

    data = loaded("cornell", RES).data
    first = Renderer(data)
    a = first.render("ssdo", repeats=2, warmup=1)
    assert a.warmup_runs == 1  # the renderer's first run
    before = glsl.compiled()
    b = first.render("ssdo", {"samples": 4}, repeats=2, warmup=1)
    assert glsl.compiled() == before and b.warmup_runs == 0
    assert b.timings["ssdo"]["repeats"] == 2
    second = Renderer(data)
    c = second.render("ssdo", {"samples": 4}, repeats=1, warmup=1)
    d = second.render("ssdo", repeats=1, warmup=1)
    assert glsl.compiled() == before  # the same texts: the same programs
    assert c.warmup_runs == 1 and d.warmup_runs == 0  # only the second renderer's first run
    assert c.digest() == b.digest() and d.digest() == a.digest()
    # another text (another define) is another program, compiled once
    e = first.render("ssdo", {"estimator": "patch"}, repeats=1, warmup=1)
    assert glsl.compiled() > before and e.warmup_runs == 1
