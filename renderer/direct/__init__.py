"""The direct pass: emission + shadowed direct light from every emitter, Mitsuba's BSDFs.

Writes ``direct`` (what Mitsuba's ``direct`` component computes), ``direct_diffuse`` (the
diffuse lobe's share of it, environment light included: what a pixel sends to its neighbours in
SSDO and SSR), ``environment`` (the environment's term as ``direct`` holds it, shadowed) and
``environment_open`` (the same term unshadowed).

Environment light (``constant`` and ``envmap``, renderer/environment.py): the exact unshadowed
term (diffuse: reflectance x irradiance map / pi; glossy: Fresnel reflectance x the radiance
from the mirror direction) times a shadow ratio from ``env_lights`` shadow-mapped regions
(renderer/environment.py): sum(E_k cos_k V_k) / sum(E_k cos_k) for the diffuse lobe, the same
with the glossy lobe's f cos as weight for the glossy one. ``env_lights = 0`` leaves it unshadowed. Methods that
estimate the environment's visibility themselves (SSAO, SSDO) swap the shadowed term for theirs
in the composite.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes.model import FLOAT32_EPSILON, SceneData

from .. import frame as frame_mod
from .. import environment, glsl, lights, materials
from ..context import check_debug
from ..environment import Environment
from ..settings import Setting, declare

HERE = Path(__file__).parent
OUTPUTS = ("direct", "direct_diffuse", "environment", "environment_open")
LIGHT_BINDING, TILE_BINDING = 1, 2
LIGHT_VEC4 = 4
#: A shadow lookup's bias is at least this many float32 steps of its distance to the light
#: (direct.frag): the atlas's stored distance and the receiver's recomputed one each round once,
#: through transforms of their own. Two end grazing's acne 1 mm above its floor (mean bias
#: -0.027 -> -0.0023 at 128x128, as with 8 or 128); four already lift hard-depth-range's contact
#: shadows, whose directional light sits 5,000 units out (relMSE 1.7e-4 -> 0.016).
DEPTH_ROUNDING_STEPS = 2.0


def defines() -> dict:
    return {**materials.defines(), **frame_mod.defines(), **lights.defines(), **environment.defines(),
            "LIGHT_BINDING": LIGHT_BINDING, "TILE_BINDING": TILE_BINDING,
            "ROUGH_TABLE_BINDING": materials.ROUGH_TABLE_BINDING,
            "DEPTH_ROUNDING_STEPS": DEPTH_ROUNDING_STEPS, "FLOAT32_EPSILON": FLOAT32_EPSILON}


class DirectPass:
    name = "direct"
    SETTINGS = declare(
        Setting("area_samples", 16, int, lo=1, hi=256,
                doc="shadowed point samples per area emitter"),
        Setting("area_seed", 0, int, lo=0, doc="seed of the area-light sample positions",
                uniform=False),  # numpy's generator takes any size
        Setting("env_lights", 64, int, lo=0, hi=environment.MAX_LIGHTS,
                doc="shadow-mapped regions the environment is cut into (mostly by energy) "
                    "(0: unshadowed environment light)"),
        Setting("env_pcf_taps", 1, int, lo=1, hi=8,
                doc="PCF taps per axis of each environment light (their sum is already soft)"),
        Setting("pcf_radius", 1.0, float, lo=0.0, hi=16.0, doc="PCF footprint half-width, texels"),
        Setting("pcf_taps", 3, int, lo=1, hi=8, doc="PCF taps per axis (bilinear each)"),
        # Environment regions use neither: their lookups compare each texel with the receiver's
        # own plane (receiver-plane depth bias; renderer/direct/direct.frag).
        Setting("normal_offset", 1.5, float, lo=0.0, hi=16.0,
                doc="delta lights: receiver offset along the normal, texels * sin(theta)"),
        Setting("slope_bias", 1.0, float, lo=0.0, hi=16.0,
                doc="delta lights: depth bias, texels * tan(theta)"),
        Setting("constant_bias", 0.5, float, lo=0.0, hi=16.0, doc="depth bias, texels"),
    )

    def __init__(self, ctx, scene: SceneData, camera, width: int, height: int, settings: dict,
                 records=None):
        self.ctx, self.scene, self.camera, self.settings = ctx, scene, camera, settings
        self.environment = Environment(scene)
        n_env = int(settings["env_lights"]) if self.environment.present else 0
        self.env_samples = environment.light_samples(self.environment, n_env) if n_env else None
        self.records = records if records is not None else lights.build(
            scene, settings["area_samples"], settings["area_seed"], self.env_samples)
        self.env_textures = self.environment.textures(ctx)
        self.program = glsl.program(ctx, HERE, fragment="direct.frag",
                                   defines={**defines(), **materials.kind_defines(scene.materials),
                                            **lights.kind_defines(self.records)})
        self.vao = ctx.vertex_array(self.program, [])
        self.light_buffer = None
        self._tile_version = 0
        self.tile_buffer = None
        self._fbo = None

    def _tables(self, shadows):
        view = self.camera.view_matrix()
        rec = np.zeros((max(len(self.records), 1), LIGHT_VEC4, 4), np.float32)
        for i, r in enumerate(self.records):
            pos = view[:3, :3] @ r.position + view[:3, 3]
            d = view[:3, :3] @ r.direction
            first = shadows.first_tile[i] if shadows else 0
            count = shadows.tile_count[i] if shadows else 0
            rec[i, 0] = (*pos, r.kind)
            rec[i, 1] = (*d, first)
            rec[i, 2] = (*r.color, count)
            rec[i, 3] = (r.cos_cutoff, r.cutoff, r.inv_transition, r.cos_beam)
        tiles = shadows.tile_table(self.camera) if shadows else np.zeros((1, 10, 4), np.float32)
        return rec, tiles

    def run(self, frame, shadows, material_buffer, *, probe: bool = False) -> None:
        """``probe``: clear the outputs and shade one pixel (llvmpipe's first-draw costs, paid
        outside a timed run; see ``Renderer._run_static``)."""
        ctx, prog = self.ctx, self.program
        if self.light_buffer is None:
            rec, tiles = self._tables(shadows)
            self.light_buffer = ctx.buffer(rec.tobytes())
            self.tile_buffer = ctx.buffer(tiles.tobytes())
            self.rough_buffer = ctx.buffer(materials.rough_tables(self.scene.materials).tobytes())
            self.dummy_atlas = ctx.texture((1, 1), 1, np.full(1, 3e38, np.float32).tobytes(),
                                           dtype="f4")
            self._fbo = ctx.framebuffer([frame.textures[n] for n in OUTPUTS])
        # A shadow pass rebuilt with other settings restarts its version count: key the tile
        # and light tables on the pass object too, or a reused direct pass reads a new atlas
        # through the old tile layout. Its tile count may differ too (other cascades).
        version = (id(shadows), getattr(shadows, "version", 0)) if shadows else (None, 0)
        if version != self._tile_version:
            rec, tiles = self._tables(shadows)
            for buf, data in ((self.light_buffer, rec), (self.tile_buffer, tiles)):
                if buf.size != data.nbytes:
                    buf.orphan(data.nbytes)
                buf.write(data.tobytes())
            self._tile_version = version
        self._fbo.use()
        material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
        self.light_buffer.bind_to_storage_buffer(LIGHT_BINDING)
        self.tile_buffer.bind_to_storage_buffer(TILE_BINDING)
        self.rough_buffer.bind_to_storage_buffer(materials.ROUGH_TABLE_BINDING)
        glsl.use_frame_textures(prog, frame, frame_mod.GBUFFER_TEXTURES)
        atlas = shadows.atlas if shadows else self.dummy_atlas
        atlas.use(len(frame_mod.GBUFFER_TEXTURES))
        glsl.set_kept(prog, "u_atlas", len(frame_mod.GBUFFER_TEXTURES))
        prog["u_light_count"] = len(self.records)
        if "u_view_to_world" in prog:
            inv = np.linalg.inv(self.camera.view_matrix())[:3, :3]
            prog["u_view_to_world"].write(inv.astype(np.float32).T.tobytes())
        unit = len(frame_mod.GBUFFER_TEXTURES) + 1
        for i, tex in enumerate(self.env_textures):
            tex.use(unit + i)
        self.environment.set_uniforms(prog, self.camera.view_matrix(), unit, unit + 1)
        p = self.camera.projection_matrix()
        prog["u_tan_half"] = (1.0 / p[0, 0], 1.0 / p[1, 1])
        for key in ("normal_offset", "slope_bias", "constant_bias", "pcf_radius"):
            glsl.set_kept(prog, f"u_{key}", float(self.settings[key]))
        glsl.set_kept(prog, "u_pcf_taps", int(self.settings["pcf_taps"]))
        glsl.set_kept(prog, "u_env_pcf_taps", int(self.settings["env_pcf_taps"]))
        if not probe:
            self.vao.render(vertices=3)
        else:
            full = self._fbo.viewport
            self._fbo.clear()
            self._fbo.viewport = (0, 0, 1, 1)
            self.vao.render(vertices=3)
            self._fbo.viewport = full
        check_debug(ctx, "direct pass")
