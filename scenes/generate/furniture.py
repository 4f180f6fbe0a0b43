"""Furniture made of boxes (metres, +y up, the floor at y = 0). Each function returns a list of
:class:`Box` and names its parts ``<prefix>_<part>``; a piece is built facing +z about its own
centre and turned into place with :func:`turn`."""
from __future__ import annotations

import numpy as np

from .xml import Box

BOOK_MATERIALS = ("book_red", "book_green", "book_blue", "book_ochre", "book_brown")


def turn(boxes: list[Box], pivot, yaw: float) -> list[Box]:
    return [b.turned(pivot, yaw) for b in boxes] if yaw else boxes


def bookshelf(prefix: str, x0: float, x1: float, z_back: float, rng: np.random.Generator,
              height: float = 2.0, depth: float = 0.32, shelves: int = 5) -> list[Box]:
    """A shelf unit against a wall at z = z_back (facing +z), its compartments filled with
    books: upright ones of varied size, gaps, now and then a lying stack."""
    t = 0.025  # board thickness
    zf = z_back + depth
    parts = [Box.span(f"{prefix}_side_l", "wood", (x0, 0, z_back), (x0 + t, height, zf)),
             Box.span(f"{prefix}_side_r", "wood", (x1 - t, 0, z_back), (x1, height, zf)),
             Box.span(f"{prefix}_back", "wood", (x0 + t, 0, z_back), (x1 - t, height, z_back + 0.01))]
    levels = np.linspace(0.06, height - t, shelves + 1)
    for i, y in enumerate(levels):
        parts.append(Box.span(f"{prefix}_board{i}", "wood", (x0 + t, y - t, z_back + 0.01),
                              (x1 - t, y, zf)))
    for i in range(shelves):
        parts += _books(f"{prefix}_s{i}", x0 + t, x1 - t, levels[i], levels[i + 1] - t,
                        z_back + 0.01, zf - 0.01, rng)
    return parts


def _books(prefix: str, x0: float, x1: float, y0: float, y1: float, z0: float, zf: float,
           rng) -> list[Box]:
    room = y1 - y0
    out, x, k = [], x0 + 0.005, 0
    while True:
        roll = rng.random()
        if roll < 0.08:  # a gap
            x += rng.uniform(0.01, 0.08)
            continue
        if roll < 0.13 and x + 0.3 < x1:  # a stack of books lying flat
            w, d = rng.uniform(0.16, 0.24), rng.uniform(0.14, 0.2)
            y = y0
            for _ in range(int(rng.integers(2, 5))):
                th = rng.uniform(0.02, 0.045)
                out.append(Box.span(f"{prefix}_b{k}", _pick(rng), (x, y, zf - d), (x + w, y + th, zf)))
                y, k = y + th, k + 1
            x += w + 0.005
            continue
        w = rng.uniform(0.018, 0.05)
        if x + w > x1 - 0.005:
            return out
        h = room * rng.uniform(0.6, 0.92)
        d = rng.uniform(0.13, min(0.26, zf - z0))
        out.append(Box.span(f"{prefix}_b{k}", _pick(rng), (x, y0, zf - d - rng.uniform(0, 0.02)),
                            (x + w, y0 + h, zf - rng.uniform(0, 0.015))))
        x, k = x + w + 0.001, k + 1


def _pick(rng) -> str:
    return BOOK_MATERIALS[int(rng.integers(len(BOOK_MATERIALS)))]


def table(prefix: str, centre, size=(1.4, 0.85), height: float = 0.75) -> list[Box]:
    cx, cz = centre
    sx, sz = size[0] / 2, size[1] / 2
    parts = [Box.span(f"{prefix}_top", "wood", (cx - sx, height - 0.04, cz - sz),
                      (cx + sx, height, cz + sz))]
    for i, (ix, iz) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        x, z = cx + ix * (sx - 0.07), cz + iz * (sz - 0.07)
        parts.append(Box.span(f"{prefix}_leg{i}", "wood", (x - 0.025, 0, z - 0.025),
                              (x + 0.025, height - 0.04, z + 0.025)))
    return parts


def chair(prefix: str, centre, yaw: float) -> list[Box]:
    """A chair whose seat faces +z before ``yaw``: four legs, a seat, two posts, two slats."""
    cx, cz = centre
    s, seat = 0.22, 0.45
    parts = [Box.span(f"{prefix}_seat", "wood", (cx - s, seat - 0.04, cz - s), (cx + s, seat, cz + s))]
    for i, (ix, iz) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        x, z = cx + ix * (s - 0.03), cz + iz * (s - 0.03)
        top = 0.95 if iz < 0 else seat - 0.04  # the back legs run on up as posts
        parts.append(Box.span(f"{prefix}_leg{i}", "wood", (x - 0.02, 0, z - 0.02),
                              (x + 0.02, top, z + 0.02)))
    for i, y in enumerate((0.62, 0.84)):
        parts.append(Box.span(f"{prefix}_slat{i}", "wood", (cx - s + 0.05, y, cz - s + 0.005),
                              (cx + s - 0.05, y + 0.08, cz - s + 0.035)))
    return turn(parts, (cx, 0, cz), yaw)


def sofa(prefix: str, centre, width: float, yaw: float) -> list[Box]:
    """A three-seat sofa facing +z before ``yaw``: a frame on feet, a back, arms, cushions."""
    cx, cz = centre
    hw, d = width / 2, 0.9
    z0, z1 = cz - d / 2, cz + d / 2
    parts = [Box.span(f"{prefix}_frame", "fabric", (cx - hw, 0.1, z0), (cx + hw, 0.4, z1)),
             Box.span(f"{prefix}_back", "fabric", (cx - hw, 0.4, z0), (cx + hw, 0.85, z0 + 0.2))]
    for i, (ix, iz) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        x, z = cx + ix * (hw - 0.06), (z0 + 0.06) if iz < 0 else (z1 - 0.06)
        parts.append(Box.span(f"{prefix}_foot{i}", "wood", (x - 0.03, 0, z - 0.03),
                              (x + 0.03, 0.1, z + 0.03)))
    for i, side in enumerate((-1, 1)):
        x = cx + side * (hw - 0.085)
        parts.append(Box.span(f"{prefix}_arm{i}", "fabric", (x - 0.085, 0.4, z0), (x + 0.085, 0.62, z1)))
    inner = hw - 0.17
    for i in range(3):
        a = cx - inner + 2 * inner * i / 3
        b = a + 2 * inner / 3
        parts.append(Box.span(f"{prefix}_seat{i}", "fabric", (a + 0.005, 0.4, z0 + 0.2),
                              (b - 0.005, 0.52, z1 - 0.02)))
        parts.append(Box.span(f"{prefix}_cushion{i}", "fabric", (a + 0.01, 0.52, z0 + 0.2),
                              (b - 0.01, 0.82, z0 + 0.34)))
    return turn(parts, (cx, 0, cz), yaw)


def coffee_table(prefix: str, centre, size=(1.0, 0.55), height: float = 0.42) -> list[Box]:
    cx, cz = centre
    sx, sz = size[0] / 2, size[1] / 2
    parts = table(prefix, centre, size, height)
    parts.append(Box.span(f"{prefix}_shelf", "wood", (cx - sx + 0.05, 0.12, cz - sz + 0.05),
                          (cx + sx - 0.05, 0.14, cz + sz - 0.05)))
    return parts


def cabinet(prefix: str, x0: float, x1: float, z_back: float, height: float = 0.8,
            depth: float = 0.45) -> list[Box]:
    """A low cabinet against a wall: a body, a top, two doors with handles."""
    zf = z_back + depth
    parts = [Box.span(f"{prefix}_body", "wood", (x0, 0.05, z_back), (x1, height - 0.03, zf - 0.02)),
             Box.span(f"{prefix}_top", "wood", (x0 - 0.02, height - 0.03, z_back), (x1 + 0.02, height, zf + 0.01))]
    mid = (x0 + x1) / 2
    for i, (a, b) in enumerate(((x0 + 0.01, mid - 0.005), (mid + 0.005, x1 - 0.01))):
        parts.append(Box.span(f"{prefix}_door{i}", "paint", (a, 0.08, zf - 0.02), (b, height - 0.06, zf)))
        hx = b - 0.05 if i == 0 else a + 0.05
        parts.append(Box.span(f"{prefix}_handle{i}", "brass", (hx - 0.01, 0.45, zf), (hx + 0.01, 0.6, zf + 0.025)))
    return parts


def picture(prefix: str, canvas: str, centre, size, normal_axis: str, sign: int) -> list[Box]:
    """A framed painting hung on a wall: four frame bars around a canvas, ``sign`` * the axis
    ``normal_axis`` ('x' or 'z') pointing into the room."""
    w, h = size[0] / 2, size[1] / 2
    bar, depth = 0.035, 0.03
    local = [("canvas", canvas, (-w, -h, 0), (w, h, 0.012)),
             ("frame_b", "paint", (-w - bar, -h - bar, 0), (w + bar, -h, depth)),
             ("frame_t", "paint", (-w - bar, h, 0), (w + bar, h + bar, depth)),
             ("frame_l", "paint", (-w - bar, -h, 0), (-w, h, depth)),
             ("frame_r", "paint", (w, -h, 0), (w + bar, h, depth))]
    out = []
    for name, mat, lo, hi in local:
        lo, hi = np.array(lo, float), np.array(hi, float)
        if normal_axis == "x":  # the local z (out of the wall) becomes +-x, local x becomes z
            lo, hi = lo[[2, 1, 0]], hi[[2, 1, 0]]
        if sign < 0:
            lo, hi = lo * _mirror(normal_axis), hi * _mirror(normal_axis)
        a, b = np.minimum(lo, hi) + centre, np.maximum(lo, hi) + centre
        out.append(Box.span(f"{prefix}_{name}", mat, tuple(a), tuple(b)))
    return out


def _mirror(axis: str) -> np.ndarray:
    return np.array([-1.0, 1, 1]) if axis == "x" else np.array([1.0, 1, -1])
