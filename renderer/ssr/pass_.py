"""The SSR pass: what the pipeline calls for ``ssr-linear`` and ``ssr-hiz``."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import frame as _frame
from .. import materials
from ..context import check_debug
from ..errors import RendererError
from ..glsl import compute
from ..hiz import HiZ
from ..settings import Setting, declare, resolve
from . import tracers
from .tracers import SSR_BIG, SSR_HIZ_UNIT, SSR_QUADS_UNIT, TRACERS

HERE = Path(__file__).parent
LOCAL_SIZE = 8  # compute work-group edge
# ssr.comp's texture units (inputs) and image units (outputs); these, LOCAL_SIZE and the
# tracers' defines are injected under the same names.
SSR_POSITION_UNIT = 2
SSR_NORMAL_UNIT = 3
SSR_ALBEDO_UNIT = 4
SSR_MATERIAL_UNIT = 5
SSR_DIRECT_DIFFUSE_UNIT = 6
SSR_SPECULAR_IMAGE = 0
SSR_HIT_IMAGE = 1
SSR_ITERATIONS_IMAGE = 2
SSR_FIRST_HIT_IMAGE = 3
_INPUTS = {"position": SSR_POSITION_UNIT, "normal": SSR_NORMAL_UNIT, "albedo": SSR_ALBEDO_UNIT,
           "material": SSR_MATERIAL_UNIT, "direct_diffuse": SSR_DIRECT_DIFFUSE_UNIT}
_OUTPUTS = {"specular_indirect": SSR_SPECULAR_IMAGE, "hit_mask": SSR_HIT_IMAGE,
            "iterations": SSR_ITERATIONS_IMAGE}
# Depths beyond far * HIT_DEPTH_SCALE (between far and the background's depth) are never hit.
HIT_DEPTH_SCALE = 0.5 * (1.0 + _frame.BACKGROUND_DEPTH_SCALE)

SETTINGS = declare(
    Setting("rays", 4, int, lo=1, hi=1024, doc="GGX rays per pixel (mirror pixels trace one)"),
    Setting("thickness", 0.05, float, lo=0.0,
            doc="a depth sample d occludes the ray over [d, d + thickness] (scene units)"),
    Setting("infinite_thickness", False, bool, doc="every sample occludes all depths behind it"),
    Setting("max_distance", 100.0, float, lo=1e-6, doc="longest ray, view-space units"),
    Setting("start_offset", 2.0, float, lo=0.0, hi=1e4,
            doc="origin pushed along the normal by this many pixel footprints at its depth"),
    Setting("stride", 1, int, lo=1, hi=256,
            doc="linear march: pixels per sample (1: every pixel crossed, exact)"),
    Setting("jitter", 1.0, float, lo=0.0, hi=1.0,
            doc="linear march, stride > 1: random offset of the first sample, in strides"),
    Setting("max_steps", 16384, int, lo=1, hi=1 << 20,
            doc="linear march: most samples per ray (a ray crosses at most w + h pixels)"),
    Setting("start_level", 0, int, lo=0, hi=15, doc="min-Z walk: pyramid level it starts at"),
    Setting("max_iterations", 16384, int, lo=1, hi=1 << 20,
            doc="min-Z walk: most iterations (at most one depth fetch each) per ray"),
    Setting("pyramid", "rg", str, choices=tracers.PYRAMIDS,
            doc="min-Z walk: what it reads, rg (one cell per fetch) or quads (4 children's "
                "rounded bounds per fetch: the same hits unless max_iterations cuts a walk "
                "short, about a quarter fewer fetches, slower on llvmpipe)"),
    Setting("edge_fade", 0.0, float, lo=0.0, hi=0.5,
            doc="hits within this fraction of the frame's edge fade out (0: off)"),
    Setting("distance_fade", 0.0, float, lo=0.0, hi=1.0,
            doc="hits in the last fraction of max_distance fade out (0: off)"),
    Setting("backface_reject", True, bool, doc="drop hits whose normal faces along the ray"),
    Setting("seed", 0, int, lo=0, hi=2 ** 31 - 1, doc="random sequence of the GGX samples"),
)


def _bindings() -> dict:
    return {"SSR_POSITION_UNIT": SSR_POSITION_UNIT, "SSR_NORMAL_UNIT": SSR_NORMAL_UNIT,
            "SSR_ALBEDO_UNIT": SSR_ALBEDO_UNIT, "SSR_MATERIAL_UNIT": SSR_MATERIAL_UNIT,
            "SSR_DIRECT_DIFFUSE_UNIT": SSR_DIRECT_DIFFUSE_UNIT,
            "SSR_SPECULAR_IMAGE": SSR_SPECULAR_IMAGE, "SSR_HIT_IMAGE": SSR_HIT_IMAGE,
            "SSR_ITERATIONS_IMAGE": SSR_ITERATIONS_IMAGE,
            "SSR_FIRST_HIT_IMAGE": SSR_FIRST_HIT_IMAGE}


def traced_pixels(material: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixels ``ssr.comp`` traces, from (H, W, 4) ``material`` and ``normal``
    arrays (``Frame.read``): covered, with the glossy lobe bit (``renderer.frame.LOBE_GLOSSY``),
    seen from the front. The same test as ssr.comp's ``glossy``; a pixel outside it is black."""
    lobes = np.floor(np.asarray(material)[..., 1] + 0.5).astype(int)
    return ((np.asarray(normal)[..., 3] > 0.5) & ((lobes & _frame.LOBE_GLOSSY) != 0)
            & (np.asarray(material)[..., 2] < 0.5))


class SSRPass:
    """Screen-space reflections with the linear march (``tracer="linear"``) or the min-Z walk
    (``tracer="hiz"``). ``run`` returns ``specular_indirect`` (RGBA32F), ``hit_mask`` and
    ``iterations`` (R32F) textures owned by the pass."""

    SETTINGS = SETTINGS

    def __init__(self, ctx, width: int, height: int, tracer: str = "hiz",
                 settings: dict | None = None, *, debug: bool = False):
        if tracer not in TRACERS:
            raise RendererError(f"SSR tracer must be one of {', '.join(TRACERS)}; got {tracer!r}")
        self.ctx, self.width, self.height, self.tracer = ctx, int(width), int(height), tracer
        self.settings = resolve(SETTINGS, settings)
        self.hiz = HiZ(ctx, width, height, quads=self.settings["pyramid"] == "quads")
        self.shader = compute(ctx, HERE, "ssr.comp", self._defines(debug))
        self.outputs = {"specular_indirect": self._tex(4), "hit_mask": self._tex(1),
                        "iterations": self._tex(1)}
        # debug=True: the first traced ray's hit pixel (x, y, hit flag) per pixel, not an output.
        self.debug = bool(debug)
        self.first_hit = self._tex(4) if debug else None

    def _defines(self, debug: bool) -> dict:
        """The shader's ``#define``s (the harness's counting pass adds its counters to them)."""
        return {"LOCAL_SIZE": LOCAL_SIZE, **_frame.defines(), **materials.defines(),
                **tracers.defines(self.settings["pyramid"]), **_bindings(),
                "SSR_TRACER": TRACERS[self.tracer], "SSR_DEBUG": bool(debug)}

    def _tex(self, components: int):
        t = self.ctx.texture((self.width, self.height), components, dtype="f4")
        t.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        return t

    def _uniforms(self, camera) -> None:
        s, sh = self.settings, self.shader
        proj = camera.projection_matrix()
        values = {
            "u_size": (self.width, self.height), "u_top": self.hiz.levels - 1,
            "u_thickness": SSR_BIG if s["infinite_thickness"] else float(s["thickness"]),
            "u_max_hit": float(camera.far * HIT_DEPTH_SCALE),
            "u_proj": tuple(np.asarray(proj, np.float32).T.ravel()),
            "u_near": float(camera.near),
            # footprint of one pixel at depth 1: 2 tan(fov_y / 2) / height
            "u_footprint": float(2.0 / (proj[1, 1] * self.height)),
            "u_rays": int(s["rays"]),
            "u_max_distance": float(s["max_distance"]),
            "u_start_offset": float(s["start_offset"]), "u_stride": int(s["stride"]),
            "u_jitter": float(s["jitter"]), "u_max_steps": int(s["max_steps"]),
            "u_start_level": int(s["start_level"]), "u_max_iterations": int(s["max_iterations"]),
            "u_edge_fade": float(s["edge_fade"]), "u_distance_fade": float(s["distance_fade"]),
            "u_backface": int(bool(s["backface_reject"])), "u_seed": int(s["seed"]),
        }
        for name, value in values.items():
            if name in sh:
                sh[name] = value
        for name, unit in (("hiz", SSR_HIZ_UNIT), ("quads", SSR_QUADS_UNIT), *_INPUTS.items()):
            if f"u_{name}" in sh:
                sh[f"u_{name}"] = unit

    def run(self, frame, camera, material_buffer, timer=None) -> dict:
        """Trace every glossy pixel of ``frame``; ``timer`` (a PassTimer) gets ``hiz`` and
        ``ssr-<tracer>`` samples. The returned textures are the pass's own (reused per run)."""
        if timer is None:
            from ..timing import PassTimer
            timer = PassTimer(self.ctx, enabled=False)
        if (frame.width, frame.height) != (self.width, self.height):
            raise RendererError(f"SSR pass is {self.width}x{self.height}; frame is "
                                f"{frame.width}x{frame.height}")
        tex = frame.textures
        with timer.measure("hiz"):
            self.hiz.build_from_position(tex["position"], hit_limit=camera.far * HIT_DEPTH_SCALE)
        with timer.measure(f"ssr-{self.tracer}"):
            self._uniforms(camera)
            material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
            tracers.bind(self.hiz)
            for name, unit in _INPUTS.items():
                tex[name].use(unit)
            for name, unit in _OUTPUTS.items():
                self.outputs[name].bind_to_image(unit, read=False, write=True)
            if self.debug:
                self.first_hit.bind_to_image(SSR_FIRST_HIT_IMAGE, read=False, write=True)
            groups = (math.ceil(self.width / LOCAL_SIZE), math.ceil(self.height / LOCAL_SIZE))
            self.shader.run(*groups)
            self.ctx.memory_barrier()
        check_debug(self.ctx, f"ssr {self.tracer}")
        return dict(self.outputs)

    def release(self) -> None:
        self.hiz.release()  # the shader is glsl's, shared with other passes of the same text
        for t in (*self.outputs.values(), self.first_hit):
            if t is not None:
                t.release()
