"""Triangle meshes for Mitsuba's analytic shapes, with Mitsuba's own UV parameterisation.

Resolution is chosen so that the chordal error stays far below the G-buffer parity tolerance
(relative depth 1e-3): a sphere of 128 segments deviates from the true surface by
1 - cos(pi/128) = 3e-4 of its radius.
"""
from __future__ import annotations

import numpy as np

SPHERE_SEGMENTS = 128
SPHERE_RINGS = 64
DISK_SEGMENTS = 128
DISK_RINGS = 8


def _transform(to_world: np.ndarray, p: np.ndarray, n: np.ndarray):
    pw = p @ to_world[:3, :3].T + to_world[:3, 3]
    # Normals transform by the inverse transpose, so non-uniform scales stay correct.
    nw = n @ np.linalg.inv(to_world[:3, :3])
    nw /= np.linalg.norm(nw, axis=1, keepdims=True)
    return pw, nw


def sphere(to_world: np.ndarray, flip_normals: bool = False):
    """Unit sphere mapped by ``to_world``; uv = (phi / 2pi, theta / pi) as Mitsuba's sphere."""
    theta = np.linspace(0.0, np.pi, SPHERE_RINGS + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, SPHERE_SEGMENTS + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    local = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    local = local.reshape(-1, 3)
    uv = np.stack([ph / (2.0 * np.pi), th / np.pi], axis=-1).reshape(-1, 2)
    cols = SPHERE_SEGMENTS + 1
    r, c = np.meshgrid(np.arange(SPHERE_RINGS), np.arange(SPHERE_SEGMENTS), indexing="ij")
    a = (r * cols + c).ravel()
    b, d = a + 1, a + cols
    e = d + 1
    # Counter-clockwise seen from outside: theta grows towards -z, phi turns about +z.
    tris = np.concatenate([np.stack([a, d, e], 1), np.stack([a, e, b], 1)])
    tris = _drop_degenerate(tris, local)
    p, n = _transform(to_world, local, local.copy())
    if flip_normals:
        n = -n
        tris = tris[:, ::-1]
    return p, n, uv, tris


def disk(to_world: np.ndarray, flip_normals: bool = False):
    """Unit disk in the local z=0 plane facing +z; uv = (r, phi / 2pi) as Mitsuba's disk.
    Rings of DISK_RINGS and, at the centre, one vertex per segment at its middle angle: a fan
    around one shared centre vertex interpolated v from 0 there (r phi / 2pi in place of
    phi / 2pi), and an angular texture came out wrong (relMSE 0.05 against Mitsuba)."""
    phi = np.linspace(0.0, 2.0 * np.pi, DISK_SEGMENTS + 1)
    r = np.linspace(0.0, 1.0, DISK_RINGS + 1)[1:]
    rr, pp = np.meshgrid(r, phi, indexing="ij")  # (rings, segments + 1)
    ring = np.stack([rr * np.cos(pp), rr * np.sin(pp), np.zeros_like(rr)], -1).reshape(-1, 3)
    ring_uv = np.stack([rr, pp / (2 * np.pi)], -1).reshape(-1, 2)
    mid = 0.5 * (phi[:-1] + phi[1:])
    centre_uv = np.stack([np.zeros_like(mid), mid / (2 * np.pi)], -1)
    local = np.concatenate([np.zeros((DISK_SEGMENTS, 3)), ring])
    uv = np.concatenate([centre_uv, ring_uv])
    k = np.arange(DISK_SEGMENTS)

    def g(j, i):  # the vertex of ring j at angle i
        return DISK_SEGMENTS + j * (DISK_SEGMENTS + 1) + i

    tris = [np.stack([k, g(0, k), g(0, k + 1)], axis=1)]  # counter-clockwise seen from +z
    for j in range(DISK_RINGS - 1):
        tris.append(np.stack([g(j, k), g(j + 1, k), g(j + 1, k + 1)], axis=1))
        tris.append(np.stack([g(j, k), g(j + 1, k + 1), g(j, k + 1)], axis=1))
    tris = np.concatenate(tris)
    normal = np.tile([0.0, 0.0, 1.0], (local.shape[0], 1))
    p, n = _transform(to_world, local, normal)
    if flip_normals:
        n = -n
        tris = tris[:, ::-1]
    return p, n, uv, tris


def _drop_degenerate(tris: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Remove the zero-area triangles that collapse at the sphere's poles."""
    v0, v1, v2 = pos[tris[:, 0]], pos[tris[:, 1]], pos[tris[:, 2]]
    area = np.linalg.norm(np.cross(v1 - v0, v2 - v0), axis=1)
    return tris[area > 1e-12]


def flat_normals(positions: np.ndarray, indices: np.ndarray):
    """Un-share vertices and give each triangle its face normal (what Mitsuba does without
    vertex normals)."""
    p = positions[indices.ravel()]
    tri = p.reshape(-1, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.maximum(length, 1e-30), 0.0)
    normals = np.repeat(n, 3, axis=0)
    return p, normals, np.arange(p.shape[0]).reshape(-1, 3)
