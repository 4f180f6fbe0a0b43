"""The library of built-in scenes: one Mitsuba XML file each, plus what the suite needs to know.

``methods`` lists the screen-space methods the scene is built to exercise (``direct`` is the
parity check every lit scene carries); ``method_params`` are the method settings the scene's
references are rendered for (e.g. the AO radius r, which the ``ao`` ground truth shares).
``series`` names a Mitsuba ``<default>`` parameter and the values a sweep over it visits.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

BUILTIN_DIR = Path(__file__).parent / "builtin"

#: The AO / SSDO radius r (world units) of a scene that declares none. The renderer's radius
#: methods and the ground truth's near/far split both take it from :func:`method_radius`.
DEFAULT_RADIUS = 0.5
#: The Mitsuba sampler every built-in scene's sensor declares. Correlated multi-jittered
#: samples (stratified in each 2D dimension pair, scrambled anew for each pass's seed) keep the
#: passes independent and each pixel's mean unbiased, so the references' variance estimate
#: stays honest, at 1.5-65x less variance than ``independent`` at equal samples and time on the
#: indirect1 references ``python -m reports.sampler_gain`` measures
#: (tests/groundtruth/test_library_sampler.py checks the honesty).
LIBRARY_SAMPLER = "multijitter"


@dataclass(frozen=True)
class SceneInfo:
    name: str
    description: str
    tags: tuple[str, ...]
    methods: tuple[str, ...]
    metrics: tuple[str, ...] = ("rmse", "relmse", "flip_hdr", "ssim", "mean_bias")
    # The film `make report` and every comparison use unless told otherwise: 128x128 keeps a
    # cold report within minutes on two cores (HDR-FLIP and indirect1 dominate) while every
    # phenomenon stays many pixels wide.
    resolution: tuple[int, int] = (128, 128)
    series: dict[str, tuple[float, ...]] = field(default_factory=dict)
    method_params: dict[str, float] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return BUILTIN_DIR / f"{self.name}.xml"

    def to_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "tags": list(self.tags),
                "methods": list(self.methods), "metrics": list(self.metrics),
                "resolution": list(self.resolution),
                "series": {k: list(v) for k, v in self.series.items()},
                "method_params": dict(self.method_params), "path": str(self.path)}


# GTAO beside SSAO (the same `ao` reference), ray-traced SSGI beside SSDO (the same indirect1).
_DIFFUSE_GI = ("direct", "ssao", "gtao", "ssdo", "ssgi")
_SSR = ("direct", "ssr-linear", "ssr-hiz")

SCENES: tuple[SceneInfo, ...] = (
    SceneInfo("cornell", "Cornell box, one point light: colour bleeding, SSAO against SSDO",
              ("color-bleeding", "diffuse", "point-light"), _DIFFUSE_GI,
              method_params={"radius": 0.5}),
    SceneInfo("corner-bleed", "Blue and yellow walls meeting at a corner (the lecture's example)",
              ("color-bleeding", "diffuse", "directional-light"), _DIFFUSE_GI,
              method_params={"radius": 0.5}),
    SceneInfo("far-wall", "A box and a green wall at distance d: where short-range GI ends",
              ("short-range", "far-field", "diffuse"), _DIFFUSE_GI,
              series={"d": (0.1, 0.25, 0.5, 1.0, 2.0)}, method_params={"radius": 0.5}),
    SceneInfo("hidden-panel", "A lit red panel turned from facing the camera to facing away",
              ("hidden-source", "diffuse", "spot-light"), ("direct", "ssdo"),
              series={"angle": (0.0, 45.0, 90.0, 135.0, 180.0)}, method_params={"radius": 1.0}),
    SceneInfo("mirror-floor", "Mirror floor: an object cut by the frame, one hovering above it",
              ("offscreen", "hidden", "mirror"), _SSR),
    SceneInfo("glossy-ramp", "Roughness ramp across a metal floor, pillars, tall bright strips",
              ("glossy", "contact-hardening", "elongation"), _SSR),
    SceneInfo("normal-mapped", "A near-smooth metal floor with a bump normal map",
              ("normal-map", "glossy"), _SSR),
    SceneInfo("rough-plastic", "Rough plastic floor and box: one bounce through both lobes, "
              "a red bleed (diffuse) and a blurred red reflection (glossy)",
              ("rough-plastic", "glossy", "color-bleeding", "spot-light"),
              ("direct", "ssdo", "ssr-linear", "ssr-hiz"), method_params={"radius": 1.0}),
    SceneInfo("offscreen-pan", "The camera tilts until a reflected sphere leaves the frame",
              ("offscreen", "mirror"), ("ssr-linear", "ssr-hiz"),
              series={"pan": (0.0, 10.0, 20.0, 30.0, 40.0)}),
    SceneInfo("thin-poles", "Thin poles in front of a mirror wall: thickness failures",
              ("thickness", "mirror"), _SSR, series={"pole_width": (0.01, 0.03, 0.1)}),
    SceneInfo("grazing", "A large glossy floor at a grazing angle, near/far 1e-3 to 1e3",
              ("grazing", "glossy", "depth-range"), _SSR,
              series={"camera_height": (0.05, 0.25, 1.0)}),
    SceneInfo("furnace", "White furnace: convex diffuse sphere under a uniform environment",
              ("analytic", "environment"),
              ("direct", "ssao", "gtao", "ssdo", "ssdo-do", "ssao-ibl"), resolution=(128, 128),
              method_params={"radius": 0.5}),
    # Two planes are an exact depth shell (no ray passes behind a surface): SSDO's algorithm
    # term must converge to the noise floor here (tests/reports/test_convergence.py).
    SceneInfo("ao-corner", "Two perpendicular planes: ambient occlusion with a closed form, "
              "and a one-bounce corner SSDO converges on",
              ("analytic", "ao"), ("direct", "ssao", "gtao", "ssdo", "ssgi"),
              method_params={"radius": 0.5}),
    # Hard cases (tests/robustness): small films so the report stays fast.
    SceneInfo("hard-near-mirror", "A mirror sphere next to the eye: reflection rays cross the "
              "near plane", ("hard-case", "near-plane", "mirror"), _SSR, resolution=(64, 64)),
    SceneInfo("hard-depth-range", "Near/far clip 1e-4 to 1e4, surfaces from 0.02 to 5000 away",
              ("hard-case", "depth-range"), _DIFFUSE_GI + ("ssr-linear", "ssr-hiz"),
              resolution=(64, 64), method_params={"radius": 0.5}),
    SceneInfo("hard-roughness", "GGX roughness exactly 0 and exactly 1 side by side",
              ("hard-case", "glossy", "roughness-limits"), _SSR, resolution=(64, 64),
              series={"alpha": (0.0, 0.5, 1.0)}),
    SceneInfo("hard-albedo", "Albedo exactly 0 and 1; a spot light 1e4 times the other light",
              # No ssgi: at 4 rays its own noise on a 1e4:1 light gives relMSE 42 (speckles where
              # the reference is ~0), above any bound that would fail a black output, so no
              # bound could tell a shifted output from it (measured, `ssgi check --propose`).
              ("hard-case", "albedo-limits", "dynamic-range"),
              ("direct", "ssao", "gtao", "ssdo"), resolution=(64, 64),
              method_params={"radius": 0.5}),
    SceneInfo("hard-degenerate", "A mesh with degenerate and zero-area triangles on a glossy "
              "floor", ("hard-case", "degenerate-mesh"), _SSR, resolution=(64, 64)),
    # Real scenes (scenes/generate: XML, sky map, meshes, textures all generated by code).
    # r = 0.25 on env-sky: the vase is 1 tall and 0.66 across, its grooves 3.5 cm deep and the
    # blob's pockets ~0.1; a quarter of a metre holds those and the contact with the ground
    # while the open ground (nothing within r) stays unoccluded.
    SceneInfo("env-sky", "A grooved vase and a dented blob on the ground under an HDR sky "
              "with a 3-degree sun (4:1 sun to sky)",
              ("environment", "real-scene", "envmap", "ao"),
              ("direct", "ssao", "gtao", "ssdo", "ssgi", "ssdo-do", "ssao-ibl", "gtao-ibl"),
              method_params={"radius": 0.25}),
    # r = 0.5 on env-interior (metres): a book compartment is 0.35 high and 0.3 deep, a chair
    # seat 0.45 up, the sofa's cushions 0.3 apart; half a metre reaches the walls of each while
    # leaving the open floor and the far walls (2-6 m away) to the far field, as in a game's AO.
    SceneInfo("env-interior", "A living room lit only through its windows by an HDR sky: "
              "425 shapes (books, shelves, table, chairs, sofa, lamps), textured materials",
              ("environment", "real-scene", "envmap", "interior", "textured"),
              # The environment methods. Not SSDO's bounce: within r = 0.5 it finds 6 % of the
              # room's one-bounce light (mean bias -0.94), so a black output is as close to the
              # truth as it is and no bound could fail one; env-sky shows the bounce.
              ("direct", "ssdo-do", "ssao-ibl", "gtao-ibl"), resolution=(192, 108),
              method_params={"radius": 0.5}),
)

_BY_NAME = {s.name: s for s in SCENES}


def method_radius(info: "SceneInfo | dict | None", scene=None) -> float:
    """The scene's radius r: its declared ``method_params['radius']``; for a scene outside the
    library (``info`` None) whose geometry is given (``scene``, a SceneData), a share of its
    size (:func:`scaled_radius`); else DEFAULT_RADIUS. ``info`` is a :class:`SceneInfo`, its
    ``to_dict()`` (``SceneData.info``) or None."""
    params = info.get("method_params", {}) if isinstance(info, dict) else (
        info.method_params if info is not None else {})
    if "radius" in params:
        return float(params["radius"])
    if info is None and scene is not None and scene.meshes:
        return scaled_radius(scene)
    return DEFAULT_RADIUS


#: A user's scene gets r = this share of its bounding-sphere radius: a fixed 0.5 means nothing
#: in a scene 100 units wide. The library's own choices, r over the bounding radius: median
#: 0.09, middle half 0.07 to 0.16 (ground planes and far walls make the extremes, 0.002 on
#: grazing's 100-unit floor); a tenth sits in that middle.
RADIUS_FRACTION = 0.1


def bounding_radius(scene) -> float:
    lo, hi = scene.bbox()
    return 0.5 * float(np.linalg.norm(np.asarray(hi, float) - np.asarray(lo, float)))


def scaled_radius(scene) -> float:
    """RADIUS_FRACTION x the bounding-sphere radius, to 3 significant digits (so the printed
    value is the value used, and the references' cache keys stay stable)."""
    r = RADIUS_FRACTION * bounding_radius(scene)
    return float(f"{r:.3g}") if r > 0 else DEFAULT_RADIUS


#: Other settings in scene units, for a scene outside the library: share of its bounding-sphere
#: radius. The library's defaults (SSR/SSGI thickness 0.05, max_distance 100) suit its scenes
#: of bounding radius 1 to 10: 0.05 is 3 % of cornell's 1.7, and 100 reaches across any of them.
SCENE_UNIT_FRACTIONS = {"thickness": 0.03, "max_distance": 20.0}


def scene_unit_defaults(info, scene=None) -> dict:
    """Defaults of the settings in scene units (:data:`SCENE_UNIT_FRACTIONS`) for a scene
    outside the library (``info`` None) from its size, to 3 significant digits; {} for the
    library's scenes, which keep the passes' own defaults."""
    if info is not None or scene is None or not scene.meshes:
        return {}
    r = bounding_radius(scene)
    return {k: float(f"{f * r:.3g}") for k, f in SCENE_UNIT_FRACTIONS.items() if r > 0}


def radius_origin(info, scene=None) -> str:
    """Where :func:`method_radius` took r from, in words."""
    params = info.get("method_params", {}) if isinstance(info, dict) else (
        info.method_params if info is not None else {})
    if "radius" in params:
        return "the scene library's"
    if info is None and scene is not None and scene.meshes:
        return (f"{RADIUS_FRACTION:g} x the scene's bounding-sphere radius "
                f"{bounding_radius(scene):.3g}")
    return "the default"


def names() -> list[str]:
    return [s.name for s in SCENES]


def get(name: str) -> SceneInfo | None:
    return _BY_NAME.get(name)
