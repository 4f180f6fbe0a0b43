"""``ssao-ibl`` and ``gtao-ibl``: each AO method times the unshadowed diffuse environment term,
compared with the environment light that arrives (the ground truth's ``env.diffuse``), as
``ssdo-do`` is: AO's gain or loss against SSDO on real light."""
from ..declarations import Composite, Knob, Method, PassDecl
from ..gtao.method import PASS as GTAO_PASS
from ..ssao.method import PASS as SSAO_PASS


def _decl(ao: PassDecl) -> PassDecl:
    def build(env, settings):
        from . import IBLPass

        return IBLPass(env.ctx, env.scene, env.width, env.height, ao.build(env, settings), ao.run)

    def run(p, env):
        return p.run(env)

    inputs = tuple(dict.fromkeys(ao.inputs + ("position", "normal", "albedo", "material")))
    return PassDecl(f"{ao.name}-ibl", settings=ao.settings, inputs=inputs,
                    outputs={"ao": 1, "ao_ibl": 3}, build=build, run=run)


def _method(ao: PassDecl, knob: Knob, bench: dict) -> Method:
    return Method(f"{ao.name}-ibl", f"{ao.name.upper()} x the unshadowed diffuse environment "
                  "(image-based light)", output="ao_ibl", component="env",
                  reference="env.diffuse", passes=(_decl(ao),), visible="env.diffuse.visible.near",
                  chain="env.diffuse", uses_radius=True, needs="environment", knob=knob,
                  bench_settings=bench, composite=Composite(environment="scale", term="ao"),
                  in_all=False)


METHODS = (
    _method(SSAO_PASS, Knob("samples", (4, 16, 64)), {"samples": 16}),
    _method(GTAO_PASS, Knob("slices", (1, 4, 16)), {"slices": 4}),
)
