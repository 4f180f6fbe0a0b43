"""What a pass and a method declare (:mod:`renderer.registry` collects them).

Plain data: a method folder's ``method.py`` and a user's spec (:mod:`renderer.usermethod`) build
these, and nothing here imports GL.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from .frame import LIGHTING_TEXTURES

#: The passes every render starts with, before the methods' own (the shadow maps only where a
#: light casts shadows).
FRAME_PASSES = ("gbuffer", "shadows", "direct")


@dataclass(frozen=True)
class PassEnv:
    """What a method pass is built and run with."""

    ctx: object
    scene: object  # scenes.model.SceneData
    camera: object  # scenes.model.Camera at the render size
    width: int
    height: int
    frame: object  # renderer.frame.Frame
    material_buffer: object
    timer: object  # renderer.timing.PassTimer


@dataclass(frozen=True)
class PassDecl:
    """One pass. ``outputs``: name -> channels kept on read-back (1 scalar, 3 radiance).
    ``timers``: the labels its run records in the pass timer; None: the pipeline times the whole
    run under ``name``."""

    name: str
    settings: Mapping
    inputs: tuple[str, ...]
    outputs: Mapping[str, int]
    build: Callable  # (PassEnv, resolved settings) -> pass object
    run: Callable  # (pass object, PassEnv) -> {output name: texture}
    timers: tuple[str, ...] | None = None

    @property
    def timer_labels(self) -> tuple[str, ...]:
        return self.timers if self.timers is not None else (self.name,)


@dataclass(frozen=True)
class Composite:
    """How a method's outputs enter the composite image (direct light plus the method's terms).

    ``environment``: None keeps the direct pass's unshadowed environment term; ``"scale"``
    multiplies it by the scalar output ``term`` (AO); ``"replace"`` swaps it for the radiance
    output ``term`` (directional occlusion). ``add``: radiance outputs added."""

    environment: str | None = None
    term: str | None = None
    add: tuple[str, ...] = ()


@dataclass(frozen=True)
class Knob:
    """A method's main cost setting and the values a report times it at."""

    name: str
    values: tuple


@dataclass(frozen=True)
class Method:
    name: str
    description: str
    output: str  # the renderer output compared
    component: str  # the ground-truth component rendered for it
    reference: str  # the component's layer the output approximates
    passes: tuple[PassDecl, ...] = ()
    visible: str | None = None  # the part of the reference a screen-space method can see
    screen: str | None = None  # the screen-bound layer: the best this screen allows
    blame: str | None = None  # the layer prefix whose parts explain the error (senders)
    #: the budget chain's layer prefix when there is no sender blame: environment methods,
    #: whose chain runs through the occluders' layers (``env.diffuse.near`` ...)
    chain: str | None = None
    uses_radius: bool = False  # gathers within the scene's radius r (the ground truth's split)
    off_value: float = 0.0  # the output with the effect switched off (a broken output)
    sender: str | None = None  # sender model of the screen-bound layer (SENDER_MODELS)
    needs: str | None = None  # NEEDS: the materials a scene must have for it to apply
    knob: Knob | None = None
    bench_scenes: tuple[str, ...] = ()  # first: per-pass timings; all: equal-error points
    bench_settings: Mapping = field(default_factory=dict)
    composite: Composite = field(default_factory=Composite)
    in_all: bool = True
    origin: str = "built-in"  # or the user spec's path / entry point
    like: str | None = None  # a user method: the built-in whose comparison it shares
    spec_path: str | None = None  # a user method: its method.toml (reloading it replaces it)

    @property
    def lit(self) -> bool:
        """Whether its passes read the lighting (so its time includes shadows and direct)."""
        return self.output == "direct" or any(
            t in LIGHTING_TEXTURES for p in self.passes for t in p.inputs)

    @property
    def output_timers(self) -> tuple[str, ...]:
        """The timed passes the compared output depends on: the method's time is theirs, as
        Mitsuba's is that of the one component it renders (AO reads no lighting; SSDO and SSR
        gather direct light, so shadows and direct count)."""
        frame = FRAME_PASSES if self.lit else FRAME_PASSES[:1]
        return frame + tuple(label for p in self.passes for label in p.timer_labels)

    def seconds_of(self, timings: Mapping) -> float:
        """Median seconds of the output's passes in a render's ``timings``."""
        wanted = self.output_timers
        return sum(t["wall_ms"] for name, t in timings.items() if name in wanted) / 1e3

    def output_channels(self) -> int:
        for p in self.passes:
            if self.output in p.outputs:
                return p.outputs[self.output]
        return 3  # direct

    def applies_to(self, scene) -> bool:
        if self.needs == "diffuse":
            return any(m.has_diffuse for m in scene.materials)
        if self.needs == "glossy":
            return bool(scene.has_glossy)
        if self.needs == "environment":
            return any(m.has_diffuse for m in scene.materials) and bool(
                scene.emitters_of("constant") or scene.emitters_of("envmap"))
        return True
