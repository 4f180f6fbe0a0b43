"""principled's lobes, split by the references themselves: Mitsuba's ``principled`` evaluates
the whole BSDF whatever lobe the context asks for, so ``env.diffuse`` and the lobe layers of
``indirect1`` took its specular reflection for diffuse light (env-interior's unshadowed
environment term came out 2.2x the renderer's). groundtruth.integrators.principled_diffuse
makes the split from the BSDF's attributes; Mitsuba's own whole BSDF is the check
(tests/renderer/test_environment_albedo.py checks it through the product)."""
from __future__ import annotations

import numpy as np
import pytest

from groundtruth.integrators import lobe_split_eval
from scenes.mitsuba_variant import mitsuba

N = 4096
BASE = {"type": "rgb", "value": [0.6, 0.4, 0.2]}


def _pairs(mi, seed=3):
    """N (wi, wo) pairs over the upper hemisphere, cosine-distributed, at a flat point."""
    import drjit as dr

    rng = np.random.default_rng(seed)

    def dirs():
        u = rng.random((2, N)).astype(np.float32)
        return mi.warp.square_to_cosine_hemisphere(mi.Point2f(u[0], u[1]))

    si = dr.zeros(mi.SurfaceInteraction3f, N)
    si.n = mi.Normal3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(si.n)
    si.wi = dirs()
    return si, dirs()


def _eval(mi, bsdf, si, wo, flags=None):
    ctx = mi.BSDFContext() if flags is None else mi.BSDFContext(mi.TransportMode.Radiance, flags)
    return np.asarray(bsdf.eval(ctx, si, wo))


def test_mitsubas_principled_ignores_the_lobe_mask():
    """Why the split exists; should Mitsuba honour the mask one day, this fails and the
    workaround can go."""
    mi = mitsuba()
    b = mi.load_dict({"type": "principled", "base_color": BASE, "roughness": 0.3})
    si, wo = _pairs(mi)
    whole = _eval(mi, b, si, wo)
    assert np.array_equal(_eval(mi, b, si, wo, mi.BSDFFlags.Diffuse), whole)
    assert np.array_equal(_eval(mi, b, si, wo, mi.BSDFFlags.Glossy), whole)


@pytest.mark.parametrize("params", [
    {"roughness": 0.6}, {"roughness": 0.05}, {"roughness": 0.3, "flatness": 0.5},
    {"roughness": 0.5, "sheen": 0.7, "sheen_tint": 0.4}, {"roughness": 0.5, "metallic": 0.3},
    {"roughness": 0.9, "flatness": 1.0, "sheen": 1.0},
])
def test_without_a_specular_lobe_the_diffuse_lobe_is_mitsubas_whole_bsdf(params):
    """specular = 0 (eta 1) leaves principled no specular reflection: its whole eval is then
    its diffuse lobe, computed by Mitsuba, against which ours is checked to float rounding."""
    mi = mitsuba()
    b = mi.load_dict({"type": "principled", "base_color": BASE, "specular": 0.0, **params})
    si, wo = _pairs(mi)
    whole = _eval(mi, b, si, wo)
    diffuse = np.asarray(lobe_split_eval(mi, b, si, wo, mi.Bool(True), "diffuse"))
    glossy = np.asarray(lobe_split_eval(mi, b, si, wo, mi.Bool(True), "glossy"))
    assert whole.max() > 0.1
    assert np.abs(diffuse - whole).max() <= 1e-6 * whole.max()
    assert 0.0 <= glossy.min() and glossy.max() <= 1e-6 * whole.max()


@pytest.mark.parametrize("params", [{"roughness": 0.4}, {"roughness": 0.1, "clearcoat": 0.5},
                                    {"roughness": 0.4, "metallic": 1.0}])
def test_the_lobes_add_up_to_the_whole_bsdf(params):
    mi = mitsuba()
    b = mi.load_dict({"type": "principled", "base_color": BASE, **params})
    si, wo = _pairs(mi)
    whole = _eval(mi, b, si, wo)
    diffuse = np.asarray(lobe_split_eval(mi, b, si, wo, mi.Bool(True), "diffuse"))
    glossy = np.asarray(lobe_split_eval(mi, b, si, wo, mi.Bool(True), "glossy"))
    assert np.abs(diffuse + glossy - whole).max() <= 1e-6 * whole.max()
    assert glossy.min() >= 0.0 and glossy.max() > 0.05 * whole.max()  # the specular is there
    if params.get("metallic") == 1.0:
        assert not diffuse.any()  # a metal has no diffuse lobe
    else:
        # The sum holds by construction (glossy is what the diffuse leaves); the diffuse part
        # itself is Mitsuba's own eval of the same BSDF without its specular and clearcoat.
        alone = mi.load_dict({"type": "principled", "base_color": BASE,
                              **params, "specular": 0.0, "clearcoat": 0.0})
        expected = _eval(mi, alone, si, wo)
        assert expected.max() > 0.1
        assert np.abs(diffuse - expected).max() <= 1e-6 * whole.max()


@pytest.mark.parametrize("bsdf", [
    {"type": "diffuse"}, {"type": "roughplastic", "alpha": 0.3},
    {"type": "roughconductor", "alpha": 0.2}, {"type": "plastic"},
])
def test_other_bsdfs_keep_their_own_masked_eval(bsdf):
    mi = mitsuba()
    b = mi.load_dict(bsdf)
    si, wo = _pairs(mi)
    for lobe, flags in (("diffuse", mi.BSDFFlags.Diffuse), ("glossy", mi.BSDFFlags.Glossy)):
        split = np.asarray(lobe_split_eval(mi, b, si, wo, mi.Bool(True), lobe))
        own = _eval(mi, b, si, wo, flags)  # a lobe the BSDF lacks comes back as one zero
        assert np.array_equal(split, np.broadcast_to(own, split.shape))


def test_a_twosided_principled_splits_on_its_back_too():
    """twosided passes principled's attributes through and mirrors both directions to the
    front: its back splits as its front does; a one-sided principled's back is all 0."""
    import drjit as dr

    mi = mitsuba()
    inner = {"type": "principled", "base_color": BASE, "roughness": 0.4, "specular": 0.0}
    for bsdf, back_lit in ((mi.load_dict({"type": "twosided", "b": inner}), True),
                           (mi.load_dict(inner), False)):
        si, wo = _pairs(mi)
        si.wi = mi.Vector3f(si.wi.x, si.wi.y, -si.wi.z)  # both below the surface
        wo = mi.Vector3f(wo.x, wo.y, -wo.z)
        whole = _eval(mi, bsdf, si, wo)
        diffuse = np.asarray(lobe_split_eval(mi, bsdf, si, wo, mi.Bool(True), "diffuse"))
        glossy = np.asarray(lobe_split_eval(mi, bsdf, si, wo, mi.Bool(True), "glossy"))
        assert (whole.max() > 0.1) == back_lit
        assert np.abs(diffuse - whole).max() <= 1e-6 * max(whole.max(), 1.0)
        assert glossy.min() >= 0.0 and glossy.max() <= 1e-6 * max(whole.max(), 1.0)
        assert dr.width(si.wi) == N
