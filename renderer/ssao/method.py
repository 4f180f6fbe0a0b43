"""``ssao``: the unoccluded fraction within r, compared with the ground truth's ``ao``."""
from ..declarations import Composite, Knob, Method, PassDecl


def _build(env, settings):
    from . import SSAOPass

    return SSAOPass(env.ctx, env.width, env.height, settings)


def _run(p, env):
    return {"ao": p.run(env.frame, env.camera)}


def _settings():
    from . import SSAOPass

    return SSAOPass.SETTINGS


PASS = PassDecl("ssao", settings=_settings(), inputs=("position", "normal"), outputs={"ao": 1},
                build=_build, run=_run)

METHODS = (
    Method("ssao", "screen-space ambient occlusion (cosine-weighted, marched within r)",
           output="ao", component="ao", reference="ao", passes=(PASS,), uses_radius=True,
           off_value=1.0, needs="diffuse", knob=Knob("samples", (4, 16, 64)),
           bench_scenes=("cornell", "ao-corner"), bench_settings={"samples": 16},
           composite=Composite(environment="scale", term="ao")),
)
