"""Scene materials written once as ``principled`` and, for a renderer that does not translate
``principled`` yet, as stand-ins of the same colour and mean roughness.

Each material becomes one top-level BSDF per model, with the id ``<model>.<name>``; shapes
refer to ``$materials.<name>``, so the scene parameter ``materials`` picks the model:

- ``principled``: base colour and roughness (bitmaps where the material has them), metallic.
- ``roughplastic``: the base colour as diffuse reflectance, GGX alpha = mean roughness^2
  (Mitsuba's principled maps roughness r to alpha r^2), eta 1.5 (principled's default
  specular 0.5 is the same 4 % Fresnel at normal incidence); metals as ``roughconductor``.
- ``diffuse``: the base colour alone (what SSAO/SSDO model exactly).
"""
from __future__ import annotations

from dataclasses import dataclass

from .xml import bitmap, num, vec

MODELS = ("principled", "roughplastic", "diffuse")
#: The metal stand-in is Mitsuba's ideal conductor ('none': eta 0, k 1) tinted by the base
#: colour as its specular reflectance: a named metal's spectral eta/k would be a colour of its own.
METAL_STANDIN = "none"


@dataclass(frozen=True)
class Material:
    name: str
    base_color: str | tuple[float, float, float]  # a texture file or linear RGB
    roughness: str | float  # a texture file or a value
    mean_roughness: float  # of the texture: the stand-ins' constant
    metallic: float = 0.0
    tile: float = 1.0  # repeats of the textures over the shape's uv square

    def _colour(self, name: str) -> str:
        if isinstance(self.base_color, str):
            return bitmap(name, self.base_color, tile=self.tile)
        return f'<rgb name="{name}" value="{vec(self.base_color)}"/>'

    def principled(self) -> str:
        rough = (bitmap("roughness", self.roughness, tile=self.tile)
                 if isinstance(self.roughness, str)
                 else f'<float name="roughness" value="{num(self.roughness)}"/>')
        metal = f'<float name="metallic" value="{num(self.metallic)}"/>' if self.metallic else ""
        return (f'    <bsdf type="principled" id="principled.{self.name}">'
                f'{self._colour("base_color")}{rough}{metal}</bsdf>')

    def roughplastic(self) -> str:
        alpha = num(self.mean_roughness ** 2)
        if self.metallic:
            colour = self.base_color if isinstance(self.base_color, tuple) else (0.8, 0.8, 0.8)
            return (f'    <bsdf type="roughconductor" id="roughplastic.{self.name}">'
                    f'<string name="distribution" value="ggx"/><float name="alpha" value="{alpha}"/>'
                    f'<string name="material" value="{METAL_STANDIN}"/>'
                    f'<rgb name="specular_reflectance" value="{vec(colour)}"/></bsdf>')
        return (f'    <bsdf type="roughplastic" id="roughplastic.{self.name}">'
                f'<string name="distribution" value="ggx"/><float name="alpha" value="{alpha}"/>'
                f'{self._colour("diffuse_reflectance")}</bsdf>')

    def diffuse(self) -> str:
        return (f'    <bsdf type="diffuse" id="diffuse.{self.name}">'
                f'{self._colour("reflectance")}</bsdf>')


def library(materials) -> list[str]:
    """Every material in every model, grouped by model."""
    lines = []
    for model in MODELS:
        lines.append(f"    <!-- materials={model} -->")
        lines += [getattr(m, model)() for m in materials]
    return lines


def ref(name: str) -> str:
    return f"$materials.{name}"
