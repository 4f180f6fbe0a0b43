"""G-buffer parity with Mitsuba's ``aov`` integrator on every built-in scene.

Mitsuba is sampled at pixel centres (the ground truth's own centre sensor,
``groundtruth.footprint``, within 1/256 of a pixel of them), i.e. where the rasterizer
samples, so coverage, depth and normals are the same quantity on both sides. Mitsuba's ``depth`` AOV is ``si.t``: the distance along the camera ray
*from the near-plane origin* (the perspective sensor starts its rays at ``near_clip / cos``),
so the rasterizer's value to compare is |p_view| * (1 - near / z_view).
"""
import numpy as np
import pytest

import mitsuba_ref as M
from conftest import ALL_SCENES
from renderer.pipeline import Renderer

RES = 64


@pytest.fixture(scope="module")
def gbuffers(ctx, loaded):
    out = {}
    for name in ALL_SCENES:
        L = loaded(name, RES)
        r = Renderer(L.data)
        r.render("direct")
        f = r.frame()
        out[name] = (L, {k: f.read(k) for k in ("position", "normal", "albedo", "material")},
                     M.aov_gbuffer(L))
    return out


@pytest.mark.parametrize("name", ALL_SCENES)
def test_gbuffer_matches_mitsuba_aov(gbuffers, name):
    L, g, ref = gbuffers[name]
    cam = L.data.camera
    cov_r = g["normal"][..., 3] > 0.5
    cov_m = ref["depth"] > 0
    assert (cov_r == cov_m).mean() >= 0.995
    keep = cov_r & cov_m & ~M.silhouette_mask(ref, cam)
    assert keep.mean() > 0.2  # the furnace sphere covers a third of the frame
    pos = g["position"]
    dist = np.linalg.norm(pos[..., :3], axis=-1) * (1.0 - cam.near / np.maximum(pos[..., 3], 1e-9))
    rel = np.abs(dist - ref["depth"]) / np.maximum(ref["depth"], 1e-9)
    assert (rel[keep] <= 1e-3).mean() >= 0.99
    # the linear depth channel is -z_view of the position
    np.testing.assert_allclose(pos[..., 3][cov_r], -pos[..., 2][cov_r], rtol=1e-6)
    view = cam.view_matrix()[:3, :3]
    n_ref = ref["normal"] @ view.T
    if any(m.normal_map is not None for m in L.data.materials):
        # Mitsuba's sh_normal AOV is the interpolated normal, before the normalmap BSDF
        # perturbs it: compare on the meshes without a normal map
        mapped = np.array([L.data.materials[int(i)].normal_map is not None if i >= 0 else False
                           for i in g["albedo"][..., 3].ravel().round().astype(int)]).reshape(RES, RES)
        keep &= ~mapped
    cosang = np.clip(np.sum(n_ref * g["normal"][..., :3], -1), -1, 1)
    assert (np.degrees(np.arccos(cosang[keep])) <= 1.0).mean() >= 0.99
    # world position agrees too
    pw = (pos[..., :3] - cam.view_matrix()[:3, 3]) @ view  # view -> world
    err = np.linalg.norm(pw - ref["position"], axis=-1) / np.maximum(ref["depth"], 1e-9)
    assert (err[keep] <= 1e-3).mean() >= 0.99


def test_normal_map_matches_mitsuba_frame(ctx, loaded):
    """The normal-mapped floor's G-buffer normal is Mitsuba's normalmap frame: rebuilt from
    Mitsuba's own hit (uv, dp/du, sh_frame) and its bitmap texture at the pixel centres."""
    import drjit as dr
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    L = loaded("normal-mapped", RES)
    r = Renderer(L.data)
    r.render("direct")
    g = r.frame().read("normal")
    si = M.centre_hits(L)
    nm = next(m for m in L.data.materials if m.normal_map is not None).normal_map
    tex = mi.load_dict({"type": "bitmap", "data": mi.TensorXf(nm.data), "raw": True,
                        "filter_type": "bilinear", "wrap_mode": "repeat"})
    t = tex.eval(si)
    texel = np.stack([np.array(t[0]), np.array(t[1]), np.array(t[2])], -1)
    n = np.stack([np.array(si.sh_frame.n[i]) for i in range(3)], -1)
    dpdu = np.stack([np.array(si.dp_du[i]) for i in range(3)], -1)
    s = dpdu - n * np.sum(n * dpdu, -1, keepdims=True)
    s /= np.maximum(np.linalg.norm(s, axis=-1, keepdims=True), 1e-12)
    tt = np.cross(n, s)
    m = texel * 2 - 1
    mapped = m[:, :1] * s + m[:, 1:2] * tt + m[:, 2:3] * n
    mapped /= np.linalg.norm(mapped, axis=-1, keepdims=True)
    view = L.data.camera.view_matrix()[:3, :3]
    mapped = (mapped @ view.T).reshape(RES, RES, 3)
    shape_ids = np.array(dr.reinterpret_array(mi.UInt32, si.shape)).reshape(RES, RES)
    floor_ptr = [sh for sh in L.mitsuba.shapes() if sh.id() == "floor"][0]
    mask = np.array(si.is_valid()).reshape(RES, RES)
    floor_mask = mask & (shape_ids == np.array(dr.reinterpret_array(
        mi.UInt32, mi.ShapePtr(floor_ptr)))[0])
    assert floor_mask.mean() > 0.2
    cosang = np.clip(np.sum(mapped * g[..., :3], -1), -1, 1)[floor_mask]
    assert (np.degrees(np.arccos(cosang)) <= 1.0).mean() >= 0.99
