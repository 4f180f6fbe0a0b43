"""The scene's emitters as the records the shadow and direct passes share (world space).

Delta lights map one to one. An ``area`` emitter becomes ``area_samples`` shadowed point
samples on its mesh (triangles chosen by area, uniform barycentrics, seeded so renders are
deterministic); each carries radiance * area / samples and its normal, so its contribution is
L * (A / N) * cos_light * cos_receiver / d^2 (one-sided, like Mitsuba's ``area``). Environment
emitters become ``env_lights`` directional records of their regions
(:func:`renderer.environment.light_samples`); the direct pass uses those only for the
visibility of the exact environment term, never as light of their own.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scenes.model import SceneData

from .errors import RendererError

POINT, SPOT, DIRECTIONAL, AREA_SAMPLE, ENV_SAMPLE = 0, 1, 2, 3, 4


def defines() -> dict:
    return {"LIGHT_POINT": POINT, "LIGHT_SPOT": SPOT, "LIGHT_DIRECTIONAL": DIRECTIONAL,
            "LIGHT_AREA_SAMPLE": AREA_SAMPLE, "LIGHT_ENV_SAMPLE": ENV_SAMPLE}


def kind_defines(records) -> dict:
    """``LIGHT_KINDS_PRESENT``, bit k set when a record is of kind k: the direct pass leaves out
    the code of the other kinds (as materials.kind_defines does for BSDFs: llvmpipe runs both
    sides of a branch its lanes may take). Without records, every kind."""
    bits = 0
    for r in records:
        bits |= 1 << int(r.kind)
    return {"LIGHT_KINDS_PRESENT": bits} if bits else {}


@dataclass
class LightRecord:
    kind: int
    position: np.ndarray  # world; unused for directional
    direction: np.ndarray  # spot axis / directional travel direction / area sample normal
    color: np.ndarray  # intensity (point, spot), irradiance (directional), L*A/N (area)
    cos_cutoff: float = -1.0
    cutoff: float = math.pi
    inv_transition: float = 0.0
    cos_beam: float = -1.0
    exclude_mesh: int = -1  # the emitter's own mesh does not shadow its samples
    spread: float = math.pi  # half-angle the light can reach (spot cutoff), for shadow tiles;
    # an environment region's angular radius (how soft its shadow is)


def area_samples(scene: SceneData, mesh_index: int, count: int, seed: int):
    mesh = scene.meshes[mesh_index]
    p = mesh.positions.astype(np.float64)
    tri = mesh.indices.astype(np.int64)
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    cr = np.cross(b - a, c - a)
    areas = 0.5 * np.linalg.norm(cr, axis=1)
    total = float(areas.sum())
    if total <= 0:
        raise RendererError(f"area emitter mesh {mesh.name!r} has zero area")
    rng = np.random.default_rng([seed, mesh_index])
    # Stratified in the cumulative area so the samples spread over the whole emitter.
    u = (np.arange(count) + rng.random(count)) / count
    cdf = np.cumsum(areas) / total
    t = np.minimum(np.searchsorted(cdf, u, side="right"), len(areas) - 1)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    pos = (1 - s)[:, None] * a[t] + (s * (1 - r2))[:, None] * b[t] + (s * r2)[:, None] * c[t]
    n = mesh.normals.astype(np.float64)
    nrm = ((1 - s)[:, None] * n[tri[t, 0]] + (s * (1 - r2))[:, None] * n[tri[t, 1]]
           + (s * r2)[:, None] * n[tri[t, 2]])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
    return pos, nrm, total


def environment_records(samples) -> list[LightRecord]:
    """One ENV_SAMPLE record per region of :class:`renderer.environment.LightSamples`: a
    directional light travelling away from the region (``direction`` = -towards it)."""
    return [LightRecord(ENV_SAMPLE, np.zeros(3), -np.asarray(d, float), np.asarray(e, float),
                        spread=float(a))
            for d, e, a in zip(samples.directions, samples.irradiance, samples.spread)]


def build(scene: SceneData, area_sample_count: int = 16, seed: int = 0,
          env_samples=None) -> list[LightRecord]:
    """The scene's light records; ``env_samples`` (LightSamples or None) appends the
    environment's shadow-casting regions."""
    out = []
    for e in scene.emitters:
        if e.kind == "point":
            out.append(LightRecord(POINT, np.asarray(e.position, float), np.zeros(3),
                                   np.asarray(e.intensity, float)))
        elif e.kind == "spot":
            cutoff = math.radians(e.cutoff_angle)
            beam = min(math.radians(e.beam_width), cutoff)
            inv = 1.0 / (cutoff - beam) if cutoff > beam else 0.0
            out.append(LightRecord(SPOT, e.position, e.direction, np.asarray(e.intensity, float),
                                   cos_cutoff=math.cos(cutoff), cutoff=cutoff, inv_transition=inv,
                                   cos_beam=math.cos(beam), spread=cutoff))
        elif e.kind == "directional":
            d = np.asarray(e.direction, float)
            out.append(LightRecord(DIRECTIONAL, np.zeros(3), d / np.linalg.norm(d),
                                   np.asarray(e.irradiance, float)))
        elif e.kind == "area":
            pos, nrm, total = area_samples(scene, e.mesh, area_sample_count, seed)
            color = np.asarray(e.radiance, float) * total / area_sample_count
            for i in range(area_sample_count):
                out.append(LightRecord(AREA_SAMPLE, pos[i], nrm[i], color, exclude_mesh=e.mesh,
                                       spread=math.pi / 2))
    if env_samples is not None:
        out += environment_records(env_samples)
    return out
