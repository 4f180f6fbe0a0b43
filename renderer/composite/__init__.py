"""The composite: direct light plus each method's terms, as the methods declare them
(:class:`renderer.registry.Composite`).

The environment term inside ``direct`` is shadowed by the environment lights. A method that
estimates its visibility replaces it: ``scale`` puts a scalar output (AO) times the unshadowed
term in its place (AO x image-based light), ``replace`` swaps it for a radiance output (SSDO's
directional occlusion). When several methods run (``all``), a
per-direction estimate supersedes a scalar one. Every ``add`` output is added.
"""
from __future__ import annotations

from pathlib import Path

from .. import glsl
from ..context import check_debug
from ..errors import RendererError

HERE = Path(__file__).parent
MAX_ADD = 4  # radiance terms added in one composite
ENV_MODES = {None: 0, "scale": 1, "replace": 2}


def defines() -> dict:
    return {"MAX_ADD": MAX_ADD, "ENV_KEEP": ENV_MODES[None], "ENV_SCALE": ENV_MODES["scale"],
            "ENV_REPLACE": ENV_MODES["replace"]}


def plan(composites) -> tuple[str | None, str | None, list[str]]:
    """(environment mode, its term, the added outputs) of several methods' declarations."""
    mode, term, add = None, None, []
    for c in composites:
        if c.environment is not None and ENV_MODES[c.environment] > ENV_MODES[mode]:
            mode, term = c.environment, c.term
        add += [a for a in c.add if a not in add]
    if len(add) > MAX_ADD:
        raise RendererError(f"a composite adds at most {MAX_ADD} terms; got {len(add)}")
    return mode, term, add


class CompositePass:
    name = "composite"

    def __init__(self, ctx, width, height):
        self.ctx = ctx
        self.program = glsl.program(ctx, HERE, fragment="composite.frag", defines=defines())
        self.vao = ctx.vertex_array(self.program, [])
        self.out = ctx.texture((width, height), 4, dtype="f4")
        self.fbo = ctx.framebuffer([self.out])

    def run(self, frame, outputs: dict, composites):
        mode, term, add = plan(composites)
        prog = self.program
        self.fbo.use()
        direct = frame.textures["direct"]
        direct.use(0)
        frame.textures["environment"].use(1)
        (outputs[term] if term else direct).use(2)
        frame.textures["environment_open"].use(3)
        prog["u_direct"], prog["u_environment"], prog["u_env_term"] = 0, 1, 2
        prog["u_environment_open"] = 3
        units = []
        for i in range(MAX_ADD):
            (outputs[add[i]] if i < len(add) else direct).use(4 + i)
            units.append(4 + i)
        prog["u_add"].value = units
        prog["u_add_count"] = len(add)
        prog["u_env_mode"] = ENV_MODES[mode]
        self.vao.render(vertices=3)
        check_debug(self.ctx, "composite pass")
        return self.out
