"""``env-interior``: a living room lit only through its windows by the generated sky.

A closed box of walls 15 cm thick (so no light leaks at the corners) with two windows in
the left wall and one in the back wall; outside is nothing but the environment map. The sun
(35 degrees high, from the left) throws window patches across the floor and the rug; the sky
through the windows lights the rest, and everything else is light that bounced. Furniture is
boxes (Mitsuba's ``cube``), a few generated PLY meshes (lamps, vase, bowl, pot, a plant), and
``principled`` materials with generated textures.
"""
from __future__ import annotations

import numpy as np

from . import furniture as f
from .materials import Material, library, ref
from .xml import Box, Placed, envmap, header, sensor

FILM = (192, 108)
SEED = 14
ROOM = (3.0, 2.7, 2.5)  # half width (x), height (y), half depth (z): a 6 x 5 m room
WALL = 0.15
#: The map's sun lies along its +x; turned 160 degrees it stands to the left of the room
#: (-x) and a little towards the back (-z), so the left windows' patches fall inwards.
SKY_ROTATION = 160.0
#: Window openings: (wall, from, to along the wall, sill, head).
WINDOWS = (("left", -2.1, -1.1, 0.75, 2.25), ("left", 1.1, 2.1, 0.75, 2.25),
           ("back", -2.0, -0.9, 0.9, 2.25))

MATERIALS = (
    Material("plaster", (0.78, 0.76, 0.7), "textures/plaster_roughness.exr", 0.75),
    Material("floor", "textures/floor_color.exr", "textures/floor_roughness.exr", 0.45, tile=3),
    Material("wood", "textures/wood_color.exr", "textures/wood_roughness.exr", 0.45),
    Material("fabric", "textures/fabric_color.exr", "textures/fabric_roughness.exr", 0.85),
    Material("rug", "textures/rug_color.exr", 0.95, 0.95),
    Material("paint", (0.82, 0.82, 0.8), 0.4, 0.4),
    Material("brass", (0.75, 0.55, 0.28), 0.3, 0.3, metallic=1.0),
    Material("ceramic", (0.6, 0.68, 0.72), 0.2, 0.2),
    Material("terracotta", (0.55, 0.27, 0.16), 0.7, 0.7),
    Material("leaves", (0.08, 0.22, 0.06), 0.6, 0.6),
    *(Material(name, f"textures/{name}.exr", 0.6, 0.6) for name in f.BOOK_MATERIALS),
    *(Material(f"painting{i}", f"textures/painting{i}.exr", 0.5, 0.5) for i in range(3)),
)


def walls() -> list[Box]:
    """Floor-to-ceiling walls outside the room's inner faces, cut around the windows; the left
    and right walls run past the corners to close them."""
    hx, hy, hz = ROOM
    t = WALL
    out = [Box.span("wall_right", "plaster", (hx, 0, -hz - t), (hx + t, hy, hz + t)),
           Box.span("wall_front", "plaster", (-hx, 0, hz), (hx, hy, hz + t))]
    out += _wall_with_windows("left", (-hx - t, -hx), (-hz - t, hz + t))
    out += _wall_with_windows("back", (-hz - t, -hz), (-hx, hx))
    return out


def _wall_with_windows(wall: str, thickness: tuple[float, float], span: tuple[float, float]):
    """Pieces of a wall whose plane is x (left) or z (back) in ``thickness``, running over
    ``span`` along the other horizontal axis."""
    hy = ROOM[1]
    openings = sorted((a, b, sill, head) for w, a, b, sill, head in WINDOWS if w == wall)
    pieces, at = [], span[0]
    for i, (a, b, sill, head) in enumerate(openings):
        pieces.append((f"{i}_pier", at, a, 0, hy))
        pieces.append((f"{i}_sill", a, b, 0, sill))
        pieces.append((f"{i}_head", a, b, head, hy))
        at = b
    pieces.append(("end", at, span[1], 0, hy))
    out = []
    for name, a, b, y0, y1 in pieces:
        lo, hi = [thickness[0], y0, a], [thickness[1], y1, b]
        if wall == "back":
            lo, hi = [a, y0, thickness[0]], [b, y1, thickness[1]]
        out.append(Box.span(f"wall_{wall}_{name}", "plaster", tuple(lo), tuple(hi)))
    return out


def window_frames() -> list[Box]:
    """A painted frame lining each opening, with a mullion and a transom (no glass: glass
    would need a dielectric neither renderer's direct light passes)."""
    hx, _, hz = ROOM
    bar, out = 0.05, []
    for k, (wall, a, b, sill, head) in enumerate(WINDOWS):
        mid, cross = (a + b) / 2, sill + 0.62 * (head - sill)
        across = (-hx - WALL / 2 - 0.03, -hx - WALL / 2 + 0.03) if wall == "left" else \
            (-hz - WALL / 2 - 0.03, -hz - WALL / 2 + 0.03)
        parts = [("sill", a, b, sill, sill + bar), ("head", a, b, head - bar, head),
                 ("jamb0", a, a + bar, sill, head), ("jamb1", b - bar, b, sill, head),
                 ("mullion", mid - bar / 2, mid + bar / 2, sill, head),
                 ("transom", a, b, cross - bar / 2, cross + bar / 2)]
        for name, u0, u1, y0, y1 in parts:
            if wall == "left":
                lo, hi = (across[0], y0, u0), (across[1], y1, u1)
            else:
                lo, hi = (u0, y0, across[0]), (u1, y1, across[1])
            out.append(Box.span(f"window{k}_{name}", "paint", lo, hi))
    return out


def skirting() -> list[Box]:
    hx, _, hz = ROOM
    s, h = 0.015, 0.08
    return [Box.span("skirting_left", "paint", (-hx, 0, -hz), (-hx + s, h, hz)),
            Box.span("skirting_right", "paint", (hx - s, 0, -hz), (hx, h, hz)),
            Box.span("skirting_back", "paint", (-hx, 0, -hz), (hx, h, -hz + s)),
            Box.span("skirting_front", "paint", (-hx, 0, hz - s), (hx, h, hz))]


def furnishings(rng: np.random.Generator) -> list[Box]:
    hx, _, hz = ROOM
    out = f.bookshelf("shelf0", -0.6, 0.6, -hz, rng) + f.bookshelf("shelf1", 0.7, 1.9, -hz, rng)
    out += f.cabinet("cabinet", 2.0, 2.85, -hz)
    out += f.sofa("sofa", (-hx + 0.45, 0.0), 2.0, yaw=90)
    out += f.coffee_table("coffee", (-1.55, 0.0), size=(0.6, 1.1))
    out += [Box.span(f"coffee_book{i}", f.BOOK_MATERIALS[i], (-1.7 + 0.01 * i, 0.42 + 0.035 * i, 0.15),
                     (-1.45 - 0.01 * i, 0.455 + 0.035 * i, 0.42 - 0.02 * i)) for i in range(3)]
    out += f.table("table", (1.2, -0.5))
    for i, (dx, dz, yaw) in enumerate(((0, -0.62, 0), (0, 0.62, 180), (-0.95, 0, 90), (0.95, 0, -90))):
        out += f.chair(f"chair{i}", (1.2 + dx, -0.5 + dz), yaw + rng.uniform(-6, 6))
    out += f.picture("picture0", "painting0", (-hx, 1.55, -0.45), (0.55, 0.4), "x", 1)
    out += f.picture("picture1", "painting1", (-hx, 1.55, 0.45), (0.55, 0.4), "x", 1)
    out += f.picture("picture2", "painting2", (2.42, 1.5, -hz), (0.6, 0.45), "z", 1)
    return out


def meshes() -> list[Placed]:
    hx, _, hz = ROOM
    return [
        Placed("floor", "floor", "", scale=(hx + WALL, hz + WALL, 1), pitch=-90),
        Placed("ceiling", "plaster", "", scale=(hx + WALL, hz + WALL, 1), pitch=90,
               at=(0, ROOM[1], 0)),
        Placed("rug", "rug", "", scale=(0.75, 1.1, 1), pitch=-90, at=(-1.6, 0.004, 0)),
        Placed("floor_lamp", "brass", "meshes/floor_lamp.ply", at=(-2.65, 0, -2.1)),
        Placed("table_lamp", "brass", "meshes/floor_lamp.ply", scale=(0.35, 0.35, 0.35),
               at=(2.65, 0.8, -2.25)),
        Placed("cabinet_vase", "ceramic", "meshes/vase.ply", scale=(0.3, 0.3, 0.3),
               at=(2.2, 0.8, -2.25)),
        Placed("bowl", "ceramic", "meshes/bowl.ply", at=(-1.6, 0.42, -0.25)),
        Placed("table_bowl", "terracotta", "meshes/bowl.ply", scale=(1.3, 1.0, 1.3), at=(1.2, 0.75, -0.5)),
        Placed("plant_pot", "terracotta", "meshes/pot.ply", at=(2.6, 0, -1.3)),
        Placed("plant", "leaves", "meshes/blob.ply", scale=(0.28, 0.45, 0.28), yaw=20,
               at=(2.6, 0.36, -1.3)),
    ]


COMMENT = __doc__.split("\n\n", 1)[1].strip() + """
`materials` picks principled or the stand-ins roughplastic / diffuse
(scenes/generate/materials.py). Generated by `python -m scenes.generate`
(scenes/generate/interior.py): edit that, not this."""

#: The model the scene file defaults to (``--scene-set materials=...`` picks another).
DEFAULT_MATERIALS = "principled"


def scene_xml() -> str:
    rng = np.random.default_rng(SEED)
    boxes = walls() + window_frames() + skirting() + furnishings(rng)
    placed = meshes()
    lines = header(COMMENT, {"spp": "64", "max_depth": "8", "materials": DEFAULT_MATERIALS})
    lines += sensor(origin=(2.65, 1.55, 2.3), target=(-1.4, 0.7, -1.5), fov=75, size=FILM,
                    near=0.05, far=20)
    lines += [""] + library(MATERIALS) + [""]
    lines += [p.xml(ref(p.material)) for p in placed]
    lines += [b.xml(ref(b.material)) for b in boxes]
    lines += ["", envmap("textures/sky.exr", SKY_ROTATION), "</scene>"]
    return "\n".join(lines) + "\n"
