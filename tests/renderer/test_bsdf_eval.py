"""renderer/common/bsdf.glsl against Mitsuba's own ``bsdf.eval``, direction by direction.

Each BSDF is loaded by Mitsuba from a dict, translated by the product's translator
(:func:`scenes.bsdfs.material`) and packed into the product's material table; a compute shader
evaluates ``bsdf_eval_cos`` with the G-buffer's per-pixel arguments (albedo.rgb, material.x =
alpha or principled's encoded roughness, material.w = metallic or blend weight, as
renderer/gbuffer writes them) at random (wi, wo) pairs of the upper hemisphere, and Mitsuba
evaluates the same pairs. No shadows, no pixels, no sampling: the formulas alone. Bound: a
relative error of 2e-4 of the pair's value plus 1e-6 absolute (float32 on both sides:
measured at most 1.1e-6 relative for principled, blends and diffuse, with ``-s``; the margin is
for other drivers' transcendentals); roughplastic's diffuse term reads Mitsuba's transmittance from a
table of ROUGH_TABLE_RES cosines with linear interpolation (renderer/materials.py), measured
4e-4 relative at grazing angles, bound 1e-3.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer import glsl, materials
from scenes.bsdfs import material as translate_bsdf
from scenes.mitsuba_variant import mitsuba

# A principled under a wrapper is drawn here on purpose; that the references cannot split
# its lobes there (scenes.bsdfs' MaterialWarning) is not what these tests check.
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*a principled inside:scenes.bsdfs.MaterialWarning")

N = 4096
IN_BINDING, OUT_BINDING = 5, 6
RELATIVE, ABSOLUTE = 2e-4, 1e-6
TABLE_RELATIVE = 1e-3  # cases with a roughplastic: its interpolated transmittance table
SHADER = """
layout(local_size_x = 64) in;
#include "common/bsdf.glsl"
struct Query { vec4 wi; vec4 wo; vec4 albedo; vec4 mat; };
layout(std430, binding = IN_BINDING) readonly buffer In { Query queries[]; };
layout(std430, binding = OUT_BINDING) writeonly buffer Out { vec4 values[]; };
uniform int u_index;
void main() {
    uint i = gl_GlobalInvocationID.x;
    Query q = queries[i];
    vec3 diff;
    values[i] = vec4(bsdf_eval_cos(u_index, q.albedo.rgb, q.mat, q.wi.xyz, q.wo.xyz, diff), 0.0);
}
"""

_PRINCIPLED = {"type": "principled", "base_color": {"type": "rgb", "value": [0.8, 0.3, 0.15]}}
CASES = {
    "principled-default": {"type": "principled"},
    "principled-dielectric": dict(_PRINCIPLED, roughness=0.45, specular=0.7),
    "principled-metal": dict(_PRINCIPLED, roughness=0.3, metallic=1.0),
    "principled-half-metal-tint": dict(_PRINCIPLED, roughness=0.6, metallic=0.4, spec_tint=0.5,
                                       eta=1.6),
    # roughness^2 below principled's alpha clamp: the encoded roughness carries Rr
    "principled-clamped-roughness": dict(_PRINCIPLED, roughness=0.02, metallic=0.2),
    "principled-rough": dict(_PRINCIPLED, roughness=1.0, specular=0.2),
    "blend-diffuse-roughconductor": {
        "type": "blendbsdf", "weight": 0.3,
        "a": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.2, 0.6, 0.3]}},
        "b": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.25, "material": "Au"}},
    "blend-principled-roughplastic": {
        "type": "blendbsdf", "weight": 0.65, "a": dict(_PRINCIPLED, roughness=0.5, metallic=0.5),
        "b": {"type": "roughplastic", "distribution": "ggx", "alpha": 0.3,
              "diffuse_reflectance": {"type": "rgb", "value": [0.1, 0.3, 0.7]}}},
    "roughplastic": {"type": "roughplastic", "distribution": "ggx", "alpha": 0.2},
    # a rough interface from a denser outside: no light gets in at normal incidence (the
    # table's internal reflectance had been 0 / 0 there, and every value NaN)
    "roughplastic-closed-at-normal-incidence": {"type": "roughplastic", "distribution": "ggx",
                                                "alpha": 1.0, "int_ior": 1.0, "ext_ior": 100.0},
    # eta 1: no specular lobe at all (Mitsuba's Fresnel is exactly 0, float32's had been 2e-15,
    # and a metallic's tint opened a lobe 190-6000x above Mitsuba's)
    "principled-no-specular-half-metal": dict(_PRINCIPLED, roughness=0.4, metallic=0.5,
                                              specular=0.0),
    "principled-eta-one-tinted": dict(_PRINCIPLED, roughness=0.4, spec_tint=0.6, eta=1.0),
    "diffuse": {"type": "diffuse"},
}


def _directions(rng, n):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 0.02  # the upper hemisphere, not exactly grazing
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _per_pixel(m) -> tuple[np.ndarray, np.ndarray]:
    """(albedo, material texel) of a pixel of ``m``, as renderer/gbuffer writes them."""
    albedo = np.array([*materials.diffuse_colour(m), 0.0])
    p = m.params
    if m.kind == "principled":
        r = materials.scalar(p["roughness"])
        x = r * r if r * r >= materials.PRINCIPLED_MIN_ALPHA else materials.PRINCIPLED_MIN_ALPHA * (
            0.5 + 0.5 * r / np.sqrt(materials.PRINCIPLED_MIN_ALPHA))
        return albedo, np.array([x, 0.0, 0.0, materials.scalar(p["metallic"])])
    if m.kind == "blendbsdf":
        return albedo, np.array([0.0, 0.0, 0.0, materials.scalar(p["weight"])])
    return albedo, np.array([materials.scalar(p.get("alpha", 0.0)), 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def program(ctx, tmp_path_factory):
    folder = tmp_path_factory.mktemp("bsdf-eval")
    (folder / "eval.comp").write_text(SHADER)
    defines = {**materials.defines(), "ROUGH_TABLE_BINDING": materials.ROUGH_TABLE_BINDING,
               "IN_BINDING": IN_BINDING, "OUT_BINDING": OUT_BINDING,
               "LOBE_DIFFUSE": 1, "LOBE_GLOSSY": 2}
    return glsl.compute(ctx, Path(folder), "eval.comp", defines)


@pytest.mark.parametrize("name", list(CASES))
def test_bsdf_eval_is_mitsubas(ctx, program, name):
    import drjit as dr

    mi = mitsuba()
    bsdf = mi.load_dict(CASES[name])
    m = translate_bsdf(bsdf, 0, Path(f"{name}.dict"))
    rng = np.random.default_rng(sum(map(ord, name)))
    wi, wo = _directions(rng, N), _directions(rng, N)
    si = dr.zeros(mi.SurfaceInteraction3f, N)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(*wi.T.astype(np.float32))
    ref = np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*wo.T.astype(np.float32))))
    ref = ref.reshape(3, N).T if ref.shape[0] == 3 else ref.reshape(N, 3)

    albedo, texel = _per_pixel(m)
    queries = np.zeros((N, 4, 4), np.float32)
    queries[:, 0, :3], queries[:, 1, :3] = wi, wo
    queries[:, 2], queries[:, 3] = albedo, texel
    table = ctx.buffer(materials.table([m]).tobytes())
    rough = ctx.buffer(materials.rough_tables([m]).tobytes())
    qbuf, out = ctx.buffer(queries.tobytes()), ctx.buffer(reserve=N * 16)
    table.bind_to_storage_buffer(materials.MATERIAL_BINDING)
    rough.bind_to_storage_buffer(materials.ROUGH_TABLE_BINDING)
    qbuf.bind_to_storage_buffer(IN_BINDING)
    out.bind_to_storage_buffer(OUT_BINDING)
    program["u_index"] = 0
    program.run(N // 64)
    got = np.frombuffer(out.read(), np.float32).reshape(N, 4)[:, :3]
    for b in (table, rough, qbuf, out):
        b.release()
    assert np.isfinite(got).all()
    assert ref.max() > 0.05  # the cases have real values
    rel = TABLE_RELATIVE if "roughplastic" in name else RELATIVE
    print(name, "max relative error", float(np.max(np.abs(got - ref) / (np.abs(ref) + 1e-3))))
    err = np.abs(got - ref) - (rel * np.abs(ref) + ABSOLUTE)
    worst = int(np.argmax(err.max(axis=1)))
    assert err.max() <= 0.0, (name, wi[worst], wo[worst], got[worst], ref[worst])


def test_principled_diffuse_albedo_table_is_mitsubas_integral():
    """The table behind bsdf.glsl's principled ``diffuse_albedo`` (the environment's diffuse
    term, SSDO's and SSGI's reflectance): Mitsuba's own ``eval`` of the diffuse lobe alone
    (base colour 1; specular 0 gives eta 1, whose zero Fresnel switches the specular lobe
    off: principled's eval does not read the context's lobe mask) summed over a 512 x 256 midpoint grid of the
    hemisphere, at table nodes: measured 3e-7, bound 1e-3."""
    import drjit as dr

    mi = mitsuba()
    table = materials.principled_diffuse_albedo()
    nu, nphi = 512, 256
    mu = (np.arange(nu) + 0.5) / nu
    phi = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    mu_o, ph = (a.ravel() for a in np.meshgrid(mu, phi, indexing="ij"))
    s = np.sqrt(1 - mu_o ** 2)
    wo = mi.Vector3f(*(np.stack([s * np.cos(ph), s * np.sin(ph), mu_o]).astype(np.float32)))
    ctx = mi.BSDFContext()
    worst = 0.0
    for ri in (0, 8, 16):
        bsdf = mi.load_dict({"type": "principled", "base_color": 1.0, "specular": 0.0,
                             "roughness": ri / (materials.PRINCIPLED_ALBEDO_ROUGHNESS - 1)})
        for ci in (4, 16, 32):
            cos_i = ci / (materials.PRINCIPLED_ALBEDO_COS - 1)
            si = dr.zeros(mi.SurfaceInteraction3f, mu_o.size)
            si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
            si.wi = mi.Vector3f(float(np.sqrt(1 - cos_i ** 2)), 0.0, float(cos_i))
            f = np.array(bsdf.eval(ctx, si, wo))[0]
            integral = float(f.sum() * (1.0 / nu) * (2 * np.pi / nphi))  # dw = dmu dphi
            worst = max(worst, abs(integral - table[ri, ci]))
    print("principled diffuse albedo table: worst difference", worst)
    assert worst <= 1e-3


def test_fresnel_diffuse_reflectance_is_mitsubas_on_both_sides_of_one():
    """plastic's internal diffuse Fresnel term is taken at 1 / eta: above 1 when its int_ior is
    below its ext_ior, where the fit's second branch (in 1 / eta) had been evaluated in eta."""
    mi = mitsuba()
    for eta in (0.4, 0.667, 0.87, 1.0, 1.15, 1.5, 2.0, 3.0, 6.0):
        theirs = np.asarray(mi.fresnel_diffuse_reflectance(mi.Float(eta))).ravel()[0]
        assert materials.fresnel_diffuse_reflectance(eta) == pytest.approx(
            float(theirs), rel=1e-5, abs=1e-6), eta
