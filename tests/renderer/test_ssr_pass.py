"""The SSR pass: settings, identical images from both tracers, hard cases finite and sane."""
import re
from pathlib import Path

import numpy as np
import pytest

import scenes
from renderer.errors import RendererError
from renderer.hiz import HiZ
from renderer.settings import resolve
from renderer.ssr import SSRPass
from renderer.ssr.pass_ import traced_pixels
from renderer.ssr_harness.frames import read, scene_frame
from renderer.ssr_harness.rays import trace_view_rays
from renderer.timing import PassTimer

MIRROR_FLOOR = Path(scenes.resolve("mirror-floor").path)


def run_pass(ctx, scene, w, h, tracer="hiz", **settings):
    renderer, frame = scene_frame(scene, w, h)
    p = SSRPass(ctx, w, h, tracer=tracer, settings=settings, debug=True)
    outs = p.run(frame, renderer.camera, renderer.material_buffer, PassTimer(ctx))
    arrays = {k: read(t, w, h) for k, t in outs.items()}
    arrays["first_hit"] = read(p.first_hit, w, h)
    arrays["frame"] = {k: frame.read(k) for k in ("position", "normal", "albedo", "material",
                                                    "direct_diffuse")}
    p.release()
    return arrays


def check_sane(out, label):
    spec, hit, it = out["specular_indirect"], out["hit_mask"], out["iterations"]
    for name, a in (("specular_indirect", spec), ("hit_mask", hit), ("iterations", it)):
        assert np.isfinite(a).all(), (label, name)
    assert (spec[..., :3] >= 0).all(), label
    # weight F * G1 <= specular_reflectance <= 1 per ray: never brighter than the brightest hit
    assert spec[..., :3].max() <= out["frame"]["direct_diffuse"][..., :3].max() * (1 + 1e-5), label
    assert ((hit >= 0) & (hit <= 1)).all(), label
    assert (it >= 0).all() and (it == np.round(it)).all(), label


def test_settings_are_declared_and_validated(ctx):
    s = SSRPass.SETTINGS
    for key in ("rays", "thickness", "infinite_thickness", "max_distance", "start_offset",
                "stride", "jitter", "max_steps", "start_level", "max_iterations", "edge_fade",
                "distance_fade", "backface_reject", "seed", "pyramid"):
        assert key in s
    assert resolve(s, {"thickness": "0.5", "rays": "8"})["rays"] == 8
    for bad in ({"rays": 0}, {"thickness": -1}, {"stride": 1.5}, {"nope": 1},
                {"thickness": "nan"}, {"infinite_thickness": "maybe"}, {"pyramid": "octs"}):
        with pytest.raises(RendererError):
            SSRPass(ctx, 8, 8, tracer="hiz", settings=bad)
    with pytest.raises(RendererError, match="tracer"):
        SSRPass(ctx, 8, 8, tracer="cone")


@pytest.mark.parametrize("scene", ["mirror-floor", "glossy-ramp", "thin-poles"])
def test_both_tracers_give_the_same_image(ctx, scene):
    w, h = 160, 120
    a = run_pass(ctx, scene, w, h, "linear", rays=2)
    b = run_pass(ctx, scene, w, h, "hiz", rays=2)
    np.testing.assert_array_equal(a["specular_indirect"], b["specular_indirect"])
    np.testing.assert_array_equal(a["hit_mask"], b["hit_mask"])
    assert a["hit_mask"].mean() > 0.05
    assert b["iterations"].sum() < 0.6 * a["iterations"].sum()
    check_sane(a, scene)
    check_sane(b, scene)


@pytest.mark.parametrize("scene", ["mirror-floor", "glossy-ramp", "normal-mapped", "thin-poles",
                                   "offscreen-pan", "grazing"])
def test_builtin_scenes_stay_finite_and_sane(ctx, scene):
    out = run_pass(ctx, scene, 128, 96, "hiz", rays=2)
    check_sane(out, scene)
    traced = traced_pixels(out["frame"]["material"], out["frame"]["normal"])
    assert traced.any()
    # Only the pixels ssr.comp's glossy test admits reflect, or trace at all.
    assert (out["specular_indirect"][~traced][..., :3] == 0).all()
    assert (out["iterations"][~traced] == 0).all()


def _variant(tmp_path, bsdf: str) -> Path:
    text = MIRROR_FLOOR.read_text().replace('<bsdf type="conductor"/>', bsdf, 1)
    p = tmp_path / "variant.xml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("bsdf", [
    '<bsdf type="conductor"/>',
    '<bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="1.0"/></bsdf>',
    '<bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.001"/></bsdf>',
    '<bsdf type="plastic"/>',
    '<bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="1.0"/></bsdf>',
])
def test_roughness_zero_to_one(ctx, tmp_path, bsdf):
    out = run_pass(ctx, _variant(tmp_path, bsdf), 96, 96, "hiz", rays=4)
    check_sane(out, bsdf)
    floor = out["frame"]["albedo"][..., 3].round() == 0
    assert out["specular_indirect"][floor][..., :3].mean() > 0  # the floor does reflect


def _floor_self_hits(out):
    """Fraction of floor pixels (material 0) whose first ray hit a floor pixel: on a plane a
    reflected ray cannot meet the plane again, so each one is a self-intersection."""
    mat = out["frame"]["albedo"][..., 3].round().astype(int)
    floor = (mat == 0) & (out["frame"]["normal"][..., 3] > 0.5)
    fh = out["first_hit"]
    hit = fh[..., 2] > 0.5
    h = mat.shape[0]
    target = mat[h - 1 - fh[..., 1].astype(int).clip(0, h - 1), fh[..., 0].astype(int).clip(0)
                 .clip(0, mat.shape[1] - 1)]
    return float((floor & hit & (target == 0)).sum() / max(floor.sum(), 1))


@pytest.mark.parametrize("w,h", [(256, 256), (3840, 240)])
def test_start_offset_scales_with_the_pixel_footprint(ctx, w, h):
    # 3840 wide: the horizontal pixel footprint of 4K, at a fraction of the cost.
    default = _floor_self_hits(run_pass(ctx, "grazing", w, h, "hiz", rays=1))
    none = _floor_self_hits(run_pass(ctx, "grazing", w, h, "hiz", rays=1, start_offset=0))
    assert default <= 1e-3, default
    assert none > 10 * max(default, 1e-4), (none, default)


def test_rays_towards_the_camera_are_clipped_at_the_near_plane(ctx):
    w, h = 200, 150
    renderer, frame = scene_frame("thin-poles", w, h)
    cam = renderer.camera
    hiz = HiZ(ctx, w, h)
    from renderer.ssr.pass_ import HIT_DEPTH_SCALE
    hiz.build_from_position(frame.textures["position"], hit_limit=cam.far * HIT_DEPTH_SCALE)
    pos, nrm = frame.read("position"), frame.read("normal")
    rng = np.random.default_rng(1)
    covered = np.flatnonzero(nrm[..., 3].ravel() > 0.5)
    pick = rng.choice(covered, 4000)
    o = pos.reshape(-1, 4)[pick, :3]
    n = nrm.reshape(-1, 4)[pick, :3]
    v = o / np.linalg.norm(o, axis=1, keepdims=True)
    mirror = v - 2 * (v * n).sum(1, keepdims=True) * n          # reflection
    towards = -v + 0.3 * rng.normal(size=v.shape)               # roughly at the eye
    straight = np.tile([0.0, 0.0, 1.0], (len(o), 1))            # exactly along +z
    dirs = np.concatenate([mirror, towards, straight])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    origins = np.tile(o + n * 1e-3, (3, 1))
    assert (dirs[:, 2] > 0).mean() > 0.5  # most rays head towards the camera
    thickness = 0.3
    res = trace_view_rays(hiz, cam, origins, dirs, tracer="hiz", thickness=thickness)
    ref = trace_view_rays(hiz, cam, origins, dirs, tracer="linear", thickness=thickness)
    np.testing.assert_array_equal(res["hit"], ref["hit"])
    seg = res["segment"]
    ok = seg[:, 0] >= 0
    assert np.isfinite(seg).all()
    assert (seg[ok] >= -1e-3).all()
    assert (seg[ok][:, ::2] <= w + 1e-3).all() and (seg[ok][:, 1::2] <= h + 1e-3).all()
    # every hit lies on its ray: distance from the hit pixel's point to the ray's line is within
    # the thickness plus a few pixel footprints
    cell = res["cell"][res["hit"]]
    q = pos[h - 1 - cell[:, 1], cell[:, 0], :3]
    oo, dd = origins[res["hit"]], dirs[res["hit"]]
    rel = q - oo
    along = (rel * dd).sum(1)
    dist = np.linalg.norm(rel - along[:, None] * dd, axis=1)
    footprint = 2.0 / (cam.projection_matrix()[1, 1] * h) * -q[:, 2]
    assert res["hit"].sum() > 100
    # (a hit may sit up to the thickness behind the ray's point, so slightly behind the origin)
    assert (along > -(thickness + 4 * footprint)).all()
    assert (dist <= thickness + 4 * footprint).mean() >= 0.999
    hiz.release()


def test_infinite_thickness_hits_at_least_as_often(ctx):
    thin = run_pass(ctx, "thin-poles", 128, 96, "hiz", rays=1, thickness=0.01)
    inf = run_pass(ctx, "thin-poles", 128, 96, "hiz", rays=1, infinite_thickness=True)
    assert inf["hit_mask"].sum() > thin["hit_mask"].sum()
    check_sane(inf, "infinite thickness")


def test_fades_only_darken(ctx):
    base = run_pass(ctx, "mirror-floor", 128, 128, "hiz", rays=1)
    faded = run_pass(ctx, "mirror-floor", 128, 128, "hiz", rays=1, edge_fade=0.2,
                     distance_fade=0.5, max_distance=6.0)
    assert (faded["specular_indirect"] <= base["specular_indirect"] + 1e-6).all()
    assert faded["specular_indirect"].sum() < base["specular_indirect"].sum()


def test_strided_march_is_finite_and_cheaper(ctx):
    exact = run_pass(ctx, "mirror-floor", 128, 128, "linear", rays=1)
    strided = run_pass(ctx, "mirror-floor", 128, 128, "linear", rays=1, stride=4, jitter=1.0)
    check_sane(strided, "stride 4")
    assert strided["iterations"].sum() < 0.5 * exact["iterations"].sum()
    # same picture up to the cells it skips
    agree = (strided["hit_mask"] == exact["hit_mask"]).mean()
    assert agree > 0.9, agree


@pytest.mark.parametrize("scene", ["mirror-floor", "thin-poles", "glossy-ramp"])
def test_starts_on_depth_discontinuities(ctx, scene):
    # Glossy pixels with a much nearer 4-neighbour sit on a silhouette: their rays start right
    # behind an occluder's edge. With a finite thickness they pass behind it; a hit on an
    # adjacent pixel would be the start leaking into the occluder.
    w = h = 160
    out = run_pass(ctx, scene, w, h, "hiz", rays=1)
    check_sane(out, scene)
    z = out["frame"]["position"][..., 3]
    glossy = traced_pixels(out["frame"]["material"], out["frame"]["normal"])
    edge = np.zeros_like(glossy)
    for axis in (0, 1):
        for shift in (1, -1):
            edge |= np.roll(z, shift, axis) < 0.9 * z
    starts = glossy & edge
    assert starts.sum() > 50
    fh = out["first_hit"]
    yy, xx = np.mgrid[0:h, 0:w]
    adjacent = (fh[..., 2] > 0.5) & (np.hypot(fh[..., 0] - xx, (h - 1 - fh[..., 1]) - yy) <= 1.5)
    assert (adjacent & starts).sum() <= 0.01 * starts.sum()


def test_a_mirror_pixel_shows_the_direct_light_of_the_pixel_its_ray_hit(ctx):
    """Shading, after the trace: on mirror-floor's bare conductor (Mitsuba's perfect mirror,
    F = 1) with one ray and no fades, a floor pixel's reflection is exactly the direct light of
    the pixel its ray hit. The oracle tests check which pixel the ray hits; this checks that
    the hit pixel is the one shaded (a lookup one pixel off moves mirror-floor's error by
    under 3 %, below what the image gate can see)."""
    w, h = 128, 96
    renderer, frame = scene_frame("mirror-floor", w, h)
    # Every pixel's stand-in direct light is its own coordinates: a lookup one pixel off
    # shows its neighbour's, however uniform the scene's colours are there.
    gy, gx = np.mgrid[0:h, 0:w].astype(np.float32)  # GL rows: bottom first
    held_gl = np.stack([(gx + 0.5) / w, (gy + 0.5) / h, np.full_like(gx, 0.25),
                        np.ones_like(gx)], axis=-1)
    frame.textures["direct_diffuse"].write(held_gl.tobytes())
    p = SSRPass(ctx, w, h, tracer="hiz", settings={"rays": 1}, debug=True)
    outs = p.run(frame, renderer.camera, renderer.material_buffer, PassTimer(ctx))
    out = {k: read(t, w, h) for k, t in outs.items()}
    out["first_hit"] = read(p.first_hit, w, h)
    out["frame"] = {k: frame.read(k) for k in ("albedo", "normal", "direct_diffuse")}
    p.release()
    mat = out["frame"]["albedo"][..., 3].round().astype(int)
    floor = (mat == 0) & (out["frame"]["normal"][..., 3] > 0.5)
    fh = out["first_hit"]
    hit = floor & (fh[..., 2] > 0.5)
    assert hit.sum() > 0.2 * floor.sum()  # a real share of the floor reflects something
    ys, xs = np.nonzero(hit)
    # first_hit holds GL cell coordinates (row 0 at the bottom); read() returns top row first.
    hy, hx = h - 1 - fh[ys, xs, 1].astype(int), fh[ys, xs, 0].astype(int)
    shown = out["specular_indirect"][ys, xs, :3]
    held = out["frame"]["direct_diffuse"][hy, hx, :3]
    # A hit on a surface facing away along the ray is rejected (backface_reject) and shows
    # black: those are the only pixels allowed to differ, and they must be few.
    rejected = ~shown.any(axis=-1)
    assert rejected.mean() < 0.05, rejected.mean()
    np.testing.assert_allclose(shown[~rejected], held[~rejected], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("scene,size", [("mirror-floor", (317, 211)), ("mirror-floor", (1, 64)),
                                        ("mirror-floor", (64, 1)), ("glossy-ramp", (3, 5)),
                                        ("glossy-ramp", (2, 2)), ("glossy-ramp", (96, 80))])
def test_the_walk_over_children_bounds_renders_what_the_rg_walk_does(ctx, scene, size):
    """pyramid = "quads" at odd, one-pixel and tiny sizes (children bounds of 0 or 1 level, odd
    edges), GGX rays and mirror rays: every output but the fetch counts is the RG32F walk's to
    the bit, and the counts are finite whole numbers."""
    w, h = size
    renderer, frame = scene_frame(scene, w, h)
    out = {}
    for pyramid in ("rg", "quads"):
        p = SSRPass(ctx, w, h, tracer="hiz", settings={"pyramid": pyramid, "thickness": 0.2})
        try:
            res = p.run(frame, renderer.camera, renderer.material_buffer)
            out[pyramid] = {k: read(t, w, h) for k, t in res.items()}
        finally:
            p.release()
    for name in ("specular_indirect", "hit_mask"):
        np.testing.assert_array_equal(out["quads"][name], out["rg"][name], err_msg=name)
    it = out["quads"]["iterations"]
    assert np.isfinite(it).all() and (it == np.round(it)).all() and (it >= 0).all()
    assert out["rg"]["hit_mask"].any() or min(size) < 4  # the tiny films may hit nothing


def test_both_walks_render_every_library_scene_alike(ctx):
    """Every built-in scene with SSR or SSGI, at its own resolution (the hard cases' 1e-4..1e4
    depth range, near-plane mirrors and degenerate meshes included): the walk over children
    bounds renders every output but the fetch counts bit-identical to the RG32F walk, and
    reads fewer depths in all (measured x0.75 to x0.86 per scene)."""
    from renderer.pipeline import Renderer
    from scenes.registry import SCENES

    pairs = [(info.name, m) for info in SCENES for m in ("ssr-hiz", "ssgi") if m in info.methods]
    assert len(pairs) >= 15
    for name in dict(pairs):
        rd = Renderer(scenes.load(name).data)
        for method in [m for n, m in pairs if n == name]:
            rg, quads = (rd.render(method, {"pyramid": p}, repeats=1).outputs
                         for p in ("rg", "quads"))
            for k in rg:
                if k != "iterations":
                    np.testing.assert_array_equal(quads[k], rg[k], err_msg=f"{name} {method} {k}")
            fetches = [o["iterations"].sum(dtype=np.float64) for o in (rg, quads)]
            assert 0 < fetches[1] < fetches[0], (name, method, fetches)
