"""Generated triangle meshes: surfaces of revolution (a vase, a bowl, a lamp, a pot) and a
blob with dents. Every mesh is closed, so a one-sided BSDF never shows its black back face and
both renderers see one surface.

A profile is a list of (r, y) points running from the axis at the bottom to the axis at the
top, with an outward normal (n_r, n_y) per point; :func:`revolve` turns it about +y.
"""
from __future__ import annotations

import numpy as np


def smooth_profile(points, samples: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A Catmull-Rom curve through ``points`` (``samples`` per span), normals from its
    tangent: a profile without creases."""
    p = np.asarray(points, float)
    ext = np.concatenate([p[:1], p, p[-1:]])
    t = np.linspace(0, 1, samples, endpoint=False)[:, None]
    out, tangents = [], []
    for i in range(len(p) - 1):
        p0, p1, p2, p3 = ext[i], ext[i + 1], ext[i + 2], ext[i + 3]
        out.append(0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t ** 2
                          + (3 * p1 - p0 - 3 * p2 + p3) * t ** 3))
        tangents.append(0.5 * ((p2 - p0) + 2 * (2 * p0 - 5 * p1 + 4 * p2 - p3) * t
                               + 3 * (3 * p1 - p0 - 3 * p2 + p3) * t ** 2))
    pts = np.concatenate(out + [p[-1:]])
    tan = np.concatenate(tangents + [p[-1:] - p[-2:-1]])
    return pts, _profile_normals(tan)


def polyline_profile(points) -> tuple[np.ndarray, np.ndarray]:
    """Straight spans with a crease at every point: each span gets its own two points."""
    p = np.asarray(points, float)
    starts, ends = p[:-1], p[1:]
    normals = _profile_normals(ends - starts)
    pts = np.stack([starts, ends], 1).reshape(-1, 2)
    return pts, np.repeat(normals, 2, axis=0)


def _profile_normals(tangent: np.ndarray) -> np.ndarray:
    """The tangent turned a quarter clockwise: outward for a profile drawn bottom to top."""
    n = np.stack([tangent[:, 1], -tangent[:, 0]], 1)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def revolve(profile: np.ndarray, normals: np.ndarray, segments: int):
    """(positions, normals, faces) of the profile turned about +y; zero-area triangles (at the
    axis) are left out and every face is wound counter-clockwise seen from outside."""
    phi = 2 * np.pi * np.arange(segments) / segments
    s, c = np.sin(phi)[None, :], np.cos(phi)[None, :]
    r, y = profile[:, :1], profile[:, 1:2]
    pos = np.stack([r * s, np.broadcast_to(y, (len(profile), segments)), r * c], -1)
    nr, ny = normals[:, :1], normals[:, 1:2]
    nrm = np.stack([nr * s, np.broadcast_to(ny, pos.shape[:2]), nr * c], -1)
    rows, cols = np.meshgrid(np.arange(len(profile) - 1), np.arange(segments), indexing="ij")
    a = rows * segments + cols
    b = rows * segments + (cols + 1) % segments
    faces = np.concatenate([np.stack([a, b, b + segments], -1).reshape(-1, 3),
                            np.stack([a, b + segments, a + segments], -1).reshape(-1, 3)])
    return _orient(pos.reshape(-1, 3), nrm.reshape(-1, 3), faces)


def _orient(pos: np.ndarray, nrm: np.ndarray, faces: np.ndarray):
    tri = pos[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    faces = faces[area > 1e-10]
    cross = cross[area > 1e-10]
    flip = np.einsum("ij,ij->i", cross, nrm[faces].sum(axis=1)) < 0
    faces[flip] = faces[flip][:, ::-1]
    return pos, nrm, faces


def vase(segments: int = 48):
    """A vase 1 tall on a narrow foot, three grooves round its belly (concavities a short AO
    radius sees) and a shallow cup in its top."""
    outer = [(0.0, 0.0), (0.15, 0.0), (0.17, 0.025), (0.12, 0.08), (0.2, 0.18), (0.3, 0.33),
             (0.33, 0.48), (0.29, 0.63), (0.18, 0.78), (0.12, 0.88), (0.17, 0.98), (0.15, 1.0),
             (0.1, 0.96), (0.05, 0.9), (0.0, 0.89)]
    pts, nrm = smooth_profile(outer, samples=5)
    # Grooves: the radius dips in three bands on the belly; the normals follow the slope.
    centres, width, depth = np.array([0.3, 0.42, 0.54]), 0.025, 0.035
    y = pts[:, 1]
    body = pts[:, 0] > 0.2
    g = (np.exp(-((y[:, None] - centres) / width) ** 2) * body[:, None]).sum(1)
    dg = (-2 * (y[:, None] - centres) / width ** 2
          * np.exp(-((y[:, None] - centres) / width) ** 2) * body[:, None]).sum(1)
    pts = pts.copy()
    pts[:, 0] -= depth * g
    # The profile's normal for r = r0(y) - depth g(y) on the (near-vertical) belly.
    grooved = np.stack([np.ones_like(y), depth * dg], 1)
    grooved /= np.linalg.norm(grooved, axis=1, keepdims=True)
    w = np.clip(g * 4, 0, 1)[:, None]
    nrm = nrm * (1 - w) + grooved * w
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pts[:, 1] -= pts[:, 1].min()  # the spline overshoots the foot a little: stand on y = 0
    return revolve(pts, nrm, segments)


def bowl(segments: int = 48):
    """A thick bowl (outer wall, rounded rim, inner wall back to a floor): 0.3 across, 0.12 high."""
    pts, nrm = smooth_profile([(0.0, 0.0), (0.07, 0.0), (0.13, 0.05), (0.15, 0.12), (0.14, 0.125),
                               (0.12, 0.06), (0.06, 0.025), (0.0, 0.02)], samples=6)
    pts[:, 1] -= pts[:, 1].min()
    return revolve(pts, nrm, segments)


def floor_lamp(segments: int = 32):
    """A floor lamp 1.65 tall: a disk foot, a thin stem, a solid drum shade."""
    pts, nrm = polyline_profile([(0.0, 0.0), (0.17, 0.0), (0.17, 0.03), (0.02, 0.04),
                                 (0.015, 1.3), (0.22, 1.3), (0.15, 1.65), (0.0, 1.65)])
    return revolve(pts, nrm, segments)


def pot(segments: int = 32):
    """A flower pot 0.4 tall, tapering, with a rolled rim and soil 3 cm below it."""
    pts, nrm = polyline_profile([(0.0, 0.0), (0.13, 0.0), (0.18, 0.34), (0.2, 0.34),
                                 (0.2, 0.4), (0.17, 0.4), (0.17, 0.37), (0.0, 0.37)])
    return revolve(pts, nrm, segments)


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1 + 5 ** 0.5) / 2
    v = np.array([(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
                  (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)], float)
    f = np.array([(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9),
                  (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2),
                  (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
                  (8, 6, 7), (9, 8, 1)])
    verts = list(v / np.linalg.norm(v, axis=1, keepdims=True))
    for _ in range(subdivisions):
        midpoint: dict[tuple[int, int], int] = {}

        def mid(i: int, j: int) -> int:
            key = (min(i, j), max(i, j))
            if key not in midpoint:
                m = verts[i] + verts[j]
                verts.append(m / np.linalg.norm(m))
                midpoint[key] = len(verts) - 1
            return midpoint[key]

        f = np.array([[(a, mid(a, b), mid(c, a)), (b, mid(b, c), mid(a, b)),
                       (c, mid(c, a), mid(b, c)), (mid(a, b), mid(b, c), mid(c, a))]
                      for a, b, c in f]).reshape(-1, 3)
    return np.array(verts), f


def blob(seed: int, subdivisions: int = 4):
    """A unit-ish blob: a sphere pushed out by a few broad bumps and in by a few dents, so it
    has concave pockets; normals are the area-weighted face normals."""
    rng = np.random.default_rng(seed)
    d, faces = icosphere(subdivisions)
    centres = rng.normal(size=(8, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    amps = np.array([0.35, 0.3, 0.25, 0.25, -0.22, -0.2, -0.18, -0.15])
    widths = rng.uniform(0.35, 0.6, 8)
    dist2 = ((d[:, None, :] - centres[None]) ** 2).sum(-1)
    radius = 0.8 + (amps * np.exp(-dist2 / widths ** 2)).sum(1)
    pos = d * radius[:, None]
    pos[:, 1] -= pos[:, 1].min()  # rests on y = 0
    return pos, vertex_normals(pos, faces), faces


def vertex_normals(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    cross = np.cross(pos[faces[:, 1]] - pos[faces[:, 0]], pos[faces[:, 2]] - pos[faces[:, 0]])
    n = np.zeros_like(pos)
    for k in range(3):
        np.add.at(n, faces[:, k], cross)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
