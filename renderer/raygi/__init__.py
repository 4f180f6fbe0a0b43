"""Screen-space ray-traced diffuse GI (``ssgi``): cosine-distributed rays per pixel traced
through the min-Z pyramid with SSR's walk (``renderer/ssr/trace.glsl``, shared), each hit shaded
with the hit pixel's diffuse direct light (the screen-bound layer's sender model). Compared with
the ground truth's ``indirect1.diffuse``; unlike SSDO it has no radius: its reach is
``max_distance``. ``blur`` is an edge-aware spatial denoise; it trades noise for bias (a sweep
over it shows both, ``ssgi sweep SCENE --method ssgi --param blur=0,1,2``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import frame as frame_mod
from .. import materials
from ..context import check_debug
from ..glsl import compute
from ..hiz import HiZ
from ..settings import Setting, declare
from ..ssr import tracers
from ..ssr.pass_ import HIT_DEPTH_SCALE

HERE = Path(__file__).parent
LOCAL_SIZE = 8  # compute work-group edge
# ssgi.comp's texture units (inputs; the pyramid is at tracers.SSR_HIZ_UNIT) and image units
# (outputs): defined here, injected as defines of the same names.
SSGI_POSITION_UNIT = 2
SSGI_NORMAL_UNIT = 3
SSGI_ALBEDO_UNIT = 4
SSGI_MATERIAL_UNIT = 5
SSGI_DIRECT_DIFFUSE_UNIT = 6
SSGI_INDIRECT_IMAGE = 0
SSGI_HIT_IMAGE = 1
SSGI_ITERATIONS_IMAGE = 2
SSGI_TRACED_IMAGE = 3
_INPUTS = {"position": SSGI_POSITION_UNIT, "normal": SSGI_NORMAL_UNIT,
           "albedo": SSGI_ALBEDO_UNIT, "material": SSGI_MATERIAL_UNIT,
           "direct_diffuse": SSGI_DIRECT_DIFFUSE_UNIT}
_OUTPUTS = {"indirect_diffuse": SSGI_INDIRECT_IMAGE, "hit_mask": SSGI_HIT_IMAGE,
            "iterations": SSGI_ITERATIONS_IMAGE, "traced": SSGI_TRACED_IMAGE}
OUTPUT_CHANNELS = {"indirect_diffuse": 3, "hit_mask": 1, "iterations": 1, "traced": 1}


def defines(pyramid: str = "rg") -> dict:
    """ssgi.comp's ``#define``s, its walk reading ``pyramid`` (``tracers.PYRAMIDS``)."""
    return {"LOCAL_SIZE": LOCAL_SIZE, **frame_mod.defines(), **materials.defines(),
            **tracers.defines(pyramid), "SSR_TRACER": tracers.TRACERS["hiz"],
            "SSGI_POSITION_UNIT": SSGI_POSITION_UNIT, "SSGI_NORMAL_UNIT": SSGI_NORMAL_UNIT,
            "SSGI_ALBEDO_UNIT": SSGI_ALBEDO_UNIT, "SSGI_MATERIAL_UNIT": SSGI_MATERIAL_UNIT,
            "SSGI_DIRECT_DIFFUSE_UNIT": SSGI_DIRECT_DIFFUSE_UNIT,
            "SSGI_INDIRECT_IMAGE": SSGI_INDIRECT_IMAGE, "SSGI_HIT_IMAGE": SSGI_HIT_IMAGE,
            "SSGI_ITERATIONS_IMAGE": SSGI_ITERATIONS_IMAGE,
            "SSGI_TRACED_IMAGE": SSGI_TRACED_IMAGE}


class SSGIPass:
    name = "ssgi"
    SETTINGS = declare(
        Setting("rays", 4, int, lo=1, hi=1024, doc="cosine-distributed rays per pixel"),
        Setting("thickness", 0.05, float, lo=0.0,
                doc="a depth sample d occludes a ray over [d, d + thickness] (scene units)"),
        Setting("infinite_thickness", False, bool, doc="every sample occludes all depths behind it"),
        Setting("max_distance", 100.0, float, lo=1e-6, doc="longest ray, view-space units"),
        Setting("start_offset", 2.0, float, lo=0.0, hi=1e4,
                doc="origin pushed along the normal by this many pixel footprints at its depth"),
        Setting("start_level", 0, int, lo=0, hi=15, doc="min-Z walk: pyramid level it starts at"),
        Setting("max_iterations", 16384, int, lo=1, hi=1 << 20,
                doc="min-Z walk: most iterations (at most one depth fetch each) per ray"),
        Setting("pyramid", "rg", str, choices=tracers.PYRAMIDS,
                doc="min-Z walk: what it reads, as SSR's setting of the same name"),
        Setting("seed", 0, int, lo=0, hi=2 ** 31 - 1, doc="random sequence of the directions"),
        Setting("blur", 1, int, lo=0, hi=8, doc="edge-aware blur radius in pixels (0: off)"),
    )

    def __init__(self, ctx, width: int, height: int, settings: dict, scene):
        self.ctx, self.width, self.height, self.settings = ctx, int(width), int(height), settings
        self.hiz = HiZ(ctx, width, height, quads=settings["pyramid"] == "quads")
        # roughplastic's transmittance tables, for the receiver's diffuse reflectance
        self.rough_buffer = ctx.buffer(materials.rough_tables(scene.materials).tobytes())
        self.shader = compute(ctx, HERE, "ssgi.comp", {
            **defines(settings["pyramid"]), **materials.kind_defines(scene.materials),
            "ROUGH_TABLE_BINDING": materials.ROUGH_TABLE_BINDING})
        self.outputs = {}
        for name in _OUTPUTS:
            t = ctx.texture((width, height), 4 if OUTPUT_CHANNELS[name] == 3 else 1, dtype="f4")
            t.filter = (ctx.NEAREST, ctx.NEAREST)
            self.outputs[name] = t
        from ..denoise import Blur
        self.blur = Blur(ctx, width, height, 1)

    def run(self, frame, camera, material_buffer, timer) -> dict:
        s, sh, tex = self.settings, self.shader, frame.textures
        with timer.measure("hiz"):
            self.hiz.build_from_position(tex["position"], hit_limit=camera.far * HIT_DEPTH_SCALE)
        with timer.measure("ssgi"):
            proj = camera.projection_matrix()
            values = {
                "u_size": (self.width, self.height), "u_top": self.hiz.levels - 1,
                "u_thickness": tracers.SSR_BIG if s["infinite_thickness"] else float(s["thickness"]),
                "u_max_hit": float(camera.far * HIT_DEPTH_SCALE),
                "u_proj": tuple(np.asarray(proj, np.float32).T.ravel()),
                "u_near": float(camera.near),
                "u_footprint": float(2.0 / (proj[1, 1] * self.height)),
                "u_rays": int(s["rays"]), "u_max_distance": float(s["max_distance"]),
                "u_start_offset": float(s["start_offset"]), "u_start_level": int(s["start_level"]),
                "u_max_iterations": int(s["max_iterations"]), "u_seed": int(s["seed"]),
            }
            for name, value in values.items():
                if name in sh:
                    sh[name] = value
            material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
            self.rough_buffer.bind_to_storage_buffer(materials.ROUGH_TABLE_BINDING)
            tracers.bind(self.hiz)
            for name, unit in _INPUTS.items():
                tex[name].use(unit)
            for name, unit in _OUTPUTS.items():
                self.outputs[name].bind_to_image(unit, read=False, write=True)
            sh.run(math.ceil(self.width / LOCAL_SIZE), math.ceil(self.height / LOCAL_SIZE))
            self.ctx.memory_barrier()
            out = dict(self.outputs)
            if s["blur"] > 0:
                out["indirect_diffuse"] = self.blur.run(frame, [out["indirect_diffuse"]],
                                                        s["blur"])[0]
        check_debug(self.ctx, "ssgi")
        return out
