"""``gtao``: horizon-based AO in slices with the analytic inner integral, compared with the
ground truth's ``ao`` at the same r, as ``ssao`` is."""
from ..declarations import Composite, Knob, Method, PassDecl


def _build(env, settings):
    from . import GTAOPass

    return GTAOPass(env.ctx, env.width, env.height, settings)


def _run(p, env):
    return p.run(env.frame, env.camera)


def _settings():
    from . import GTAOPass

    return GTAOPass.SETTINGS


PASS = PassDecl("gtao", settings=_settings(), inputs=("position", "normal"),
                outputs={"ao": 1, "bent_normal": 3}, build=_build, run=_run)

METHODS = (
    Method("gtao", "ground-truth-based AO: horizons in slices, the cosine integral in closed form",
           output="ao", component="ao", reference="ao", passes=(PASS,), uses_radius=True,
           off_value=1.0, needs="diffuse", knob=Knob("slices", (1, 4, 16)),
           bench_scenes=("cornell", "ao-corner"), bench_settings={"slices": 4},
           composite=Composite(environment="scale", term="ao"), in_all=False),
)
