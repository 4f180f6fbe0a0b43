"""Writing Mitsuba 3 scene XML compactly: one line per shape, numbers rounded to what a
millimetre-scale layout needs (so the generated file is stable and small)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from scenes.registry import LIBRARY_SAMPLER


def num(x: float) -> str:
    """A number as the XML holds it: 5 significant digits, no '-0'."""
    text = f"{float(x):.5g}"
    return "0" if text in ("-0", "0") else text


def vec(v) -> str:
    return ", ".join(num(x) for x in v)


def header(comment: str, defaults: dict[str, str]) -> list[str]:
    lines = ["<!-- " + comment.strip().replace("\n", "\n     ") + " -->", '<scene version="3.0.0">']
    lines += [f'    <default name="{k}" value="{v}"/>' for k, v in defaults.items()]
    lines += ['', '    <integrator type="path"><integer name="max_depth" value="$max_depth"/>'
              '</integrator>']
    return lines


def sensor(origin, target, fov: float, size: tuple[int, int], near: float, far: float) -> list[str]:
    w, h = size
    return [
        '    <sensor type="perspective">',
        f'        <float name="fov" value="{num(fov)}"/>',
        f'        <float name="near_clip" value="{num(near)}"/>',
        f'        <float name="far_clip" value="{num(far)}"/>',
        f'        <transform name="to_world"><lookat origin="{vec(origin)}" '
        f'target="{vec(target)}" up="0, 1, 0"/></transform>',
        f'        <sampler type="{LIBRARY_SAMPLER}"><integer name="sample_count" value="$spp"/>'
        '</sampler>',
        '        <film type="hdrfilm">',
        f'            <integer name="width" value="{w}"/><integer name="height" value="{h}"/>',
        '            <rfilter type="box"/>',
        '        </film>',
        '    </sensor>',
    ]


def envmap(filename: str, rotate_y: float, scale: float = 1.0) -> str:
    return (f'    <emitter type="envmap"><string name="filename" value="{filename}"/>'
            f'<transform name="to_world"><rotate y="1" angle="{num(rotate_y)}"/></transform>'
            f'<float name="scale" value="{num(scale)}"/></emitter>')


def bitmap(name: str, filename: str, tile: float = 1.0) -> str:
    """A ``bitmap`` texture of a linear float file; ``tile`` repeats it over the uv square."""
    parts = [f'<texture type="bitmap" name="{name}"><string name="filename" value="{filename}"/>']
    if tile != 1.0:
        parts.append(f'<transform name="to_uv"><scale x="{num(tile)}" y="{num(tile)}"/></transform>')
    parts.append("</texture>")
    return "".join(parts)


@dataclass(frozen=True)
class Box:
    """A box of half extents ``half`` about ``centre``, turned ``yaw`` degrees about +y
    (Mitsuba's ``cube`` is [-1, 1]^3: scaled, turned, moved)."""

    name: str
    material: str
    centre: tuple[float, float, float]
    half: tuple[float, float, float]
    yaw: float = 0.0

    @classmethod
    def span(cls, name: str, material: str, lo, hi) -> "Box":
        """The axis-aligned box from corner ``lo`` to corner ``hi``."""
        return cls(name, material, tuple((a + b) / 2 for a, b in zip(lo, hi)),
                   tuple(abs(b - a) / 2 for a, b in zip(lo, hi)))

    def turned(self, pivot, yaw: float) -> "Box":
        """This box turned about the vertical line through ``pivot`` (Mitsuba's sense)."""
        t = math.radians(yaw)
        dx, dz = self.centre[0] - pivot[0], self.centre[2] - pivot[2]
        x = pivot[0] + dx * math.cos(t) + dz * math.sin(t)
        z = pivot[2] - dx * math.sin(t) + dz * math.cos(t)
        return Box(self.name, self.material, (x, self.centre[1], z), self.half, self.yaw + yaw)

    def xml(self, material_ref: str) -> str:
        c, h = self.centre, self.half
        rot = f'<rotate y="1" angle="{num(self.yaw)}"/>' if self.yaw else ""
        return (f'    <shape type="cube" id="{self.name}"><transform name="to_world">'
                f'<scale x="{num(h[0])}" y="{num(h[1])}" z="{num(h[2])}"/>{rot}'
                f'<translate x="{num(c[0])}" y="{num(c[1])}" z="{num(c[2])}"/>'
                f'</transform><ref id="{material_ref}"/></shape>')


@dataclass(frozen=True)
class Placed:
    """A generated PLY mesh (or a ``rectangle``) placed by scale, yaw and translation."""

    name: str
    material: str
    filename: str  # "" for a rectangle
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    yaw: float = 0.0
    at: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pitch: float = 0.0  # about +x, before the yaw (a rectangle faces +z; -90 makes it a floor)

    def xml(self, material_ref: str) -> str:
        kind = "ply" if self.filename else "rectangle"
        file = f'<string name="filename" value="{self.filename}"/>' if self.filename else ""
        s = self.scale
        ops = f'<scale x="{num(s[0])}" y="{num(s[1])}" z="{num(s[2])}"/>'
        if self.pitch:
            ops += f'<rotate x="1" angle="{num(self.pitch)}"/>'
        if self.yaw:
            ops += f'<rotate y="1" angle="{num(self.yaw)}"/>'
        ops += f'<translate x="{num(self.at[0])}" y="{num(self.at[1])}" z="{num(self.at[2])}"/>'
        return (f'    <shape type="{kind}" id="{self.name}">{file}<transform name="to_world">'
                f'{ops}</transform><ref id="{material_ref}"/></shape>')
