"""The textures passes hand to each other, and what every channel means.

All are RGBA32F of the render size, linear, in GL *view space* (camera at the origin looking
down -z, +x right, +y up; the Mitsuba camera frame turned half a turn about y). Row 0 of every
texture is the image's bottom row (GL convention); `Frame.read` flips to top-first numpy.

  position  xyz: view-space position           w: linear depth (-z_view, > 0); background:
                                                  xyz = 0, w = BACKGROUND_DEPTH_SCALE * far
  normal    xyz: view-space unit shading normal (normal map applied, turned towards the
                 viewer for two-sided materials)  w: coverage (1 geometry, 0 background)
  albedo    rgb: diffuse reflectance (textures evaluated; 0 for conductors)
            w: material index into the material table (renderer/materials.py); -1 background
  material  x: GGX alpha at this pixel (textures evaluated; 0 for smooth plugins)
            y: lobes (LOBE_DIFFUSE | LOBE_GLOSSY bits)  z: 1 if the surface is seen from its
            back side, 0 otherwise   w: principled metallic, or blendbsdf weight (textures evaluated)
  emission  rgb: emitted radiance towards the camera (area lights)
            w: the triangle's own (facet) normal, view space, facing the shading normal, as an
               octahedral code (FACET_NORMAL_LEVELS; common/octahedral.glsl); 0 background
  direct    rgb: direct + emitted radiance towards the camera, what Mitsuba's `direct`
            component computes                    w: 1
  direct_diffuse  rgb: the view-independent diffuse part of `direct` (rho / pi * E): what a
            pixel sends to its neighbours in SSDO and SSR
  environment     rgb: the environment's term inside `direct` (shadowed by the environment
            lights, renderer/direct; 0 without an environment emitter); methods that estimate
            its visibility (SSAO, SSDO) replace it in the composite
  environment_open  rgb: the same term unshadowed (what AO scales: image-based light)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

GBUFFER_TEXTURES = ("position", "normal", "albedo", "material", "emission")
LIGHTING_TEXTURES = ("direct", "direct_diffuse", "environment", "environment_open")
LOBE_DIFFUSE = 1
LOBE_GLOSSY = 2
# Background depth: beyond the far plane so no sample ever treats it as an occluder, but finite
# so no pass ever does arithmetic on Inf.
BACKGROUND_DEPTH_SCALE = 2.0


#: The facet normal in ``emission.w``: octahedral coordinates quantised to this many levels per
#: axis, packed as u * levels + v, an integer a float32 holds exactly (12 bits each: 0.05 degree
#: steps), so the channel is an ordinary finite number.
FACET_NORMAL_LEVELS = 4096


def defines() -> dict:
    return {"LOBE_DIFFUSE": LOBE_DIFFUSE, "LOBE_GLOSSY": LOBE_GLOSSY,
            "BACKGROUND_DEPTH_SCALE": float(BACKGROUND_DEPTH_SCALE),
            "FACET_NORMAL_LEVELS": float(FACET_NORMAL_LEVELS)}


@dataclass
class Frame:
    """The GL textures of one rendered frame, by name, plus what produced them."""

    width: int
    height: int
    textures: dict = field(default_factory=dict)  # name -> moderngl.Texture

    def read(self, name: str) -> np.ndarray:
        """(H, W, 4) float32, top row first."""
        tex = self.textures[name]
        data = np.frombuffer(tex.read(), dtype=np.float32)
        return data.reshape(self.height, self.width, tex.components)[::-1].copy()
