"""Edge-aware blur shared by SSAO and SSDO (``blur`` setting: radius in pixels, 0 = off)."""
from __future__ import annotations

from pathlib import Path

from .. import glsl
from ..context import check_debug

HERE = Path(__file__).parent
NORMAL_COS = 0.95  # taps on surfaces turned by more than ~18 degrees are left out
PLANE = 0.01  # taps farther than 1 % of the depth from the centre's tangent plane are left out


class Blur:
    def __init__(self, ctx, width, height, count: int):
        self.ctx, self.count = ctx, count
        self.program = glsl.program(ctx, HERE, fragment="blur.frag", defines={
            "BLUR_TEXTURES": count, "BLUR_NORMAL_COS": NORMAL_COS, "BLUR_PLANE": PLANE})
        self.vao = ctx.vertex_array(self.program, [])
        self.out = [ctx.texture((width, height), 4, dtype="f4") for _ in range(count)]
        self.fbo = ctx.framebuffer(self.out)

    def run(self, frame, sources, radius: int):
        prog = self.program
        self.fbo.use()
        frame.textures["position"].use(0)
        frame.textures["normal"].use(1)
        prog["u_position"], prog["u_normal"] = 0, 1
        for i, tex in enumerate(sources):
            tex.use(2 + i)
            prog[f"u_src{i}"] = 2 + i
        prog["u_radius"] = int(radius)
        self.vao.render(vertices=3)
        check_debug(self.ctx, "blur")
        return self.out
