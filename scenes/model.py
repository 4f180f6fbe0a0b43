"""The neutral scene model that both renderers agree on.

``SceneData`` is built from a *loaded Mitsuba scene* (see :mod:`scenes.translate`), never from a
second parse of the XML, so the rasterizer draws exactly the triangles, camera, materials and
lights that Mitsuba path-traces. All positions and directions are in world space, float32 for
GPU upload; colours are linear RGB as the ``*_rgb`` variants see them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: The largest value a float32 holds, the float of every shader and of Mitsuba's variants: a
#: setting or parameter beyond it is inf there (a radius of 1e39 drew an all-black SSDO).
FLOAT32_MAX = float(np.finfo(np.float32).max)
#: The spacing of float32 values at 1 (2^-23).
FLOAT32_EPSILON = float(np.finfo(np.float32).eps)


@dataclass(frozen=True)
class Texture:
    """A bitmap texture: linear values (H, W, C) float32, repeat-wrapped like Mitsuba, looked up
    ``bilinear`` (Mitsuba's default) or ``nearest`` (its filter_type, probed at translation)."""

    data: np.ndarray
    to_uv: np.ndarray  # 3x3 affine transform applied to (u, v, 1) before lookup
    filter: str = "bilinear"

    def mean(self) -> np.ndarray:
        """The per-channel mean (what a pass without per-pixel values takes)."""
        return np.asarray(self.data, np.float64).reshape(-1, self.channels).mean(axis=0)

    def is_binary(self) -> bool:
        """Every texel 0 or 1 (an opacity mask that needs no blending)."""
        d = np.asarray(self.data)
        return bool(np.all((d == 0.0) | (d == 1.0)))

    @property
    def channels(self) -> int:
        return int(self.data.shape[2])


@dataclass(frozen=True)
class Material:
    """One BSDF after unwrapping ``twosided``, ``normalmap``, ``bumpmap`` and ``mask``.

    ``kind`` is the Mitsuba plugin name of the core BSDF: ``diffuse``, ``conductor``,
    ``roughconductor``, ``plastic``, ``roughplastic``, ``principled`` or ``blendbsdf``.
    ``params`` holds that plugin's parameters by their Mitsuba names (``reflectance``,
    ``alpha``, ``eta``, ``k``, ``specular_reflectance``, ``diffuse_reflectance``,
    ``nonlinear``; principled: ``base_color``, ``roughness``, ``metallic``, ``spec_tint`` and
    ``eta``, from ``specular`` as Mitsuba derives it; blendbsdf: ``weight``). A ``blendbsdf``
    has its two nested BSDFs in ``children`` (plain materials, constant parameters).
    ``bump_map``/``bump_scale`` are a ``bumpmap`` wrapper's height texture and gradient scale;
    ``opacity`` is a ``mask`` wrapper's opacity (None: no mask).
    """

    name: str
    kind: str
    params: dict
    two_sided: bool = False
    normal_map: Texture | None = None
    #: a twosided wraps the normalmap or bumpmap (rather than the other way round): it decides
    #: the side, and mirrors the directions, in the unperturbed frame
    map_in_two_sided: bool = False
    bump_map: Texture | None = None
    bump_scale: float = 1.0
    opacity: float | Texture | None = None
    children: tuple = ()

    @property
    def is_glossy(self) -> bool:
        """Has a specular or glossy lobe (the lobe SSR approximates)."""
        if self.kind == "blendbsdf":
            return any(c.is_glossy for c in self.children)
        return self.kind != "diffuse"

    @property
    def has_diffuse(self) -> bool:
        """Has a diffuse lobe (the lobe SSAO/SSDO approximate)."""
        if self.kind == "blendbsdf":
            return any(c.has_diffuse for c in self.children)
        if self.kind == "principled":
            m = self.params.get("metallic", 0.0)
            return isinstance(m, Texture) or float(m) < 1.0
        return self.kind in ("diffuse", "plastic", "roughplastic")

    def roughness_alpha(self) -> float | Texture:
        """GGX alpha as Mitsuba defines it (0 for smooth plugins; principled: its
        ``roughness``, which the G-buffer maps to alpha per pixel)."""
        if self.kind == "principled":
            return self.params["roughness"]
        return self.params.get("alpha", 0.0)


@dataclass(frozen=True)
class Mesh:
    """A world-space triangle mesh with per-vertex normals and UVs."""

    name: str
    positions: np.ndarray  # (V, 3) float32
    normals: np.ndarray  # (V, 3) float32, unit length
    uvs: np.ndarray  # (V, 2) float32
    indices: np.ndarray  # (T, 3) uint32
    material: int  # index into SceneData.materials
    emitter: int | None = None  # index into SceneData.emitters when the mesh is an area light
    source_plugin: str = "mesh"  # Mitsuba plugin the mesh came from (obj, ply, sphere, ...)

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        return self.positions.min(axis=0), self.positions.max(axis=0)


@dataclass(frozen=True)
class PointLight:
    position: np.ndarray
    intensity: np.ndarray  # radiant intensity, W/sr per RGB channel
    kind: str = "point"


@dataclass(frozen=True)
class SpotLight:
    to_world: np.ndarray  # 4x4; the light looks along +z of this frame
    intensity: np.ndarray
    cutoff_angle: float  # degrees
    beam_width: float  # degrees
    kind: str = "spot"

    @property
    def position(self) -> np.ndarray:
        return self.to_world[:3, 3].copy()

    @property
    def direction(self) -> np.ndarray:
        d = self.to_world[:3, 2]
        return d / np.linalg.norm(d)


@dataclass(frozen=True)
class DirectionalLight:
    direction: np.ndarray  # direction the light travels, unit length
    irradiance: np.ndarray
    kind: str = "directional"


@dataclass(frozen=True)
class AreaLight:
    mesh: int  # index into SceneData.meshes
    radiance: np.ndarray
    kind: str = "area"


@dataclass(frozen=True)
class ConstantEnvironment:
    radiance: np.ndarray
    kind: str = "constant"


@dataclass(frozen=True)
class EnvironmentMap:
    data: np.ndarray  # (H, W, 3) linear radiance, lat-long as Mitsuba's envmap
    to_world: np.ndarray
    scale: float
    kind: str = "envmap"


Emitter = PointLight | SpotLight | DirectionalLight | AreaLight | ConstantEnvironment | EnvironmentMap

DELTA_LIGHT_KINDS = ("point", "spot", "directional")


# Mitsuba's camera frame has +z forward and +x towards the image's left; GL's view space has -z
# forward and +x right: the two differ by a half turn about y.
_MITSUBA_TO_GL = np.diag([-1.0, 1.0, -1.0, 1.0])


@dataclass(frozen=True)
class Camera:
    """Mitsuba's ``perspective`` sensor, with the matrices a rasterizer needs."""

    to_world: np.ndarray  # 4x4 camera-to-world as Mitsuba stores it
    x_fov: float  # degrees, horizontal, whatever fov_axis the XML used
    near: float
    far: float
    width: int
    height: int

    @property
    def aspect(self) -> float:
        return self.width / self.height

    @property
    def position(self) -> np.ndarray:
        return self.to_world[:3, 3].copy()

    @property
    def forward(self) -> np.ndarray:
        d = self.to_world[:3, 2]
        return d / np.linalg.norm(d)

    def view_matrix(self) -> np.ndarray:
        """World to GL view space (right-handed, -z forward), float64."""
        return _MITSUBA_TO_GL @ np.linalg.inv(self.to_world)

    def projection_matrix(self) -> np.ndarray:
        """GL clip-space projection for [near, far], float64."""
        tan_x = math.tan(math.radians(self.x_fov) / 2.0)
        tan_y = tan_x / self.aspect
        n, f = self.near, self.far
        p = np.zeros((4, 4))
        p[0, 0] = 1.0 / tan_x
        p[1, 1] = 1.0 / tan_y
        p[2, 2] = -(f + n) / (f - n)
        p[2, 3] = -2.0 * f * n / (f - n)
        p[3, 2] = -1.0
        return p


@dataclass(frozen=True)
class SceneData:
    """Everything a rasterizer needs to draw what Mitsuba renders."""

    source: Path
    parameters: dict
    meshes: tuple[Mesh, ...]
    materials: tuple[Material, ...]
    emitters: tuple[Emitter, ...]
    camera: Camera
    max_depth: int | None = None
    content_hash: str = ""
    info: dict = field(default_factory=dict)
    #: The scene's integrator hides the emitters the camera sees (Mitsuba's ``hide_emitters``):
    #: emission and the environment behind the geometry are black in the camera's view, not in
    #: reflections.
    hide_emitters: bool = False

    @property
    def triangle_count(self) -> int:
        return sum(m.triangle_count for m in self.meshes)

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.min([m.bbox()[0] for m in self.meshes], axis=0)
        hi = np.max([m.bbox()[1] for m in self.meshes], axis=0)
        return lo, hi

    def emitters_of(self, *kinds: str) -> list:
        return [e for e in self.emitters if e.kind in kinds]

    @property
    def has_glossy(self) -> bool:
        return any(m.is_glossy for m in self.materials)

    @property
    def has_shadow_casting_lights(self) -> bool:
        return any(e.kind in DELTA_LIGHT_KINDS + ("area",) for e in self.emitters)
