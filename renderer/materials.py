"""The material table every shading pass reads: one std430 record per SceneData material.

Per-pixel values (textured diffuse reflectance, textured GGX alpha, the normal-mapped normal)
are resolved by the G-buffer pass; this table carries the constants. Layout (4 x vec4):

  eta_kind       rgb: conductor eta        w: kind (MATERIAL_KINDS)
  k_alpha        rgb: conductor k          w: constant GGX alpha (0 for smooth plugins)
  specular_flags rgb: specular_reflectance w: flags (FLAG_*)
  dielectric     x: plastic eta  y: fdr_int (Mitsuba's internal diffuse Fresnel reflectance)
                 z: 1 / eta^2    w: unused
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


def defines() -> dict:
    """The kinds and flags as GLSL #defines (the only place GLSL learns them)."""
    out = {f"KIND_{k.upper()}": v for k, v in MATERIAL_KINDS.items()}
    out.update(FLAG_TWO_SIDED=FLAG_TWO_SIDED, FLAG_NONLINEAR=FLAG_NONLINEAR,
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
    return np.stack([pack(m) for m in materials]).astype(np.float32)
