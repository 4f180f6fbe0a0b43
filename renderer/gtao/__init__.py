"""GTAO, ground-truth-based ambient occlusion (Jimenez et al. 2016; Intel's XeGTAO).

Per pixel, ``slices`` planes through the view vector (rotated per pixel); in each, the highest
horizon on either side among the depth buffer's points within r, searched in ``steps`` screen
samples per side out to where a point within r can project; the cosine-weighted visibility
between the horizons is then integrated in closed form, so a slice costs no directions. The
output ``ao`` estimates the ground truth's ``ao`` (the cosine-weighted fraction of directions
with no hit within r) under the height-field assumption: a surface behind the depth buffer is
taken as solid. ``falloff`` fades occluders out over the last fraction of r instead of the
ground truth's hard cut; ``thickness_blend`` lets a lower sample pull a horizon back down
(thin occluders); both are 0, the ground truth's definition, by default. ``bent_normals``
also writes the cosine-weighted mean unoccluded direction (``bent_normal``, view space).
"""
from __future__ import annotations

from pathlib import Path

from scenes.registry import DEFAULT_RADIUS

from .. import glsl, screen
from ..context import check_debug
from ..settings import Setting, declare

HERE = Path(__file__).parent
# A sample's neighbour is on the same plane (so the plane may be extended to the sample's exact
# point) when their normals agree to ~18 degrees and it is within 1 % of the depth of the plane.
SAME_NORMAL_COS = 0.95
SAME_PLANE = 0.01
# Bisection steps for where a slice leaves r between two samples (the highest point within r of
# a surface lies on that boundary, which evenly spaced steps straddle).
BISECT = 4


def defines() -> dict:
    return {**screen.defines(), "GTAO_SAME_NORMAL_COS": SAME_NORMAL_COS,
            "GTAO_SAME_PLANE": SAME_PLANE, "GTAO_BISECT": BISECT}


class GTAOPass:
    name = "gtao"
    SETTINGS = declare(
        Setting("radius", DEFAULT_RADIUS, float, lo=1e-6,
                doc="world-space radius r (default: the scene's, scenes.method_radius)"),
        Setting("slices", 4, int, lo=1, hi=64, doc="slice planes per pixel"),
        Setting("steps", 8, int, lo=1, hi=128, doc="horizon samples per side of a slice"),
        Setting("falloff", 0.0, float, lo=0.0, hi=1.0,
                doc="occluders fade out over this fraction of r (0: hard cut at r)"),
        Setting("thickness_blend", 0.0, float, lo=0.0, hi=1.0,
                doc="how far a lower sample pulls a horizon back down (0: off)"),
        Setting("bent_normals", False, bool, doc="also write the bent normal"),
        Setting("seed", 0, int, lo=0, hi=2**31 - 1, doc="seed of the per-pixel rotations"),
        Setting("blur", 1, int, lo=0, hi=8, doc="edge-aware blur radius in pixels (0: off)"),
    )

    def __init__(self, ctx, width, height, settings):
        self.ctx, self.width, self.height, self.settings = ctx, width, height, settings
        self.program = glsl.program(ctx, HERE, fragment="gtao.frag", defines=defines())
        self.vao = ctx.vertex_array(self.program, [])
        self.ao = ctx.texture((width, height), 4, dtype="f4")
        self.bent = ctx.texture((width, height), 4, dtype="f4")
        for t in (self.ao, self.bent):
            t.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo = ctx.framebuffer([self.ao, self.bent])
        from ..denoise import Blur
        self.blur = Blur(ctx, width, height, 1)

    def run(self, frame, camera) -> dict:
        prog, s = self.program, self.settings
        self.fbo.use()
        for unit, name in enumerate(("position", "normal")):
            frame.textures[name].use(unit)
            prog[f"u_{name}"] = unit
        prog["u_proj"].write(camera.projection_matrix().astype("f4").T.tobytes())
        prog["u_size"] = (float(self.width), float(self.height))
        values = {"u_radius": float(s["radius"]), "u_slices": int(s["slices"]),
                  "u_steps": int(s["steps"]), "u_falloff": float(s["falloff"]),
                  "u_thickness_blend": float(s["thickness_blend"]),
                  "u_bent_normals": int(bool(s["bent_normals"])), "u_seed": int(s["seed"])}
        for name, value in values.items():
            if name in prog:
                prog[name] = value
        self.vao.render(vertices=3)
        check_debug(self.ctx, "gtao pass")
        ao = self.ao
        if s["blur"] > 0:
            ao = self.blur.run(frame, [self.ao], s["blur"])[0]
        return {"ao": ao, "bent_normal": self.bent}
