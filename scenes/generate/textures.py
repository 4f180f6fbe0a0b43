"""Procedural surface textures: tileable value noise and what is made of it (wood, floor planks,
fabric, a rug, book cloth, small paintings, plaster, ground).

Each function takes its own seeded generator and returns linear values in [0, 1] as float64:
(H, W, 3) reflectance or (H, W) roughness, stored as half-float EXRs (files.py).
"""
from __future__ import annotations

import numpy as np


def value_noise(h: int, w: int, cells: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Smooth noise in [0, 1] on a (cells_y, cells_x) random lattice, periodic over the image
    (so a texture repeated by ``to_uv`` shows no seam)."""
    cy, cx = cells
    lattice = rng.random((cy, cx))
    y = (np.arange(h) + 0.5) / h * cy
    x = (np.arange(w) + 0.5) / w * cx
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = y - y0, x - x0
    fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)  # smoothstep: no lattice creases
    ya, yb, xa, xb = y0 % cy, (y0 + 1) % cy, x0 % cx, (x0 + 1) % cx
    top = lattice[ya][:, xa] * (1 - fx) + lattice[ya][:, xb] * fx
    bottom = lattice[yb][:, xa] * (1 - fx) + lattice[yb][:, xb] * fx
    return top * (1 - fy[:, None]) + bottom * fy[:, None]


def fbm(h: int, w: int, cells: tuple[int, int], rng, octaves: int = 4) -> np.ndarray:
    """Octaves of value noise, each twice the frequency and half the amplitude, in [0, 1]."""
    total, weight = np.zeros((h, w)), 0.0
    for k in range(octaves):
        amp = 0.5 ** k
        total += amp * value_noise(h, w, (cells[0] << k, cells[1] << k), rng)
        weight += amp
    return total / weight


def _mix(a, b, t: np.ndarray) -> np.ndarray:
    return np.asarray(a, float) * (1 - t[..., None]) + np.asarray(b, float) * t[..., None]


def wood_grain(h: int, w: int, rng, rings: float = 9.0) -> np.ndarray:
    """Grain lines along u in [0, 1] (1: the dark late wood), wavy with low-frequency noise."""
    v = (np.arange(h)[:, None] + 0.5) / h
    warp = fbm(h, w, (2, 3), rng, octaves=3)
    t = v * rings + 2.5 * warp
    ring = t - np.floor(t)
    return np.clip(ring ** 4 * 0.8 + 0.25 * fbm(h, w, (4, 32), rng, octaves=2), 0.0, 1.0)


WOOD_LIGHT, WOOD_DARK = (0.45, 0.27, 0.13), (0.20, 0.10, 0.04)


def wood(size: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(colour, roughness): the late wood is darker and a little rougher (open pores)."""
    rng = np.random.default_rng(seed)
    grain = wood_grain(size, size, rng)
    return _mix(WOOD_LIGHT, WOOD_DARK, grain), 0.35 + 0.3 * grain


def floor_planks(size: int, seed: int, rows: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(colour, roughness) of a plank floor: ``rows`` planks across v, each row cut at random
    lengths, each plank its own tint and grain, dark seams between them; worn planks are
    rougher."""
    rng = np.random.default_rng(seed)
    colour, rough = np.zeros((size, size, 3)), np.zeros((size, size))
    row_h = size // rows
    for r in range(rows):
        cuts = np.sort(rng.integers(0, size, 2))
        grain = wood_grain(row_h, size, rng, rings=3.0)
        segments = np.searchsorted(cuts, np.arange(size), side="right") % len(cuts)
        tint = 0.8 + 0.35 * rng.random(len(cuts))
        wear = rng.random(len(cuts))
        block = _mix(WOOD_LIGHT, WOOD_DARK, grain) * tint[segments][None, :, None]
        seam = np.zeros((row_h, size), bool)
        seam[0, :] = True
        seam[:, cuts] = True
        block[seam] *= 0.35
        colour[r * row_h:(r + 1) * row_h] = block
        rough[r * row_h:(r + 1) * row_h] = 0.25 + 0.25 * wear[segments][None, :] + 0.2 * grain
        rough[r * row_h:(r + 1) * row_h][seam] = 0.9
    return np.clip(colour, 0, 1), np.clip(rough, 0, 1)


def fabric(size: int, seed: int, colour=(0.16, 0.22, 0.32)) -> tuple[np.ndarray, np.ndarray]:
    """(colour, roughness) of a woven upholstery fabric: a 2x2 weave and slubs of noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size]
    weave = ((x // 2 + y // 2) % 2).astype(float)
    slub = fbm(size, size, (4, 4), rng)
    shade = 0.8 + 0.15 * weave + 0.25 * (slub - 0.5)
    return np.clip(np.asarray(colour)[None, None] * shade[..., None], 0, 1), 0.75 + 0.2 * slub


def rug(size: int, seed: int) -> np.ndarray:
    """A rug: border bands around a field of diamonds, in wool colours, a little mottled."""
    rng = np.random.default_rng(seed)
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, c, indexing="xy")
    edge = np.minimum(np.minimum(u, 1 - u), np.minimum(v, 1 - v))
    field, cream, navy = (0.45, 0.07, 0.06), (0.75, 0.65, 0.48), (0.06, 0.08, 0.20)
    diamonds = (np.abs(((u * 6) % 1) - 0.5) + np.abs(((v * 4) % 1) - 0.5)) < 0.3
    out = np.where(diamonds[..., None], np.asarray(navy), np.asarray(field))
    out = np.where(((edge > 0.04) & (edge < 0.08))[..., None], np.asarray(cream), out)
    out = np.where((edge <= 0.04)[..., None], np.asarray(navy), out)
    mottle = 0.85 + 0.3 * fbm(size, size, (8, 8), rng, octaves=3)
    return np.clip(out * mottle[..., None], 0, 1)


def book_cloth(size: int, seed: int, colour) -> np.ndarray:
    """Book cloth of one colour, mottled, with two gilt bands across the spine."""
    rng = np.random.default_rng(seed)
    out = np.asarray(colour, float)[None, None] * (0.8 + 0.4 * fbm(size, size, (4, 4), rng))[..., None]
    for band in (size // 6, size - size // 6 - 2):
        out[band:band + 2, :] = (0.65, 0.5, 0.2)
    return np.clip(out, 0, 1)


def painting(h: int, w: int, seed: int) -> np.ndarray:
    """A small landscape: sky gradient, three ranges of hills, a low sun."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    t = y / (h - 1)
    top, horizon = rng.uniform(0.2, 0.7, 3), rng.uniform(0.5, 0.95, 3)
    out = _mix(top, horizon, t)
    sun = (x - rng.uniform(0.2, 0.8) * w) ** 2 + (y - 0.35 * h) ** 2 < (0.08 * h) ** 2
    out[sun] = (0.95, 0.85, 0.6)
    for k, level in enumerate((0.45, 0.6, 0.78)):
        phase, freq = rng.uniform(0, 2 * np.pi), rng.uniform(1.5, 4.0)
        ridge = h * (level + 0.08 * np.sin(freq * 2 * np.pi * x / w + phase))
        hill = rng.uniform(0.05, 0.5, 3) * (0.6 + 0.2 * k)
        out[y > ridge] = hill
    return np.clip(out, 0, 1)


def plaster_roughness(size: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 0.6 + 0.3 * fbm(size, size, (4, 4), rng)


def ground(size: int, seed: int) -> np.ndarray:
    """Sparse grass over earth: two noise scales, mixed by a third."""
    rng = np.random.default_rng(seed)
    grass, earth = (0.10, 0.16, 0.05), (0.22, 0.17, 0.11)
    mix = np.clip((fbm(size, size, (4, 4), rng) - 0.35) * 2.5, 0, 1)
    detail = 0.75 + 0.5 * fbm(size, size, (16, 16), rng, octaves=2)
    return np.clip(_mix(earth, grass, mix) * detail[..., None], 0, 1)
