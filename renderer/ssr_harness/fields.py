"""Deterministic random depth buffers and screen-space rays for equivalence and cost tests.

Fields and rays are defined in normalised image coordinates, so the same seed gives the same
geometric problem at every resolution (what the 512 -> 1024 cost-growth comparison needs).
"""
from __future__ import annotations

import numpy as np

NEAR_DEPTH, FAR_DEPTH = 1.0, 20.0


def smooth_field(width: int, height: int, seed: int) -> np.ndarray:
    """A smooth random height field of linear depth in about [2, 12] (sum of sinusoids)."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    u, v = (x + 0.5) / width, (y + 0.5) / height
    z = np.full((height, width), 7.0)
    for _ in range(6):
        fx, fy = rng.uniform(-6, 6, 2)
        z += rng.uniform(0.3, 1.0) * np.sin(2 * np.pi * (fx * u + fy * v) + rng.uniform(0, 6.3))
    return z.astype(np.float32)


def box_field(width: int, height: int, seed: int, count: int = 40) -> np.ndarray:
    """A back plane at depth 14 with ``count`` random axis-aligned boxes in front of it."""
    rng = np.random.default_rng(seed)
    z = np.full((height, width), 14.0, np.float32)
    for _ in range(count):
        x0, y0 = rng.uniform(0, 1, 2)
        w, h = rng.uniform(0.01, 0.25, 2)
        d = rng.uniform(2.0, 13.0)
        xs = slice(int(x0 * width), max(int(x0 * width) + 1, int(min(1, x0 + w) * width)))
        ys = slice(int(y0 * height), max(int(y0 * height) + 1, int(min(1, y0 + h) * height)))
        z[ys, xs] = np.minimum(z[ys, xs], d)
    return z


def random_rays(depth: np.ndarray, n: int, seed: int, *, min_length: float = 0.0,
                max_length: float = 1.5, front: float = 0.98) -> np.ndarray:
    """(n, 6) rays ``x0, y0, k0, x1, y1, k1`` in pixels of ``depth``'s size.

    Origins are uniform over the image, just in front of the surface there (depth * ``front``);
    directions uniform; screen lengths uniform in [min_length, max_length] (fractions of the
    larger image side); end depths uniform in [NEAR_DEPTH, FAR_DEPTH]. Lengths and positions are
    drawn in normalised coordinates, so a seed means the same rays at every resolution.
    """
    h, w = depth.shape
    rng = np.random.default_rng(seed)
    u = rng.uniform(0, 1, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    length = rng.uniform(min_length, max(min_length, max_length), n) * max(w, h)
    z1 = rng.uniform(NEAR_DEPTH, FAR_DEPTH, n)
    x0, y0 = u[:, 0] * w, u[:, 1] * h
    ix = np.clip(x0.astype(int), 0, w - 1)
    iy = np.clip(y0.astype(int), 0, h - 1)
    z0 = depth[iy, ix] * front
    x1, y1 = x0 + length * np.cos(ang), y0 + length * np.sin(ang)
    return np.stack([x0, y0, 1 / z0, x1, y1, 1 / z1], 1).astype(np.float32)


def surface_rays(depth: np.ndarray, n: int, seed: int, *, min_length: float = 0.0,
                 front: float = 0.97) -> np.ndarray:
    """(n, 6) rays between two points just in front of the surface (depth * ``front``) whose
    screen distance is at least ``min_length`` (fraction of the larger side): reflection-like
    rays that skim a surface. Normalised coordinates, as :func:`random_rays`."""
    h, w = depth.shape
    side = max(w, h)
    rng = np.random.default_rng(seed)
    chunks, have = [], 0
    while have < n:
        a, b = rng.uniform(0, 1, (4 * n + 16, 2)), rng.uniform(0, 1, (4 * n + 16, 2))
        ok = np.hypot((a - b)[:, 0] * w, (a - b)[:, 1] * h) >= min_length * side
        chunks.append(np.concatenate([a[ok], b[ok]], 1))
        have += int(ok.sum())
    ab = np.concatenate(chunks)[:n]
    x0, y0, x1, y1 = ab[:, 0] * w, ab[:, 1] * h, ab[:, 2] * w, ab[:, 3] * h

    def at(x, y):
        return depth[np.clip(y.astype(int), 0, h - 1), np.clip(x.astype(int), 0, w - 1)] * front

    return np.stack([x0, y0, 1 / at(x0, y0), x1, y1, 1 / at(x1, y1)], 1).astype(np.float32)
