"""The render pipeline: builds only the passes a scene and a method need, runs them, reads back.

``render(scene_data, method, settings)`` is the one-shot entry point; :class:`Renderer` keeps the
GL objects of one scene for repeated renders (benchmarks time ``repeats`` after ``warmup``).

Methods and the passes they build::

    direct      gbuffer [shadows] direct composite
    ssao        gbuffer [shadows] direct ssao composite
    ssdo        gbuffer [shadows] direct ssdo composite
    ssr-linear  gbuffer [shadows] direct [ssr] composite     (ssr only if the scene is glossy)
    ssr-hiz     same, with the min-Z pyramid tracer
    all         gbuffer [shadows] direct ssao ssdo [ssr] composite

``shadows`` is built only when the scene has shadow-casting lights (point, spot, directional,
area). Outputs (float32, top row first): ``direct``, ``composite`` (H, W, 3) always; ``ao``
(H, W, 1) from ssao; ``indirect_diffuse`` and ``environment_visible`` (H, W, 3) from ssdo;
``specular_indirect`` (H, W, 3) plus SSR's own extras (``hit_mask``, ``iterations``, first
channel, (H, W, 1)) from ssr. Settings are declared per pass (``SETTINGS``); ``KEY`` sets it in
every built pass that declares it (so ``radius`` is SSAO's and SSDO's r together under
``all``), ``PASS.KEY`` in that pass only. SSAO/SSDO ``radius`` defaults to the scene's
ground-truth radius (SceneInfo.method_params) when the scene is built in.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np

from scenes.model import SceneData

from . import context as ctxmod
from . import materials
from .errors import NonFiniteError, RendererError
from .frame import GBUFFER_TEXTURES, LIGHTING_TEXTURES, Frame
from .settings import resolve
from .timing import PassTimer

METHODS = ("direct", "ssao", "ssdo", "ssr-linear", "ssr-hiz", "all")
SSR_TRACERS = {"ssr-linear": "linear", "ssr-hiz": "hiz"}


@dataclass
class RenderResult:
    """What one render returns.

    outputs   name -> float32 array, top row first: (H, W, 3) radiance, (H, W, 1) scalars
    timings   pass -> {"wall_ms": median, "gpu_ms": median or None, "repeats": n}
    passes    the passes that were built, in execution order
    settings  pass -> resolved settings of that pass
    gl_info   GL_RENDERER / GL_VENDOR / GL_VERSION
    """

    outputs: dict
    timings: dict
    passes: list
    settings: dict
    gl_info: dict
    method: str = ""
    size: tuple = (0, 0)
    extras: dict = field(default_factory=dict)

    def digest(self) -> str:
        """SHA-256 over every output's bytes (bit-identity checks)."""
        h = hashlib.sha256()
        for k in sorted(self.outputs):
            h.update(k.encode())
            h.update(np.ascontiguousarray(self.outputs[k]).tobytes())
        return h.hexdigest()


def check_finite(arrays: dict, method: str = "") -> None:
    """Raise :class:`NonFiniteError` naming the first array holding NaN or Inf."""
    for name, arr in arrays.items():
        bad = int((~np.isfinite(arr)).sum())
        if bad:
            raise NonFiniteError(f"{name!r} of method {method!r} has {bad} non-finite values")


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise RendererError(f"unknown method {method!r} (known: {', '.join(METHODS)})")


def pass_names(scene: SceneData, method: str) -> list[str]:
    """The passes ``method`` needs on ``scene``, in order."""
    _check_method(method)
    names = ["gbuffer"]
    if scene.has_shadow_casting_lights:
        names.append("shadows")
    names.append("direct")
    if method in ("ssao", "all"):
        names.append("ssao")
    if method in ("ssdo", "all"):
        names.append("ssdo")
    if (method in SSR_TRACERS or method == "all") and scene.has_glossy:
        names.append("ssr")
    names.append("composite")
    return names


def _ssr_class():
    try:
        from .ssr import SSRPass
    except ImportError as exc:
        raise RendererError(f"the SSR pass (renderer.ssr.SSRPass) is not available: {exc}") from None
    return SSRPass


def declared_settings(scene: SceneData, method: str) -> dict:
    """pass -> SETTINGS declaration, for the passes ``method`` builds on ``scene``."""
    from .direct import DirectPass
    from .shadows import ShadowPass
    from .ssao import SSAOPass
    from .ssdo import SSDOPass

    table = {"shadows": ShadowPass.SETTINGS, "direct": DirectPass.SETTINGS,
             "ssao": SSAOPass.SETTINGS, "ssdo": SSDOPass.SETTINGS}
    out = {}
    for name in pass_names(scene, method):
        if name == "ssr":
            out[name] = _ssr_class().SETTINGS
        elif name in table:
            out[name] = table[name]
    return out


def split_settings(declared: dict, overrides: dict | None) -> dict:
    """Route ``KEY`` overrides to every pass that declares KEY and ``PASS.KEY`` to that pass
    only; an unknown key is an error naming it."""
    routed = {name: {} for name in declared}
    for key, value in (overrides or {}).items():
        if "." in key:
            pname, _, sub = key.partition(".")
            if pname not in declared or sub not in declared[pname]:
                raise RendererError(f"unknown setting {key!r} for this method and scene (known: "
                                    f"{_known(declared)})")
            routed[pname][sub] = value
            continue
        owners = [p for p, decl in declared.items() if key in decl]
        if not owners:
            raise RendererError(f"unknown setting {key!r} for this method and scene (known: "
                                f"{_known(declared)})")
        for owner in owners:  # a shared key (radius, samples, seed...) sets every pass's copy
            routed[owner][key] = value
    return routed


def _known(declared: dict) -> str:
    keys = sorted({k for d in declared.values() for k in d})
    return ", ".join(keys) or "none"


class Renderer:
    """GL objects of one scene at one size, for repeated renders of any method."""

    def __init__(self, scene: SceneData, width: int | None = None, height: int | None = None):
        self.ctx = ctxmod.get_context()
        self.scene = scene
        self.width = int(width or scene.camera.width)
        self.height = int(height or scene.camera.height)
        ctxmod.check_size(self.width, self.height)
        self.camera = scene.camera
        if (self.width, self.height) != (self.camera.width, self.camera.height):
            from dataclasses import replace
            self.camera = replace(self.camera, width=self.width, height=self.height)
        self.material_table = materials.table(scene.materials)
        self.material_buffer = self.ctx.buffer(self.material_table.tobytes())
        self._passes: dict = {}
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

    def _pass(self, name: str, settings: dict):
        key = (name, tuple(sorted(settings.items())))
        if key in self._passes:
            return self._passes[key]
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
        elif name == "ssao":
            from .ssao import SSAOPass
            p = SSAOPass(ctx, self.width, self.height, settings, self._default_radius())
        elif name == "ssdo":
            from .ssdo import SSDOPass
            p = SSDOPass(ctx, self.width, self.height, settings, self._default_radius())
        elif name == "composite":
            from .composite import CompositePass
            p = CompositePass(ctx, self.width, self.height)
        else:
            raise RendererError(f"no pass named {name!r}")
        self._passes[key] = p
        return p

    def _default_radius(self) -> float | None:
        """The scene's ground-truth AO/SSDO radius (SceneInfo.method_params) if it is built in."""
        return scene_radius(self.scene)

    # -- rendering -------------------------------------------------------------------------
    def render(self, method: str, settings: dict | None = None, *, repeats: int = 1,
               warmup: int = 0) -> RenderResult:
        _check_method(method)
        if repeats < 1 or warmup < 0:
            raise RendererError(f"repeats must be >= 1 and warmup >= 0; got {repeats}, {warmup}")
        names = pass_names(self.scene, method)
        declared = declared_settings(self.scene, method)
        routed = split_settings(declared, settings)
        resolved = {p: resolve(declared[p], routed[p]) for p in declared}
        radius = scene_radius(self.scene)
        for p in ("ssao", "ssdo"):
            if p in resolved and "radius" not in routed[p] and radius is not None:
                resolved[p]["radius"] = float(radius)
        frame = self.frame()
        ssr = None
        if "ssr" in names:
            ssr = self._ssr(method, routed["ssr"])
            resolved["ssr"] = dict(getattr(ssr, "settings", resolve(declared["ssr"], routed["ssr"])))
        outputs: dict = {}
        timer = PassTimer(self.ctx)
        for i in range(warmup + repeats):
            timer.enabled = i >= warmup
            outputs = self._run_once(names, resolved, frame, timer, ssr, method)
        # Outside debug runs too: one glGetError for the whole render (no per-pass cost), and
        # the outputs, already on the host, must be finite.
        ctxmod.check(self.ctx, f"render {method}")
        arrays = {name: self._read(tex, name) for name, tex in outputs.items()}
        if ctxmod.debug_enabled():  # every texture a pass wrote, not only the outputs
            check_finite({**{f"frame.{k}": frame.read(k) for k in frame.textures}, **arrays},
                         method)
        else:
            check_finite(arrays, method)
        return RenderResult(outputs=arrays, timings=timer.medians(), passes=names,
                            settings=resolved, gl_info=ctxmod.info(), method=method,
                            size=(self.width, self.height))

    def _ssr(self, method, overrides):
        cls = _ssr_class()
        key = ("ssr", SSR_TRACERS.get(method, "hiz"), tuple(sorted(overrides.items())))
        if key not in self._passes:
            self._passes[key] = cls(self.ctx, self.width, self.height,
                                    tracer=SSR_TRACERS.get(method, "hiz"), settings=overrides)
        return self._passes[key]

    def _run_once(self, names, resolved, frame, timer, ssr, method) -> dict:
        ctx = self.ctx
        out = {}
        check = ctxmod.check_debug
        with timer.measure("gbuffer"):
            self._pass("gbuffer", {}).run(frame, self.camera, self._fbos["gbuffer"])
        check(ctx, "gbuffer")
        shadows = None
        direct = self._pass("direct", resolved["direct"])
        self._direct = direct
        if "shadows" in names:
            shadows = self._pass("shadows", {**resolved["shadows"],
                                             **{k: resolved["direct"][k] for k in
                                                ("area_samples", "area_seed")}})
            with timer.measure("shadows"):
                shadows.run(frame)
            check(ctx, "shadows")
        with timer.measure("direct"):
            direct.run(frame, shadows, self.material_buffer)
        check(ctx, "direct")
        out["direct"] = frame.textures["direct"]
        terms = {"direct": frame.textures["direct"], "environment": frame.textures["environment"]}
        if "ssao" in names:
            p = self._pass("ssao", resolved["ssao"])
            with timer.measure("ssao"):
                out["ao"] = p.run(frame, self.camera)
            check(ctx, "ssao")
            terms["ao"] = out["ao"]
        if "ssdo" in names:
            p = self._pass("ssdo", resolved["ssdo"])
            with timer.measure("ssdo"):
                res = p.run(frame, self.camera, self.scene, self.material_buffer)
            check(ctx, "ssdo")
            out.update(res)
            terms.update(res)
        if ssr is not None:
            res = ssr.run(frame, self.camera, self.material_buffer, timer)
            check(ctx, "ssr")
            out.update(res)
            terms["specular_indirect"] = res["specular_indirect"]
        comp = self._pass("composite", {})
        with timer.measure("composite"):
            out["composite"] = comp.run(terms, method)
        check(ctx, "composite")
        return out

    def _read(self, tex, name: str) -> np.ndarray:
        data = np.frombuffer(tex.read(), dtype=np.float32)
        data = data.reshape(self.height, self.width, tex.components)[::-1]
        keep = 1 if name in SCALAR_OUTPUTS or tex.components == 1 else 3
        return np.ascontiguousarray(data[..., :keep], dtype=np.float32)


SCALAR_OUTPUTS = ("ao", "hit_mask", "iterations")


def scene_radius(scene: SceneData) -> float | None:
    from pathlib import Path

    from scenes import SCENES

    info = (scene.info or {}).get("method_params", {})
    if "radius" in info:
        return float(info["radius"])
    for s in SCENES:
        if Path(scene.source).resolve() == s.path.resolve():
            return s.method_params.get("radius")
    return None


def render(scene_data: SceneData, method: str, settings: dict | None = None, *,
           repeats: int = 1, warmup: int = 0, width: int | None = None,
           height: int | None = None) -> RenderResult:
    """Render ``scene_data`` with ``method`` (see the module docstring)."""
    return Renderer(scene_data, width, height).render(method, settings, repeats=repeats,
                                                      warmup=warmup)
