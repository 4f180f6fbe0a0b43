"""Parity of the materials scenes exported from Blender use: ``principled``, ``bumpmap``,
``blendbsdf`` and ``mask``, each with bitmap textures on its parameters, against Mitsuba.

Each test scene (tests/renderer/xml/) is copied with the textures this module writes into a
temporary folder and loaded at its 64x64 film. Two comparisons per plugin:

* G-buffer: albedo against Mitsuba's ``aov`` integrator (``albedo``: the BSDF's
  ``eval_diffuse_reflectance``), coverage and the shading normal against Mitsuba's own hit,
  texture and frame at the pixel centres (a bump-mapped normal from Mitsuba's
  ``eval_1_grad`` and dp/du, dp/dv; a mask's coverage from its opacity texture), roughness
  against Mitsuba's roughness texture there. Bound: 99 % of the covered pixels off silhouettes
  within 1e-3 (albedo, roughness) or 1 degree (normal), as tests/renderer/test_gbuffer_parity.py;
  measured 100 % (printed with ``-s``).
* Direct light against Mitsuba's ``direct`` component at pixel centres (512 spp): relMSE
  <= 0.005 on the whole image (test_direct_parity.py's bound) and <= 0.002 per shape, with the
  reference's own noise at most a fifth of the first. Measured (``MEASURED``, whole image)
  3.6e-4 to 4.9e-4, of which the reference's noise alone is 2.3e-4 to 3.6e-4 (the rest:
  shadow-map edges); the worst shape 8.4e-4, so the per-shape bound is 2.4x that. What it
  catches, measured: principled without its retro-reflection term 3.4e-3 and 3.9e-3 on the
  constant spheres; the blend weight applied the wrong way round 1.2e-2 to 6.5e-2 per shape.
  (test_bsdf_eval.py checks the formulas themselves to 1e-6.) The mask scene has no noise (a
  point light, no glossy lobe Mitsuba could sample towards an emitter) and agrees to 3e-10.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import groundtruth
import metrics
import mitsuba_ref as M
import scenes
from renderer.pipeline import Renderer, render
from scenes.assets import write_exr
from scenes.mitsuba_variant import mitsuba

# A principled under a wrapper is drawn here on purpose; that the references cannot split
# its lobes there (scenes.bsdfs' MaterialWarning) is not what these tests check.
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*a principled inside:scenes.bsdfs.MaterialWarning")

XML = Path(__file__).parent / "xml"
RES, SPP = 64, 512
BOUND = 0.005
SHAPE_BOUND = 0.002
#: relMSE at pixel centres (whole image, 512 spp; reference noise alone in brackets).
MEASURED = {"principled": 4.1e-4,  # (2.3e-4)
            "bumpmap": 3.6e-4,  # (3.6e-4)
            "blendbsdf": 4.9e-4,  # (3.3e-4)
            "mask": 2.9e-10}  # (2.9e-10)


def _textures(d: Path) -> None:
    d.mkdir(parents=True, exist_ok=True)
    y, x = np.mgrid[0:32, 0:32] / 31.0
    f32 = np.float32
    write_exr(d / "base.exr", np.stack([0.2 + 0.6 * x, 0.3 + 0.4 * y, 0.5 - 0.4 * x * y], -1)
              .astype(f32))
    # spans roughness 0 .. 0.9, the band in the middle below sqrt(0.001), where principled
    # clamps alpha and Rr keeps the roughness
    write_exr(d / "rough.exr", (0.9 * (2 * x - 1) ** 2)[..., None].astype(f32))
    write_exr(d / "metal.exr", (0.8 * ((np.floor(x * 3.99) + np.floor(y * 3.99)) % 2))[..., None]
              .astype(f32))
    v, u = np.mgrid[0:64, 0:64] / 64.0
    write_exr(d / "height.exr", (0.5 + 0.5 * np.sin(2 * np.pi * 3 * u) * np.sin(2 * np.pi * 2 * v))
              [..., None].astype(f32))
    ripples = np.stack([np.sin(2 * np.pi * 4 * u) * 0.5 + 0.5, np.cos(2 * np.pi * 3 * v) * 0.5 + 0.5,
                        u * v], -1)
    write_exr(d / "ripples.exr", ripples.astype(f32))  # RGB: Mitsuba's eval_1 is its luminance
    write_exr(d / "weight.exr", np.clip(1.2 * x - 0.1, 0, 1)[..., None].astype(f32))
    holes = ((x - 0.3) ** 2 + (y - 0.4) ** 2 > 0.03) & ((x - 0.75) ** 2 + (y - 0.6) ** 2 > 0.02)
    write_exr(d / "leaf.exr", holes[..., None].astype(f32))
    # The same maps as 8-bit PNGs, as exporters write them: the colour sRGB-encoded, the
    # roughness and metallic maps raw. Mitsuba keeps their texels as uint8 and decodes each
    # before it filters (scenes.params: the decoding is probed, as the filter is).
    base = np.stack([0.2 + 0.6 * x, 0.3 + 0.4 * y, 0.5 - 0.4 * x * y], -1)
    srgb = np.where(base <= 0.0031308, 12.92 * base, 1.055 * base ** (1 / 2.4) - 0.055)
    _write_png(d / "base.png", srgb)
    _write_png(d / "rough.png", 0.9 * (2 * x - 1) ** 2)
    _write_png(d / "metal.png", 0.8 * ((np.floor(x * 3.99) + np.floor(y * 3.99)) % 2))


def _write_png(path: Path, values: np.ndarray) -> None:
    import OpenImageIO as oiio

    data = np.round(np.clip(values, 0, 1) * 255).astype(np.uint8)
    data = data if data.ndim == 3 else data[..., None]
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), oiio.ImageSpec(data.shape[1], data.shape[0], data.shape[2], "uint8"))
    out.write_image(data)
    out.close()


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("real-materials")
    _textures(folder / "textures")
    out = {}
    for name in MEASURED:
        shutil.copy(XML / f"{name}.xml", folder / f"{name}.xml")
        out[name] = scenes.load(folder / f"{name}.xml")
    png = (XML / "principled.xml").read_text()
    for map_ in ("base", "rough", "metal"):
        assert f"textures/{map_}.exr" in png
        png = png.replace(f"textures/{map_}.exr", f"textures/{map_}.png")
    (folder / "principled-png.xml").write_text(png)
    out["principled-png"] = scenes.load(folder / "principled-png.xml")
    return out


def _shape_masks(L) -> dict[str, np.ndarray]:
    import drjit as dr

    mi = mitsuba()
    ids = np.array(dr.reinterpret_array(mi.UInt32, M.centre_hits(L).shape)).reshape(RES, RES)
    return {s.id(): ids == np.array(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s)))[0]
            for s in L.mitsuba.shapes()}


def _mitsuba_albedo(L) -> np.ndarray:
    mi = mitsuba()
    integ = mi.load_dict({"type": "aov", "aovs": "aa:albedo"})
    img = np.array(mi.render(L.mitsuba, sensor=M.centre_sensor(L), integrator=integ, spp=1))
    return img[..., :3]


def _fraction(ok: np.ndarray, keep: np.ndarray) -> float:
    return float(ok[keep].mean())


def _gbuffer(L):
    r = Renderer(L.data)
    r.render("direct")
    f = r.frame()
    return {k: f.read(k) for k in ("normal", "albedo", "material")}


def _keep(L, g) -> np.ndarray:
    ref = M.aov_gbuffer(L)
    cov = (g["normal"][..., 3] > 0.5) & (ref["depth"] > 0)
    return cov & ~M.silhouette_mask(ref, L.data.camera)


#: Shapes left out of the albedo comparison: Mitsuba's aov albedo of a conductor is its BSDF
#: base class's eval_diffuse_reflectance, pi f(wi, n), which depends on the view; the G-buffer
#: holds 0 for conductors (renderer/frame.py), and so for a blend's conductor part.
CONDUCTOR_PARTS = {"principled_copper"}


@pytest.mark.parametrize("name", ["principled", "principled-png", "blendbsdf", "bumpmap"])
def test_gbuffer_albedo_is_mitsubas_aov(ctx, loaded, name):
    L = loaded[name]
    g = _gbuffer(L)
    keep = _keep(L, g)
    for shape, mask in _shape_masks(L).items():
        if shape in CONDUCTOR_PARTS:
            keep &= ~mask
    assert keep.mean() > 0.3
    err = np.abs(g["albedo"][..., :3] - _mitsuba_albedo(L)).max(axis=-1)
    frac = _fraction(err <= 1e-3, keep)
    print(name, "albedo within 1e-3:", frac)
    assert frac >= 0.99


def _eval_texture(L, tex_obj, si, channels=1):
    values = tex_obj.eval_1(si) if channels == 1 else tex_obj.eval_3(si)
    return np.array(values).reshape(channels, -1).T.reshape(RES, RES, channels)


@pytest.mark.parametrize("name", ["principled", "principled-png"])
def test_principled_roughness_and_metallic_are_mitsubas(ctx, loaded, name):
    """The textured floor's roughness (material.x holds principled's encoded roughness:
    alpha = max(0.001, r^2) above the clamp) and metallic (material.w), against Mitsuba's own
    textures evaluated at Mitsuba's centre hits (EXR maps, and the 8-bit raw PNG ones)."""
    from scenes.params import child_object

    L = loaded[name]
    g = _gbuffer(L)
    floor = _shape_masks(L)["textured"] & _keep(L, g)
    assert floor.sum() > 500
    si = M.centre_hits(L)
    bsdf = next(s for s in L.mitsuba.shapes() if s.id() == "textured").bsdf()
    r = _eval_texture(L, child_object(bsdf, "roughness"), si)[..., 0]
    metal = _eval_texture(L, child_object(bsdf, "metallic"), si)[..., 0]
    x = g["material"][..., 0]
    decoded = np.where(x >= 0.001, np.sqrt(np.maximum(x, 0)), (2 * x / 0.001 - 1) * np.sqrt(0.001))
    assert (r[floor] < np.sqrt(0.001)).sum() > 20  # the clamped range is there
    frac_r = _fraction(np.abs(decoded - r) <= 1e-3, floor)
    frac_m = _fraction(np.abs(g["material"][..., 3] - metal) <= 1e-3, floor)
    alpha_ok = np.abs(np.maximum(x, 0.001) - np.maximum(0.001, r * r)) <= 1e-3
    print("roughness", frac_r, "metallic", frac_m, "alpha", _fraction(alpha_ok, floor))
    assert min(frac_r, frac_m, _fraction(alpha_ok, floor)) >= 0.99


def test_bumpmap_normal_is_mitsubas_frame(ctx, loaded):
    """bumpmap.cpp's normal rebuilt from Mitsuba's hit (sh_frame.n, dp_du, dp_dv, n) and its
    height texture's eval_1_grad at the pixel centres."""
    import drjit as dr

    from scenes.params import child_object

    mi = mitsuba()
    L = loaded["bumpmap"]
    g = _gbuffer(L)
    keep = _keep(L, g)
    si = M.centre_hits(L)
    masks = _shape_masks(L)
    view = L.data.camera.view_matrix()[:3, :3]
    vec = lambda v: np.stack([np.array(v[i]) for i in range(3)], -1)  # noqa: E731
    expected = np.zeros((RES * RES, 3))
    for shape in L.mitsuba.shapes():
        bsdf = shape.bsdf()
        scale = float(mi.traverse(bsdf)["scale"])
        grad = np.array(child_object(bsdf, "nested_texture").eval_1_grad(si)).reshape(2, -1).T
        n, dpdu, dpdv, ng = vec(si.sh_frame.n), vec(si.dp_du), vec(si.dp_dv), vec(si.n)
        du = dpdu + n * (scale * grad[:, :1] - np.sum(n * dpdu, -1, keepdims=True))
        dv = dpdv + n * (scale * grad[:, 1:] - np.sum(n * dpdv, -1, keepdims=True))
        nb = np.cross(du, dv)
        nb /= np.maximum(np.linalg.norm(nb, axis=-1, keepdims=True), 1e-30)  # misses: 0
        nb = np.where(np.sum(ng * nb, -1, keepdims=True) < 0, -nb, nb)
        m = masks[shape.id()].ravel()
        expected[m] = nb[m]
    dr.eval()
    expected = (expected @ view.T).reshape(RES, RES, 3)
    cosang = np.clip(np.sum(expected * g["normal"][..., :3], -1), -1, 1)
    ang = np.degrees(np.arccos(cosang))
    unbumped = np.degrees(np.arccos(np.clip(np.sum(M.aov_gbuffer(L)["normal"] @ view.T
                                                   * expected, -1), -1, 1)))
    assert np.median(unbumped[keep]) > 3.0  # the bumps tilt the normal
    frac = _fraction(ang <= 1.0, keep)
    print("bump normal within 1 degree:", frac, "max", ang[keep].max())
    assert frac >= 0.99


def test_mask_coverage_is_mitsubas_opacity(ctx, loaded):
    """The alpha-tested panel covers exactly the pixels whose Mitsuba opacity (nearest-
    filtered binary bitmap at the centre hit) is >= 0.5; everything the G-buffer shows is
    Mitsuba's surface there."""
    from scenes.params import child_object

    L = loaded["mask"]
    g = _gbuffer(L)
    si = M.centre_hits(L)
    panel = _shape_masks(L)["panel"]
    bsdf = next(s for s in L.mitsuba.shapes() if s.id() == "panel").bsdf()
    opacity = _eval_texture(L, child_object(bsdf, "opacity"), si)[..., 0]
    holes = panel & (opacity < 0.5)
    assert holes.sum() > 30 and (panel & ~holes).sum() > 300
    covered = g["normal"][..., 3] > 0.5
    assert not covered[holes].any()  # the background shows through: nothing behind the panel
    assert covered[panel & ~holes].all()


@pytest.fixture(scope="module")
def direct(ctx, loaded, gt_cache):
    out = {}
    for name, L in loaded.items():
        ref = groundtruth.get_reference(L, "direct", spp=SPP, footprint="centre",
                                        cache_dir=gt_cache)
        out[name] = (ref.layer("direct"), ref.variance("direct"),
                     render(L.data, "direct").outputs["direct"])
    return out


@pytest.mark.parametrize("name", list(MEASURED))
def test_direct_light_is_mitsubas(loaded, direct, name):
    L = loaded[name]
    gt, var, out = direct[name]
    assert np.isfinite(out).all()
    noise = float(np.mean(var / (gt ** 2 + metrics.RELMSE_EPSILON)))
    assert noise < 0.2 * BOUND  # the reference can judge the bound
    whole = metrics.relmse(gt, out)
    per_shape = {}
    for shape, mask in _shape_masks(L).items():
        if mask.sum() >= 100:
            per_shape[shape] = metrics.relmse(gt[mask][:, None], out[mask][:, None])
    print(name, "relMSE", whole, "noise", noise, per_shape)
    assert whole <= BOUND
    assert max(per_shape.values()) <= SHAPE_BOUND, per_shape
