"""``ssr-linear`` and ``ssr-hiz``: mirror and GGX reflections traced through the depth buffer
with the linear march or the min-Z walk, compared with the ground truth's ``indirect1.glossy``.
SSR has no radius: its reach is ``max_distance``."""
from ..declarations import Composite, Knob, Method, PassDecl
from .pass_ import SETTINGS

OUTPUTS = {"specular_indirect": 3, "hit_mask": 1, "iterations": 1}


def _pass(tracer: str) -> PassDecl:
    def build(env, settings):
        from .pass_ import SSRPass

        return SSRPass(env.ctx, env.width, env.height, tracer=tracer, settings=settings)

    def run(p, env):
        return p.run(env.frame, env.camera, env.material_buffer, env.timer)

    return PassDecl("ssr", settings=SETTINGS,
                    inputs=("position", "normal", "albedo", "material", "direct_diffuse"),
                    outputs=OUTPUTS, build=build, run=run, timers=("hiz", f"ssr-{tracer}"))


def _method(name: str, tracer: str, knob: Knob, settings: dict, in_all: bool) -> Method:
    return Method(name, f"screen-space reflections, {tracer} tracer",
                  output="specular_indirect", component="indirect1",
                  reference="indirect1.glossy", passes=(_pass(tracer),),
                  visible="indirect1.glossy.visible", screen="indirect1.glossy.screen",
                  blame="indirect1.glossy", sender="diffuse-direct", needs="glossy", knob=knob,
                  bench_scenes=("mirror-floor", "glossy-ramp"), bench_settings=settings,
                  composite=Composite(add=("specular_indirect",)), in_all=in_all)


METHODS = (
    # `all` traces with the walk; the march is the exact baseline it is measured against.
    _method("ssr-linear", "linear", Knob("stride", (1, 4, 16)), {"stride": 1}, in_all=False),
    _method("ssr-hiz", "hiz", Knob("rays", (1, 4, 16)), {}, in_all=True),
)
