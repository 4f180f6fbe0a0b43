"""``ssdo``: one diffuse bounce from senders found on screen within r, compared with the
ground truth's ``indirect1.diffuse``; ``ssdo-do``: the same pass's directional occlusion (the
environment light of the directions no occluder blocks within r), compared with the ground
truth's ``env.diffuse``. Both enter the composite."""
from ..declarations import Composite, Knob, Method, PassDecl


def _build(env, settings):
    from . import SSDOPass

    return SSDOPass(env.ctx, env.width, env.height, settings, env.scene)


def _run(p, env):
    return p.run(env.frame, env.camera, env.material_buffer)


def _settings():
    from . import SSDOPass

    return SSDOPass.SETTINGS


PASS = PassDecl("ssdo", settings=_settings(),
                inputs=("position", "normal", "albedo", "material", "direct_diffuse"),
                outputs={"indirect_diffuse": 3, "environment_visible": 3}, build=_build, run=_run)

METHODS = (
    Method("ssdo", "screen-space directional occlusion: one diffuse bounce within r",
           output="indirect_diffuse", component="indirect1", reference="indirect1.diffuse",
           passes=(PASS,), visible="indirect1.diffuse.visible.near",
           screen="indirect1.diffuse.screen.near", blame="indirect1.diffuse", uses_radius=True,
           sender="diffuse-direct", needs="diffuse", knob=Knob("samples", (4, 16, 64)),
           bench_scenes=("cornell", "corner-bleed"), bench_settings={"samples": 16},
           composite=Composite(environment="replace", term="environment_visible",
                               add=("indirect_diffuse",))),
    Method("ssdo-do", "SSDO's directional occlusion: environment light of the directions left "
           "open within r", output="environment_visible", component="env",
           reference="env.diffuse", passes=(PASS,), visible="env.diffuse.visible.near",
           chain="env.diffuse", uses_radius=True, needs="environment",
           # its term is marched over the environment's regions, whatever `samples` is
           knob=Knob("env_directions", (8, 32, 128)), bench_settings={"samples": 16},
           composite=Composite(environment="replace", term="environment_visible",
                               add=("indirect_diffuse",)), in_all=False),
)
