"""``ssgi``: ray-traced screen-space diffuse GI, compared with the ground truth's
``indirect1.diffuse`` and its screen-bound layer (no radius: its reach is ``max_distance``)."""
from ..declarations import Composite, Knob, Method, PassDecl


def _build(env, settings):
    from . import SSGIPass

    return SSGIPass(env.ctx, env.width, env.height, settings, env.scene)


def _run(p, env):
    return p.run(env.frame, env.camera, env.material_buffer, env.timer)


def _pass() -> PassDecl:
    from . import OUTPUT_CHANNELS, SSGIPass

    return PassDecl("ssgi", settings=SSGIPass.SETTINGS,
                    inputs=("position", "normal", "albedo", "material", "direct_diffuse"),
                    outputs=OUTPUT_CHANNELS, build=_build, run=_run, timers=("hiz", "ssgi"))


METHODS = (
    Method("ssgi", "ray-traced screen-space diffuse GI: cosine rays through the min-Z walk",
           output="indirect_diffuse", component="indirect1", reference="indirect1.diffuse",
           passes=(_pass(),), visible="indirect1.diffuse.visible",
           screen="indirect1.diffuse.screen", blame="indirect1.diffuse",
           sender="diffuse-direct", needs="diffuse", knob=Knob("rays", (1, 4, 16)),
           bench_scenes=("cornell", "corner-bleed"), bench_settings={"rays": 4},
           composite=Composite(add=("indirect_diffuse",)), in_all=False),
)
