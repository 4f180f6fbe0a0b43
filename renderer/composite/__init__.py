"""The composite: direct light plus each method's terms.

* ``direct``: direct.
* ``ssao``: direct with the environment term scaled by ``ao`` (delta/area light is already
  shadowed; AO only occludes the environment).
* ``ssdo`` / ``all``: direct - environment + environment_visible + indirect_diffuse (+ SSR).
* ``ssr-*``: direct + specular_indirect.
"""
from __future__ import annotations

from pathlib import Path

from .. import glsl
from ..context import check_debug

HERE = Path(__file__).parent
INPUTS = ("direct", "environment", "ao", "environment_visible", "indirect_diffuse",
          "specular_indirect")


class CompositePass:
    name = "composite"

    def __init__(self, ctx, width, height):
        self.ctx = ctx
        self.program = glsl.program(ctx, HERE, fragment="composite.frag")
        self.vao = ctx.vertex_array(self.program, [])
        self.out = ctx.texture((width, height), 4, dtype="f4")
        self.fbo = ctx.framebuffer([self.out])

    def run(self, terms: dict, method: str):
        prog = self.program
        self.fbo.use()
        fallback = terms["direct"]
        for unit, name in enumerate(INPUTS):
            terms.get(name, fallback).use(unit)
            if f"u_{name}" in prog:
                prog[f"u_{name}"] = unit
        prog["u_use_ao"] = int("ao" in terms)
        prog["u_use_ssdo"] = int("indirect_diffuse" in terms)
        prog["u_use_ssr"] = int("specular_indirect" in terms)
        self.vao.render(vertices=3)
        check_debug(self.ctx, "composite pass")
        return self.out
