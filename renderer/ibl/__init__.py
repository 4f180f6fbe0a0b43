"""AO x image-based light: the everyday use of ambient occlusion, as a method of its own.

A real-time renderer that has AO but no shadowed environment light multiplies the unshadowed
diffuse environment term (reflectance x irradiance / pi) by AO. :class:`IBLPass` wraps an AO
pass (SSAO, GTAO) and writes ``ao_ibl`` = AO x that term, which the ground truth's
``env.diffuse`` (the environment light that actually arrives) judges, beside SSDO's
directional occlusion (``ssdo-do``) on the same reference. The wrapped pass's ``ao`` is an
output too, so the composite scales the environment as for the AO method itself.
"""
from __future__ import annotations

from pathlib import Path

from .. import environment, glsl, materials
from .. import frame as frame_mod
from ..context import check_debug
from ..environment import Environment

HERE = Path(__file__).parent
INPUTS = ("position", "normal", "albedo", "material")


class IBLPass:
    def __init__(self, ctx, scene, width, height, ao_pass, ao_run):
        self.ctx, self.ao_pass, self.ao_run = ctx, ao_pass, ao_run
        self.environment = Environment(scene)
        self.env_textures = self.environment.textures(ctx)
        self.rough_buffer = ctx.buffer(materials.rough_tables(scene.materials).tobytes())
        defines = {**materials.defines(), **materials.kind_defines(scene.materials),
                   **frame_mod.defines(), **environment.defines(),
                   "ROUGH_TABLE_BINDING": materials.ROUGH_TABLE_BINDING}
        self.program = glsl.program(ctx, HERE, fragment="ibl.frag", defines=defines)
        self.vao = ctx.vertex_array(self.program, [])
        self.out = ctx.texture((width, height), 4, dtype="f4")
        self.out.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo = ctx.framebuffer([self.out])

    def run(self, env) -> dict:
        ao = self.ao_run(self.ao_pass, env)["ao"]
        prog = self.program
        self.fbo.use()
        env.material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
        self.rough_buffer.bind_to_storage_buffer(materials.ROUGH_TABLE_BINDING)
        glsl.use_frame_textures(prog, env.frame, INPUTS)
        ao.use(len(INPUTS))
        prog["u_ao"] = len(INPUTS)
        unit = len(INPUTS) + 1
        for i, tex in enumerate(self.env_textures):
            tex.use(unit + i)
        self.environment.set_uniforms(prog, env.camera.view_matrix(), unit, unit + 1)
        self.vao.render(vertices=3)
        check_debug(self.ctx, "ibl pass")
        return {"ao": ao, "ao_ibl": self.out}
