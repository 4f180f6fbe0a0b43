"""The material table every shading pass reads: one std430 record per SceneData material,
then one per nested BSDF of each ``blendbsdf`` (:func:`rows`).

Per-pixel values (textured diffuse reflectance or base colour, textured GGX alpha or principled
roughness, textured metallic or blend weight, the normal-mapped or bump-mapped normal) are
resolved by the G-buffer pass; this table carries the constants (a texture's mean where a
parameter is textured: what a pass without the G-buffer's per-pixel values takes). Layout
(RECORD_VEC4 = 6 x vec4):

  eta_kind       rgb: conductor eta        w: kind (MATERIAL_KINDS)
  k_alpha        rgb: conductor k          w: constant GGX alpha (0 for smooth plugins;
                                              principled: max(PRINCIPLED_MIN_ALPHA, roughness^2))
  specular_flags rgb: specular_reflectance w: flags (FLAG_*)
  dielectric     x: plastic/principled eta  y: fdr_int (Mitsuba's internal diffuse Fresnel
                 reflectance)  z: 1 / eta^2  w: roughplastic's internal reflectance
  colour         rgb: constant diffuse reflectance / principled base_color
                 w: principled roughness | blendbsdf weight
  extra          x: principled metallic  y: principled spec_tint
                 z, w: blendbsdf's nested BSDFs (rows of this table)

The G-buffer's ``material.w`` holds the per-pixel principled metallic or blend weight; its
``material.x`` the principled alpha, with roughness below sqrt(PRINCIPLED_MIN_ALPHA) (where
the alpha is clamped) encoded in [MIN/2, MIN) (bsdf.glsl's ``principled_encode`` and
``principled_roughness``).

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
from scenes.params import LUMINANCE  # Mitsuba's luminance (principled's spec_tint)

MATERIAL_KINDS = {"diffuse": 0, "conductor": 1, "roughconductor": 2, "plastic": 3,
                  "roughplastic": 4, "principled": 5, "blendbsdf": 6}
FLAG_TWO_SIDED = 1
FLAG_NONLINEAR = 2
FLAG_ALPHA_TEXTURE = 4
FLAG_DIFFUSE_TEXTURE = 8
FLAG_NORMAL_MAP = 16
FLAG_EXTRA_TEXTURE = 32   # principled metallic / blendbsdf weight from a bitmap
FLAG_BUMP_MAP = 64
FLAG_MASK = 128           # alpha-tested: discarded where opacity < MASK_THRESHOLD
FLAG_OPACITY_TEXTURE = 256
FLAG_NEAREST_BASE = 512   # texture slot i (TEXTURE_SLOTS) looked up nearest: this << i
TEXTURE_SLOTS = ("diffuse", "alpha", "normal", "extra", "opacity", "bump")
FLAG_MAP_IN_TWO_SIDED = FLAG_NEAREST_BASE << len(TEXTURE_SLOTS)  # Material.map_in_two_sided
RECORD_VEC4 = 6
#: principled.cpp's calc_dist_params: alpha = max(0.001, roughness^2).
PRINCIPLED_MIN_ALPHA = 0.001
#: Mitsuba's MicrofacetDistribution raises alpha to this (roughconductor, roughplastic, a
#: texture's values too): at 1e-5 the renderer's lobe had been 96x Mitsuba's at the mirror.
MICROFACET_MIN_ALPHA = 1e-4
#: principled's diffuse albedo table (bsdf.glsl's diffuse_albedo): roughness x cos(theta_i).
PRINCIPLED_ALBEDO_ROUGHNESS, PRINCIPLED_ALBEDO_COS = 17, 33
#: mask: the G-buffer keeps a pixel where the opacity is at least this.
MASK_THRESHOLD = 0.5
MATERIAL_BINDING = 0  # SSBO binding point of the table in every shading pass
ROUGH_TABLE_BINDING = 3  # SSBO of roughplastic transmittance tables (passes that evaluate BSDFs)
ROUGH_TABLE_RES = 64


def defines() -> dict:
    """The kinds and flags as GLSL #defines (the only place GLSL learns them)."""
    out = {f"KIND_{k.upper()}": v for k, v in MATERIAL_KINDS.items()}
    out.update(ROUGH_TABLE_RES=ROUGH_TABLE_RES,
               FLAG_TWO_SIDED=FLAG_TWO_SIDED, FLAG_NONLINEAR=FLAG_NONLINEAR,
               FLAG_ALPHA_TEXTURE=FLAG_ALPHA_TEXTURE, FLAG_DIFFUSE_TEXTURE=FLAG_DIFFUSE_TEXTURE,
               FLAG_NORMAL_MAP=FLAG_NORMAL_MAP, FLAG_EXTRA_TEXTURE=FLAG_EXTRA_TEXTURE,
               FLAG_BUMP_MAP=FLAG_BUMP_MAP, FLAG_MASK=FLAG_MASK,
               FLAG_OPACITY_TEXTURE=FLAG_OPACITY_TEXTURE, FLAG_NEAREST_BASE=FLAG_NEAREST_BASE,
               FLAG_MAP_IN_TWO_SIDED=FLAG_MAP_IN_TWO_SIDED,
               MATERIAL_BINDING=MATERIAL_BINDING,
               PRINCIPLED_MIN_ALPHA=float(PRINCIPLED_MIN_ALPHA),
               MICROFACET_MIN_ALPHA=float(MICROFACET_MIN_ALPHA),
               MASK_THRESHOLD=float(MASK_THRESHOLD),
               MI_LUMINANCE=f"vec3({LUMINANCE[0]}, {LUMINANCE[1]}, {LUMINANCE[2]})")
    out.update({f"SLOT_{n.upper()}": i for i, n in enumerate(TEXTURE_SLOTS)})
    table = principled_diffuse_albedo()
    out.update(PRINCIPLED_ALBEDO_ROUGHNESS=PRINCIPLED_ALBEDO_ROUGHNESS,
               PRINCIPLED_ALBEDO_COS=PRINCIPLED_ALBEDO_COS,
               PRINCIPLED_ALBEDO_TABLE="float[](" + ", ".join(f"{v:.7g}" for v in table.ravel())
               + ")")
    return out


_ALBEDO_CACHE: list = []


def principled_diffuse_albedo() -> np.ndarray:
    """(PRINCIPLED_ALBEDO_ROUGHNESS, PRINCIPLED_ALBEDO_COS) float64: principled.cpp's diffuse
    lobe (f_diff + f_retro) / pi integrated against cos(theta_o) over the hemisphere, per
    roughness i / (R - 1) and cos(theta_i) j / (C - 1) (times (1 - metallic) base_color it is
    the lobe's reflectance under uniform light). Gauss-Legendre in cos(theta_o) (64 nodes),
    the azimuth in closed form: f is quadratic in cos(wi, wo) (through cos_d^2), whose mean
    over the azimuth is mu_i mu_o, and its square's (mu_i mu_o)^2 + (1 - mu_i^2)(1 - mu_o^2)/2
    (a 128-point azimuth sum gave the same table to 1e-15, in 1.5 s per process)."""
    if _ALBEDO_CACHE:
        return _ALBEDO_CACHE[0]
    x, w = np.polynomial.legendre.leggauss(64)
    mu_o, w_mu = 0.5 * (x + 1.0), 0.5 * w
    r = np.linspace(0.0, 1.0, PRINCIPLED_ALBEDO_ROUGHNESS)[:, None, None]
    mu_i = np.maximum(np.linspace(0.0, 1.0, PRINCIPLED_ALBEDO_COS), 1e-4)[None, :, None]
    mo = mu_o[None, None, :]

    def schlick(c):
        return np.clip(1.0 - c, 0.0, 1.0) ** 5

    fi, fo = schlick(mu_i), schlick(mo)
    mean_cos = mu_i * mo
    mean_cos2 = mean_cos ** 2 + 0.5 * (1 - mu_i ** 2) * (1 - mo ** 2)
    # rr = 2 r cos_d^2 = r (1 + cos(wi, wo)); f = base + rr (fo + fi - fo fi) + rr^2 fo fi
    mean_rr = r * (1.0 + mean_cos)
    mean_rr2 = r ** 2 * (1.0 + 2.0 * mean_cos + mean_cos2)
    mean_f = (1 - 0.5 * fi) * (1 - 0.5 * fo) + mean_rr * (fo + fi - fo * fi) + mean_rr2 * fo * fi
    value = (mean_f * mo / np.pi * w_mu[None, None, :]).sum(axis=2) * (2 * np.pi)
    _ALBEDO_CACHE.append(value)
    return value


def _rgb(value) -> tuple[float, float, float]:
    if isinstance(value, Texture):
        return (0.0, 0.0, 0.0)
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    return tuple(float(v) for v in value)


def scalar(value) -> float:
    """A float parameter; handed over as an RGB triple (a constant of a ``texture``-kind
    parameter), its first channel. Scalar textures (alpha, roughness) arrive as floats."""
    if isinstance(value, (tuple, list, np.ndarray)):
        return float(np.ravel(value)[0])
    return float(value)


def constant_rgb(value) -> tuple[float, float, float]:
    """An RGB parameter's constant, a texture's per-channel mean (grey for one channel)."""
    if isinstance(value, Texture):
        m = value.mean()
        return tuple(float(m[i if m.size == 3 else 0]) for i in range(3))
    return _rgb(value)


def constant(value) -> float:
    """A scalar parameter's constant, a texture's mean."""
    return float(value.mean()[0]) if isinstance(value, Texture) else scalar(value)


def principled_alpha(roughness: float) -> float:
    """principled.cpp's GGX alpha of a roughness."""
    return max(PRINCIPLED_MIN_ALPHA, roughness * roughness)


def diffuse_colour(material: Material) -> tuple[float, float, float]:
    """The constant (or mean) diffuse reflectance Mitsuba's ``eval_diffuse_reflectance``
    gives (aov ``albedo``): reflectance, diffuse_reflectance, base_color; 0 for conductors."""
    p = material.params
    if material.kind == "blendbsdf":
        w = constant(p["weight"])
        a, b = (np.array(diffuse_colour(c)) for c in material.children)
        return tuple(float(x) for x in (1.0 - w) * a + w * b)
    value = p.get("reflectance", p.get("diffuse_reflectance", p.get("base_color", 0.0)))
    return constant_rgb(value)


def rows(materials) -> list[tuple[Material, tuple[int, int] | None]]:
    """The table's rows: every material, then the nested BSDFs of each blend, each with the
    rows of its own nested BSDFs (None for other kinds)."""
    out = [(m, None) for m in materials]
    for i, m in enumerate(materials):
        if m.kind == "blendbsdf":
            out[i] = (m, (len(out), len(out) + 1))
            out.extend((c, None) for c in m.children)
    return out


def kinds_present(materials) -> int:
    """Bit k set when a row of the table (a blend's nested BSDFs included) is of kind k."""
    bits = 0
    for m, _ in rows(materials):
        bits |= 1 << MATERIAL_KINDS[m.kind]
    return bits


def kind_defines(materials) -> dict:
    """``MATERIAL_KINDS_PRESENT`` for a pass built for one scene's table: bsdf.glsl leaves out
    the code of the kinds the table lacks. llvmpipe runs each branch that any of a SIMD
    group's lanes takes, and the table is read per pixel, so every pixel of a diffuse scene
    paid for principled's and roughplastic's branches. A pass built without it (or for a
    table with no rows) keeps every kind."""
    bits = kinds_present(materials)
    return {"MATERIAL_KINDS_PRESENT": bits} if bits else {}


def texture_of(material: Material, slot: str):
    """The bitmap the G-buffer reads in ``slot`` (TEXTURE_SLOTS), or None."""
    p = material.params
    value = {"diffuse": p.get("reflectance", p.get("diffuse_reflectance", p.get("base_color"))),
             "alpha": p.get("roughness", p.get("alpha")),
             "normal": material.normal_map,
             "extra": p.get("metallic", p.get("weight")),
             "opacity": material.opacity,
             "bump": material.bump_map}[slot]
    return value if isinstance(value, Texture) else None


def fresnel_diffuse_reflectance(eta: float) -> float:
    """Mitsuba's fit of the hemispherical Fresnel reflectance (Egan-Hilgeman / d'Eon-Irving)."""
    if eta < 1.0:
        return 0.0636 / eta + eta * (eta * -1.4399 + 0.7099) + 0.6681
    # d'Eon-Irving's polynomial is in 1/eta (it was in eta: -0.62 at eta 1.5, a plastic whose
    # int_ior is below its ext_ior came out 2-4 % dark)
    c = (0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881)
    return sum(ci * (1.0 / eta) ** i for i, ci in enumerate(c))


def pack(material: Material, children: tuple[int, int] | None = None) -> np.ndarray:
    p = material.params
    kind = MATERIAL_KINDS[material.kind]
    flags = 0
    if material.two_sided:
        flags |= FLAG_TWO_SIDED
        if material.map_in_two_sided:
            flags |= FLAG_MAP_IN_TWO_SIDED
    if p.get("nonlinear"):
        flags |= FLAG_NONLINEAR
    for slot, flag in (("alpha", FLAG_ALPHA_TEXTURE), ("diffuse", FLAG_DIFFUSE_TEXTURE),
                       ("normal", FLAG_NORMAL_MAP), ("extra", FLAG_EXTRA_TEXTURE),
                       ("bump", FLAG_BUMP_MAP), ("opacity", FLAG_OPACITY_TEXTURE)):
        tex = texture_of(material, slot)
        if tex is not None:
            flags |= flag
            if tex.filter == "nearest":
                flags |= FLAG_NEAREST_BASE << TEXTURE_SLOTS.index(slot)
    if material.opacity is not None:
        flags |= FLAG_MASK
    if material.kind == "principled":
        roughness = constant(p["roughness"])
        alpha = principled_alpha(roughness)
    else:
        alpha = p.get("alpha", 0.0)
        alpha = 0.0 if isinstance(alpha, Texture) else scalar(alpha)
        if material.kind in ("roughconductor", "roughplastic"):
            alpha = max(alpha, MICROFACET_MIN_ALPHA)
    eta_d = (scalar(p.get("eta", 1.5)) if material.kind in ("plastic", "roughplastic",
                                                             "principled") else 1.0)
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
    rec[4, :3] = diffuse_colour(material)
    if material.kind == "principled":
        rec[4, 3] = constant(p["roughness"])
        rec[5, 0] = constant(p["metallic"])
        rec[5, 1] = scalar(p.get("spec_tint", 0.0))
    elif material.kind == "blendbsdf":
        rec[4, 3] = constant(p["weight"])
        rec[5, 2:4] = children
    return rec


def table(materials) -> np.ndarray:
    """All records (:func:`rows`), (N, RECORD_VEC4, 4) float32, ready for
    ``ctx.buffer(table.tobytes())``."""
    flat = rows(materials)
    recs = np.stack([pack(m, c) for m, c in flat]).astype(np.float32)
    for i, (m, _) in enumerate(flat):
        if m.kind == "roughplastic":
            recs[i, 3, 3] = _rough_quantities(scalar(m.params.get("alpha", 0.1)),
                                              scalar(m.params.get("eta", 1.5)))[1]
    return recs


def rough_tables(materials) -> np.ndarray:
    """(N, ROUGH_TABLE_RES) float32, one row per table row (:func:`rows`): roughplastic
    external transmittance t(cos) at cos = i / (ROUGH_TABLE_RES - 1); zeros for other
    materials."""
    flat = [m for m, _ in rows(materials)]
    out = np.zeros((max(len(flat), 1), ROUGH_TABLE_RES), np.float32)
    for i, m in enumerate(flat):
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
    # The ratio is (1 - R / 2) / (0.5 (1 - R)) at every cosine where light gets through: read
    # where most does. Normal incidence had been the one place read, and a rough interface that
    # reflects it all there (alpha 1, eta 0.01) made 0 / 0 of R and of the whole table.
    j = int(np.argmax(b))
    if not b[j] > 0.0:  # no cosine transmits: the diffuse lobe adds nothing, R is moot
        _ROUGH_CACHE[key] = (np.zeros(c.size, np.float32), 0.0)
        return _ROUGH_CACHE[key]
    ratio = a[j] / b[j]
    internal = (2.0 - ratio) / (1.0 - ratio)
    t = np.sqrt(np.maximum(a * np.pi * (1.0 - internal) * eta * eta / c, 0.0))
    _ROUGH_CACHE[key] = (t.astype(np.float32), float(internal))
    return _ROUGH_CACHE[key]
