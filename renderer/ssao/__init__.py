"""SSAO: cosine-weighted hemisphere directions about the normal (the side the camera sees),
each marched in ``steps`` jittered points up to the radius r and depth-compared in screen space
against the surface seen at the sample's pixel (its tangent plane, within a thickness). Output
``ao``: the fraction of unoccluded directions, the estimator of the ground truth's ``ao``
component (the cosine-weighted fraction of directions with no hit within r) at the same r.
Background pixels are 0 like the ground truth. Deterministic: the sample sequence and the
per-pixel rotations come from ``seed``. An edge-aware blur (``blur`` pixels, renderer/denoise)
averages neighbouring pixels' independent rotations on the same surface.
"""
from __future__ import annotations

from pathlib import Path

from .. import glsl, screen
from ..context import check_debug
from ..settings import declare

HERE = Path(__file__).parent


class SSAOPass:
    name = "ssao"
    SETTINGS = declare(*screen.common_settings())

    def __init__(self, ctx, width, height, settings):
        self.ctx, self.width, self.height, self.settings = ctx, width, height, settings
        self.program = glsl.program(ctx, HERE, fragment="ssao.frag", defines=screen.defines())
        self.vao = ctx.vertex_array(self.program, [])
        self.out = ctx.texture((width, height), 4, dtype="f4")
        self.out.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo = ctx.framebuffer([self.out])
        from ..denoise import Blur
        self.blur = Blur(ctx, width, height, 1)

    def run(self, frame, camera):
        prog = self.program
        self.fbo.use()
        for unit, name in enumerate(("position", "normal")):
            frame.textures[name].use(unit)
            prog[f"u_{name}"] = unit
        screen.set_uniforms(prog, camera, self.width, self.height, self.settings)
        self.vao.render(vertices=3)
        check_debug(self.ctx, "ssao pass")
        if self.settings["blur"] > 0:
            return self.blur.run(frame, [self.out], self.settings["blur"])[0]
        return self.out
