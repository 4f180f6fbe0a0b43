"""The material table every shading pass reads: one std430 record per SceneData material.

Per-pixel values (textured diffuse reflectance, textured GGX alpha, the normal-mapped normal)
are resolved by the G-buffer pass; this table carries the constants. Layout (4 x vec4):

  eta_kind       rgb: conductor eta        w: kind (MATERIAL_KINDS)
  k_alpha        rgb: conductor k          w: constant GGX alpha (0 for smooth plugins)
  specular_flags rgb: specular_reflectance w: flags (FLAG_*)
  dielectric     x: plastic eta  y: fdr_int (Mitsuba's internal diffuse Fresnel reflectance)
                 z: 1 / eta^2    w: roughplastic's internal reflectance (m_internal_reflectance)

roughplastic's diffuse term uses two quantities Mitsuba precomputes from (alpha, eta): the
external transmittance t(cos theta) of the rough interface and the internal reflectance. They
are not exposed, so :func:`rough_tables` recovers them from Mitsuba's own ``eval`` of a
roughplastic with the same alpha and eta (specular off): eval = K t(cos_i) t(cos_o) cos_o with
K = rho / (1 - R) / eta^2 / pi (rho / (1 - rho R) when nonlinear), sampled at ROUGH_TABLE_RES
cosines in [0, 1] and read back with linear interpolation (``rough_table`` SSBO).
"""
from __future__ import annotations

import numpy as np

from scenes.model import Material, Texture

MATERIAL_KINDS = {"diffuse": 0, "conductor": 1, "roughconductor": 2, "plastic": 3,
                  "roughplastic": 4}
FLAG_TWO_SIDED = 1
FLAG_NONLINEAR = 2
FLAG_ALPHA_TEXTURE = 4
FLAG_DIFFUSE_TEXTURE = 8
FLAG_NORMAL_MAP = 16
RECORD_VEC4 = 4
MATERIAL_BINDING = 0  # SSBO binding point of the table in every shading pass
ROUGH_TABLE_BINDING = 3  # SSBO of roughplastic transmittance tables (passes that evaluate BSDFs)
ROUGH_TABLE_RES = 64


def defines() -> dict:
    """The kinds and flags as GLSL #defines (the only place GLSL learns them)."""
    out = {f"KIND_{k.upper()}": v for k, v in MATERIAL_KINDS.items()}
    out.update(ROUGH_TABLE_RES=ROUGH_TABLE_RES,
               FLAG_TWO_SIDED=FLAG_TWO_SIDED, FLAG_NONLINEAR=FLAG_NONLINEAR,
               FLAG_ALPHA_TEXTURE=FLAG_ALPHA_TEXTURE, FLAG_DIFFUSE_TEXTURE=FLAG_DIFFUSE_TEXTURE,
               FLAG_NORMAL_MAP=FLAG_NORMAL_MAP, MATERIAL_BINDING=MATERIAL_BINDING)
    return out


def _rgb(value) -> tuple[float, float, float]:
    if isinstance(value, Texture):
        return (0.0, 0.0, 0.0)
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    return tuple(float(v) for v in value)


def scalar(value) -> float:
    """A float parameter that the translator may hand over as an RGB triple (a constant
    ``texture``-kind parameter such as ``alpha``): its first channel."""
    if isinstance(value, (tuple, list, np.ndarray)):
        return float(np.ravel(value)[0])
    return float(value)


def fresnel_diffuse_reflectance(eta: float) -> float:
    """Mitsuba's fit of the hemispherical Fresnel reflectance (Egan-Hilgeman / d'Eon-Irving)."""
    if eta < 1.0:
        return 0.0636 / eta + eta * (eta * -1.4399 + 0.7099) + 0.6681
    c = (0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881)
    return sum(ci * eta ** i for i, ci in enumerate(c))


def pack(material: Material) -> np.ndarray:
    p = material.params
    kind = MATERIAL_KINDS[material.kind]
    flags = 0
    if material.two_sided:
        flags |= FLAG_TWO_SIDED
    if p.get("nonlinear"):
        flags |= FLAG_NONLINEAR
    alpha = p.get("alpha", 0.0)
    if isinstance(alpha, Texture):
        flags |= FLAG_ALPHA_TEXTURE
        alpha = 0.0
    alpha = scalar(alpha)
    diffuse = p.get("reflectance", p.get("diffuse_reflectance"))
    if isinstance(diffuse, Texture):
        flags |= FLAG_DIFFUSE_TEXTURE
    if material.normal_map is not None:
        flags |= FLAG_NORMAL_MAP
    eta_d = scalar(p.get("eta", 1.5)) if material.kind in ("plastic", "roughplastic") else 1.0
    rec = np.zeros((RECORD_VEC4, 4), np.float32)
    rec[0, :3] = _rgb(p.get("eta", 0.0)) if kind in (1, 2) else 0.0
    rec[0, 3] = kind
    rec[1, :3] = _rgb(p.get("k", 0.0)) if kind in (1, 2) else 0.0
    rec[1, 3] = float(alpha)
    rec[2, :3] = _rgb(p.get("specular_reflectance", 1.0))
    rec[2, 3] = flags
    rec[3, 0] = eta_d
    rec[3, 1] = fresnel_diffuse_reflectance(1.0 / eta_d) if kind in (3, 4) else 0.0
    rec[3, 2] = 1.0 / (eta_d * eta_d)
    return rec


def table(materials) -> np.ndarray:
    """All records, (N, 4, 4) float32, ready for ``ctx.buffer(table.tobytes())``."""
    recs = np.stack([pack(m) for m in materials]).astype(np.float32)
    for i, m in enumerate(materials):
        if m.kind == "roughplastic":
            recs[i, 3, 3] = _rough_quantities(scalar(m.params.get("alpha", 0.1)),
                                              scalar(m.params.get("eta", 1.5)))[1]
    return recs


def rough_tables(materials) -> np.ndarray:
    """(N, ROUGH_TABLE_RES) float32: roughplastic external transmittance t(cos) at cos =
    i / (ROUGH_TABLE_RES - 1); zeros for other materials."""
    out = np.zeros((max(len(materials), 1), ROUGH_TABLE_RES), np.float32)
    for i, m in enumerate(materials):
        if m.kind == "roughplastic":
            out[i] = _rough_quantities(scalar(m.params.get("alpha", 0.1)),
                                       scalar(m.params.get("eta", 1.5)))[0]
    return out


_ROUGH_CACHE: dict = {}


def _rough_quantities(alpha: float, eta: float):
    """(t table, internal reflectance) of Mitsuba's roughplastic with this alpha and eta."""
    key = (round(alpha, 7), round(eta, 7))
    if key in _ROUGH_CACHE:
        return _ROUGH_CACHE[key]
    import drjit as dr

    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    c = np.maximum(np.linspace(0.0, 1.0, ROUGH_TABLE_RES), 1e-3)

    def evaluate(rho, nonlinear):
        bsdf = mi.load_dict({"type": "roughplastic", "distribution": "ggx", "alpha": alpha,
                             "int_ior": eta, "ext_ior": 1.0, "specular_reflectance": 0.0,
                             "diffuse_reflectance": rho, "nonlinear": nonlinear})
        n = c.size
        si = dr.zeros(mi.SurfaceInteraction3f, n)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        s = np.sqrt(1.0 - c * c).astype(np.float32)
        zero = np.zeros(n, np.float32)
        si.wi = mi.Vector3f(s, zero, c.astype(np.float32))
        v = np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(-s, zero, c.astype(np.float32))))
        return (v[0] if v.ndim > 1 and v.shape[0] == 3 else v.reshape(n, -1)[:, 0]).astype(np.float64)

    a, b = evaluate(1.0, False), evaluate(0.5, True)
    ratio = a[-1] / b[-1]  # (1 - R / 2) / (0.5 (1 - R))
    internal = (2.0 - ratio) / (1.0 - ratio)
    t = np.sqrt(np.maximum(a * np.pi * (1.0 - internal) * eta * eta / c, 0.0))
    _ROUGH_CACHE[key] = (t.astype(np.float32), float(internal))
    return _ROUGH_CACHE[key]
