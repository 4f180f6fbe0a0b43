"""The render pipeline: builds only the passes a scene and a method need, runs them, reads back.

``render(scene_data, method, settings)`` is the one-shot entry point; :class:`Renderer` keeps the
GL objects of one scene for repeated renders (benchmarks time ``repeats`` after ``warmup``).

The passes come from the method registry (:mod:`renderer.registry`)::

    gbuffer [shadows] direct  <the method's passes>  composite

``shadows`` is built only when the scene has shadow-casting lights (point, spot, directional,
area, or an environment: its regions); ``all`` runs every built-in method that is ``in_all``
and applies to the scene. Outputs
(float32, top row first): ``direct``, ``composite`` (H, W, 3) always, plus every output the
method's passes declare ((H, W, 1) scalars, (H, W, 3) radiance). Settings are declared per pass;
``KEY`` sets it in every built pass that declares it (so ``radius`` is SSAO's and SSDO's r
together under ``all``), ``PASS.KEY`` in that pass only. :func:`resolve_settings` is the one place
they are resolved: a pass's ``radius`` defaults to the scene's (``scenes.method_radius``).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import numpy as np

from scenes.model import SceneData
from scenes.registry import method_radius, scene_unit_defaults

from . import context as ctxmod
from . import declarations, glsl, loop_limit, materials, registry
from .environment import has_environment
from .errors import NonFiniteError, RendererError
from .frame import GBUFFER_TEXTURES, LIGHTING_TEXTURES, Frame
from .settings import resolve
from .timing import PassTimer

FRAME_PASSES = declarations.FRAME_PASSES
#: The direct pass's settings that change its light records: they key the shadow pass too.
RECORD_SETTINGS = ("area_samples", "area_seed", "env_lights")
#: The direct pass's settings that say how far its shadow lookups reach beyond the receiver: they
#: key the shadow pass too (a tight cascade tile keeps that margin around its pixels).
REACH_SETTINGS = ("normal_offset", "pcf_radius")


@dataclass
class RenderResult:
    """What one render returns.

    outputs   name -> float32 array, top row first: (H, W, 3) radiance, (H, W, 1) scalars
    timings   pass -> {"wall_ms": median, "gpu_ms": median or None, "repeats": n}
    passes    the passes that were built, in execution order
    settings  pass -> resolved settings of that pass
    gl_info   GL_RENDERER / GL_VENDOR / GL_VERSION
    warmup_runs  how many runs were left out of the timings as warm-ups
    """

    outputs: dict
    timings: dict
    passes: list
    settings: dict
    gl_info: dict
    method: str = ""
    size: tuple = (0, 0)
    extras: dict = field(default_factory=dict)
    warmup_runs: int = 0  # untimed runs before the timed ones (Renderer.render's ``warmup``)

    def digest(self) -> str:
        """SHA-256 over every output's bytes (bit-identity checks)."""
        h = hashlib.sha256()
        for k in sorted(self.outputs):
            h.update(k.encode())
            h.update(np.ascontiguousarray(self.outputs[k]).tobytes())
        return h.hexdigest()


#: The outputs that are the camera's own view of the scene, emission and background included.
CAMERA_VIEWS = ("direct", "composite")


def hide_seen_emitters(arrays: dict, frame) -> None:
    """A scene whose integrator hides its emitters (Mitsuba's ``hide_emitters``): in the camera's
    views the emission at each pixel and the environment behind the geometry are black, as in
    Mitsuba's path tracer. Only there: the passes still read the direct texture with them, since
    a mirror shows the light it reflects, hidden or not."""
    views = [name for name in CAMERA_VIEWS if name in arrays]
    if not views:
        return
    emission = frame.read("emission")[..., :3]
    background = frame.read("normal")[..., 3] < 0.5  # the G-buffer's coverage (direct.frag)
    for name in views:
        # >= 0: an emitter whose surface reflects nothing leaves float32 rounding of +-1 ulp
        seen = np.maximum(arrays[name] - emission, 0.0)
        seen[background] = 0.0
        arrays[name] = np.ascontiguousarray(seen, dtype=np.float32)


def check_finite(arrays: dict, method: str = "") -> None:
    """Raise :class:`NonFiniteError` naming the first array holding NaN or Inf."""
    for name, arr in arrays.items():
        bad = int((~np.isfinite(arr)).sum())
        if bad:
            raise NonFiniteError(f"{name!r} of method {method!r} has {bad} non-finite values")


def _frame_settings() -> dict:
    from .direct import DirectPass
    from .shadows import ShadowPass

    return {"shadows": ShadowPass.SETTINGS, "direct": DirectPass.SETTINGS}


def methods_of(scene: SceneData, method: str) -> list:
    """The registered methods one render of ``method`` runs on ``scene``."""
    return registry.methods_of(method, scene)


def pass_names(scene: SceneData, method: str) -> list[str]:
    """The passes ``method`` needs on ``scene``, in order."""
    names = ["gbuffer"]
    if scene.has_shadow_casting_lights or has_environment(scene):
        names.append("shadows")
    names.append("direct")
    for m in methods_of(scene, method):
        names += [p.name for p in m.passes if p.name not in names]
    names.append("composite")
    return names


def _method_passes(scene: SceneData, method: str) -> dict:
    """pass name -> PassDecl of the method passes, in order."""
    out = {}
    for m in methods_of(scene, method):
        for p in m.passes:
            out.setdefault(p.name, p)
    return out


def declared_settings(scene: SceneData, method: str) -> dict:
    """pass -> SETTINGS declaration, for the passes ``method`` builds on ``scene``."""
    frame = _frame_settings()
    passes = _method_passes(scene, method)
    return {name: frame[name] if name in frame else passes[name].settings
            for name in pass_names(scene, method) if name in frame or name in passes}


def radius_passes(scene: SceneData, method: str) -> set[str]:
    """The passes whose ``radius`` is r, the scene's (a radius method's); a user method like
    one without r may name a setting ``radius`` of its own, whose default is its own."""
    return {p.name for m in methods_of(scene, method) if m.uses_radius for p in m.passes}


def resolve_settings(scene: SceneData, method: str, overrides: dict | None) -> dict:
    """pass -> resolved settings: the overrides routed and validated, a ``radius`` the user did
    not give taken from the scene, and for a scene outside the library its other lengths
    (``thickness``, ``max_distance``) from its size. The one place a method's settings are
    decided."""
    declared = declared_settings(scene, method)
    routed = split_settings(declared, overrides)
    resolved = {p: resolve(declared[p], routed[p]) for p in declared}
    scaled = scene_unit_defaults(scene.info or None, scene)
    radii = radius_passes(scene, method)
    for p, decl in declared.items():
        if "radius" in decl and "radius" not in routed[p] and p in radii:
            resolved[p]["radius"] = decl["radius"].parse(method_radius(scene.info or None, scene))
        for key, value in scaled.items():  # a user's scene: lengths from its size
            if key in decl and key not in routed[p]:
                resolved[p][key] = decl[key].parse(value)
    return resolved


def split_settings(declared: dict, overrides: dict | None) -> dict:
    """Route ``KEY`` overrides to every pass that declares KEY and ``PASS.KEY`` to that pass
    only; an unknown key is an error naming it."""
    routed = {name: {} for name in declared}
    given_as: dict[tuple, str] = {}  # (pass, key) -> the override that set it

    def route(pname, sub, key, value):
        # `stride` and `ssr.stride` are one setting: the later had won without a word
        if (pname, sub) in given_as:
            raise RendererError(f"settings {given_as[(pname, sub)]!r} and {key!r} both set "
                                f"{pname}.{sub}; give it once")
        given_as[(pname, sub)] = key
        routed[pname][sub] = value

    for key, value in (overrides or {}).items():
        if "." in key:
            pname, _, sub = key.partition(".")
            if pname not in declared or sub not in declared[pname]:
                raise RendererError(f"unknown setting {key!r} for this method and scene (known: "
                                    f"{_known(declared)})")
            route(pname, sub, key, value)
            continue
        owners = [p for p, decl in declared.items() if key in decl]
        if not owners:
            raise RendererError(f"unknown setting {key!r} for this method and scene (known: "
                                f"{_known(declared)})")
        for owner in owners:  # a shared key (radius, samples, seed...) sets every pass's copy
            route(owner, key, key, value)
    return routed


def _known(declared: dict) -> str:
    keys = sorted({k for d in declared.values() for k in d})
    return ", ".join(keys) or "none"


class Renderer:
    """GL objects of one scene at one size, for repeated renders of any method."""

    def __init__(self, scene: SceneData, width: int | None = None, height: int | None = None,
                 *, keep_static: bool = True):
        """``keep_static``: reuse what the frame passes left from one render to the next while
        their inputs are unchanged: the G-buffer, the shadow atlas while its tiles are the same,
        the direct light while its settings and atlas are (the scene and the camera are the
        renderer's own and never change, so equal inputs mean equal textures). A reused pass's
        timing is the cost of its last real run, marked ``reused``. False runs every pass every
        render (``ssgi bench``: every repeat a real measurement)."""
        self.keep_static = keep_static
        # per frame pass: (the inputs it last ran with, how often it ran with them, its cost)
        self._static: dict[str, tuple] = {}
        self._probed: set[int] = set()  # ids of the frame passes _run_static probed
        self.ctx = ctxmod.get_context()
        ctxmod.release_dead()  # those of renderers dropped meanwhile, before this one allocates
        self.scene = scene
        self.width = int(width or scene.camera.width)
        self.height = int(height or scene.camera.height)
        ctxmod.check_size(self.width, self.height)
        self.camera = scene.camera
        if (self.width, self.height) != (self.camera.width, self.camera.height):
            self.camera = replace(self.camera, width=self.width, height=self.height)
        self.material_table = materials.table(scene.materials)
        self.material_buffer = self.ctx.buffer(self.material_table.tobytes())
        self._passes: dict = {}
        self._runs = 0
        self._frame: Frame | None = None
        self._fbos: dict = {}

    # -- resources -------------------------------------------------------------------------
    def _texture(self, name: str, components: int = 4):
        t = self.ctx.texture((self.width, self.height), components, dtype="f4")
        t.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        t.repeat_x = t.repeat_y = False
        return t

    def frame(self) -> Frame:
        if self._frame is None:
            f = Frame(self.width, self.height)
            for name in GBUFFER_TEXTURES + LIGHTING_TEXTURES:
                f.textures[name] = self._texture(name)
            self.depth = self.ctx.depth_renderbuffer((self.width, self.height))
            self._fbos["gbuffer"] = self.ctx.framebuffer(
                [f.textures[n] for n in GBUFFER_TEXTURES], self.depth)
            self._frame = f
        return self._frame

    def _frame_pass(self, name: str, settings: dict):
        key = (name, tuple(sorted(settings.items())))
        if key not in self._passes:
            ctx, scene = self.ctx, self.scene
            if name == "gbuffer":
                from .gbuffer import GBufferPass
                p = GBufferPass(ctx, scene, self.material_buffer)
            elif name == "shadows":
                from .shadows import ShadowPass
                p = ShadowPass(ctx, scene, self.camera, settings, self._direct.records)
            elif name == "direct":
                from .direct import DirectPass
                p = DirectPass(ctx, scene, self.camera, self.width, self.height, settings)
            else:
                from .composite import CompositePass
                p = CompositePass(ctx, self.width, self.height)
            self._passes[key] = p
        return self._passes[key]

    def _method_pass(self, owner: str, decl, settings: dict, env):
        key = (owner, decl.name, tuple(sorted(settings.items())))
        if key not in self._passes:
            self._passes[key] = decl.build(env, settings)
        return self._passes[key]

    # -- rendering -------------------------------------------------------------------------
    def render(self, method: str, settings: dict | None = None, *, repeats: int = 1,
               warmup: int = 0, lighting: bool = True) -> RenderResult:
        """``lighting=False``: when no pass of the method reads the lighting (AO methods), skip
        shadows, direct and the composite: the method's own outputs are all a comparison reads,
        and its time never included them (:attr:`Method.output_timers`).

        ``warmup``: up to this many runs are left out of the timings, and only runs that had a
        first-time cost: the renderer's first run, or one that compiled a program (llvmpipe
        makes a shader's machine code at its first draw). A render whose programs were all
        drawn before, a knob value's new pass among them (:func:`glsl.program` shares them),
        times every run."""
        if repeats < 1 or warmup < 0:
            raise RendererError(f"repeats must be >= 1 and warmup >= 0; got {repeats}, {warmup}")
        method = registry.resolve_name(method)
        names = pass_names(self.scene, method)
        resolved = resolve_settings(self.scene, method, settings)
        if not self.scene.has_shadow_casting_lights and resolved["direct"]["env_lights"] == 0 \
                and "shadows" in names:
            names.remove("shadows")  # an unshadowed environment: no tile to render
        methods = methods_of(self.scene, method)
        if not lighting and not any(m.lit for m in methods):
            names = [n for n in names if n not in ("shadows", "direct", "composite")]
        frame = self.frame()
        outputs: dict = {}
        timer = PassTimer(self.ctx)
        env = registry.PassEnv(self.ctx, self.scene, self.camera, self.width, self.height, frame,
                               self.material_buffer, timer)
        loop_limit.arm(self.ctx)
        runs = warm = 0
        while runs - warm < repeats:
            compiled, first = glsl.compiled(), self._runs == 0
            outputs = self._run_once(names, resolved, methods, env)
            runs += 1
            self._runs += 1
            if warm < warmup and (first or glsl.compiled() != compiled):
                timer.discard()  # a warm-up: see render's docstring
                warm += 1
        # Outside debug runs too: one glGetError for the whole render (no per-pass cost), and
        # the outputs, already on the host, must be finite.
        ctxmod.check(self.ctx, f"render {method}")
        loop_limit.check(self.ctx, method)  # llvmpipe ended some invocation's loops
        channels = {o: n for m in methods for p in m.passes for o, n in p.outputs.items()}
        arrays = {name: self._read(tex, channels.get(name, 3)) for name, tex in outputs.items()}
        if self.scene.hide_emitters:
            hide_seen_emitters(arrays, frame)
        if ctxmod.debug_enabled():  # every texture a pass wrote, not only the outputs
            check_finite({**{f"frame.{k}": frame.read(k) for k in frame.textures}, **arrays},
                         method)
        else:
            check_finite(arrays, method)
        extras = {}
        direct = self._direct if "direct" in names else None
        if direct is not None and direct.env_samples is not None:
            # What the environment lights leave out: nothing of its energy, but the regions'
            # cosine falls short where a surface is partly shadowed (renderer/environment.py).
            s = direct.env_samples
            extras["environment"] = {"lights": s.count, "energy_left_over": 0.0,
                                     "cosine_error": s.cosine_error}
        return RenderResult(outputs=arrays, timings=timer.medians(), passes=names,
                            settings=resolved, gl_info=ctxmod.info(), method=method,
                            size=(self.width, self.height), extras=extras, warmup_runs=warm)

    def _run_once(self, names, resolved, methods, env) -> dict:
        ctx, frame, timer = self.ctx, env.frame, env.timer
        out = {}
        check = ctxmod.check_debug
        gbuffer = self._frame_pass("gbuffer", {})
        self._run_static("gbuffer", (), timer,
                         lambda: gbuffer.run(frame, self.camera, self._fbos["gbuffer"]))
        check(ctx, "gbuffer")
        if "direct" not in names:  # an unlit method's own outputs only (render(lighting=False))
            return self._run_methods(methods, resolved, env, out)
        shadows = None
        direct = self._frame_pass("direct", resolved["direct"])
        self._direct = direct
        if "shadows" in names:
            shadows = self._frame_pass("shadows", {**resolved["shadows"],
                                                   **{k: resolved["direct"][k] for k in
                                                      RECORD_SETTINGS + REACH_SETTINGS}})
            shadows.prepare(frame)  # first-draw costs, outside the timing (ShadowPass.prepare)
            with timer.measure("shadows", always=True) as sample:
                drawn = shadows.run(frame, reuse=self.keep_static)
                if not drawn:
                    sample.reused(*shadows.cost)
            if drawn:
                shadows.cost = timer.last["shadows"]
            check(ctx, "shadows")
        atlas = (id(shadows), shadows.drawn_version) if shadows is not None else None
        self._run_static("direct", (tuple(sorted(resolved["direct"].items())), atlas), timer,
                         lambda: direct.run(frame, shadows, self.material_buffer),
                         probe=(direct, lambda: direct.run(frame, shadows, self.material_buffer,
                                                           probe=True)))
        check(ctx, "direct")
        out["direct"] = frame.textures["direct"]
        self._run_methods(methods, resolved, env, out)
        comp = self._frame_pass("composite", {})
        with timer.measure("composite"):
            out["composite"] = comp.run(frame, out, [m.composite for m in methods])
        check(ctx, "composite")
        return out

    def _run_static(self, name: str, inputs, timer, run, probe=None) -> None:
        """``run()`` timed as ``name``; with :attr:`keep_static`, skipped when the pass last ran
        with the same ``inputs``, at the cost of a run that did not pay llvmpipe's first-draw
        costs (a program's machine code is made at its first draw): the second run's or a
        later one's, or, with ``probe`` = (the pass, a one-pixel run of it), the first's, the
        probe having run before it outside the timing. What a report records over the median
        of 5 warm runs (``python -m reports.reuse_bias``, the library's median, two runs): the
        direct pass after its probe 0.924 and 0.910, its second run 0.948 and 0.923 (0.978 and
        1.015 before the atlas had its probe); the G-buffer's second run 1.014 and 0.996, its
        first after a probe of its draws 1.143, so the G-buffer has none."""
        if probe is not None and self.keep_static and id(probe[0]) not in self._probed:
            probe[1]()
            self._probed.add(id(probe[0]))
            self._static.pop(name, None)  # the probe overwrote the outputs: run, never reuse
        last = self._static.get(name)
        same = last is not None and last[0] == inputs
        clean = 1 if probe is not None else 2  # runs with these inputs before one is clean
        with timer.measure(name, always=True) as sample:
            if self.keep_static and same and last[1] >= clean:
                sample.reused(*last[2])
                return
            run()
        self._static[name] = (inputs, last[1] + 1 if same else 1, timer.last[name])

    def frame_changed(self) -> None:
        """The frame's textures were written outside :meth:`render` (a test's stand-in light):
        the next render runs every frame pass again."""
        self._static.clear()

    def _run_methods(self, methods, resolved, env, out: dict) -> dict:
        for m in methods:
            for decl in m.passes:
                p = self._method_pass(m.name, decl, resolved[decl.name], env)
                if decl.timers is None:
                    with env.timer.measure(decl.name):
                        res = decl.run(p, env)
                else:  # the pass times its own stages
                    res = decl.run(p, env)
                ctxmod.check_debug(self.ctx, decl.name)
                out.update(res)
        return out

    def _read(self, tex, channels: int) -> np.ndarray:
        data = np.frombuffer(tex.read(), dtype=np.float32)
        data = data.reshape(self.height, self.width, tex.components)[::-1]
        keep = 1 if channels == 1 or tex.components == 1 else 3
        return np.ascontiguousarray(data[..., :keep], dtype=np.float32)


#: Renderers kept for :func:`renderer_for`: a report compares every method of a scene, then
#: its knob values, one scene after the other; two cover a scene and the next one.
KEEP_RENDERERS = 2
_renderers: list = []


def renderer_for(scene_data: SceneData, width: int | None = None,
                 height: int | None = None) -> Renderer:
    """A :class:`Renderer` of this scene at this size, reused while it is among the last
    KEEP_RENDERERS asked for (its passes, shaders and shadow maps are built once)."""
    size = (int(width or scene_data.camera.width), int(height or scene_data.camera.height))
    for r in _renderers:
        if r.scene is scene_data and (r.width, r.height) == size:
            _renderers.remove(r)
            _renderers.append(r)
            return r
    r = Renderer(scene_data, *size)
    _renderers.append(r)
    del _renderers[:-KEEP_RENDERERS]
    ctxmod.release_dead()  # the evicted renderer's textures, buffers and programs
    return r


def forget_renderers() -> None:
    """Drop the kept renderers: their passes were built from the GLSL as it was (``ssgi
    compare --watch`` calls this before each run, so an edited shader is compiled again)."""
    _renderers.clear()
    ctxmod.release_dead()


def render(scene_data: SceneData, method: str, settings: dict | None = None, *,
           repeats: int = 1, warmup: int = 0, width: int | None = None,
           height: int | None = None, lighting: bool = True) -> RenderResult:
    """Render ``scene_data`` with ``method`` (see the module docstring and
    :meth:`Renderer.render` for ``lighting``)."""
    return renderer_for(scene_data, width, height).render(method, settings, repeats=repeats,
                                                          warmup=warmup, lighting=lighting)
