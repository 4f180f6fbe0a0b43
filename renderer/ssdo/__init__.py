"""SSDO (Ritschel et al. 2009, GAMES202 lecture 9): the SSAO sampling and march; an occluded
direction's pixel q is a sender whose direct diffuse radiance L_q (``direct_diffuse``) comes
back to p; unoccluded directions take environment light.

``indirect_diffuse`` is compared with the ground truth's ``indirect1.diffuse`` (one diffuse
bounce at p from secondary vertices lit by direct light only, radiance towards the camera).
Estimators (``estimator``):

* ``direction`` (default): with cosine-weighted directions the Monte-Carlo estimate of
  int f_r L(q) cos dw over the occluded directions is (1/N) sum (f_r cos / pdf) L_q, counting a
  sender only when p lies in front of its surface (L_q leaves q's front side). It is what the
  ground truth integrates, restricted to senders found in screen space within r. For a
  Lambertian lobe f_r cos / pdf is the albedo rho in every direction (Ritschel's
  rho * (1/N) sum L_q); plastic's, roughplastic's and principled's diffuse lobes are evaluated
  per direction (on rough-plastic the albedo weight left the algorithm term's mean at 8.5 % of
  the screen-bound layer, the lobe's own 7.1 %: tests/renderer/test_ssao_ssdo.py).
* ``patch``: Ritschel's form, each sender a patch of area pi r^2 / N with cosines at both ends
  and 1/d^2 falloff (d^2 clamped at (min_distance * r)^2): rho/pi * sum L_q A cos_s cos_r / d^2
  (a lobe that is not Lambertian: its f_r cos_r towards q in place of rho cos_r / pi).

``environment_visible``: the environment term (constant or envmap) with SSDO's directional
visibility within r, compared with the ground truth's ``env.diffuse`` (method ``ssdo-do``) and
used by the composite in place of the direct pass's term. ``env_directions`` chooses how:

* ``0``: Ritschel's estimator, rho * (1/N) sum over the unoccluded cosine directions of
  L_env(d) (a lobe that is not Lambertian: its f_r cos / pdf per direction in place of rho).
  Unbiased, but a small bright source (a sun of a few degrees) is almost never among N cosine
  directions: the estimate misses it, and flickers when it does not.
* ``N > 0`` (default 32): the environment's N regions (:func:`renderer.environment.
  light_samples`, cut mostly by energy) are marched instead, and their visibility within r is
  applied to the exact irradiance as a ratio: rho E(n) / pi * sum(E_k cos_k V_k) /
  sum(E_k cos_k). A sun gets regions of its own, so its occlusion is found every time.
"""
from __future__ import annotations

from pathlib import Path

from .. import environment, glsl, materials, screen
from ..environment import Environment
from ..context import check_debug
from ..settings import Setting, declare

HERE = Path(__file__).parent
ESTIMATORS = {"direction": 0, "patch": 1}
#: The environment term the shader is built for: none (no environment emitter), the cosine
#: directions' radiance (env_directions 0), or the regions' visibility ratio.
ENV_MODES = {"none": 0, "directions": 1, "regions": 2}
MAX_ENV_DIRECTIONS = 256  # marches per pixel for the environment term at most


class SSDOPass:
    name = "ssdo"
    SETTINGS = declare(
        *screen.common_settings(),
        Setting("estimator", "direction", str, choices=tuple(ESTIMATORS),
                doc="sender weighting: per-direction MC estimate or Ritschel's patch form"),
        Setting("min_distance", 0.1, float, lo=1e-4, hi=1.0,
                doc="patch estimator: distance clamp, units of r"),
        Setting("env_directions", 32, int, lo=0, hi=MAX_ENV_DIRECTIONS,
                doc="environment term: 0 takes L_env of the cosine directions (Ritschel); N "
                    "marches the environment's N regions (cut mostly by energy)"),
    )

    def __init__(self, ctx, width, height, settings, scene):
        self.ctx, self.width, self.height, self.settings = ctx, width, height, settings
        self._env = Environment(scene)
        self._env_textures = self._env.textures(ctx)
        n = int(settings["env_directions"]) if self._env.present else 0
        self._samples = environment.light_samples(self._env, n) if n else None
        self._direction_count = n
        # The environment term and the estimator are fixed per pass, so the others are compiled
        # out: a branch never taken inside the march loop still cost SSDO 12 % here.
        env_mode = (ENV_MODES["none"] if not self._env.present else
                    ENV_MODES["regions"] if n else ENV_MODES["directions"])
        defines = {**screen.defines(), **environment.defines(),
                   **materials.kind_defines(scene.materials),
                   **{f"ESTIMATOR_{k.upper()}": v for k, v in ESTIMATORS.items()},
                   **{f"SSDO_ENV_{k.upper()}": v for k, v in ENV_MODES.items()},
                   "SSDO_ENV_MODE": env_mode,
                   "SSDO_ESTIMATOR": ESTIMATORS[settings["estimator"]],
                   "ROUGH_TABLE_BINDING": materials.ROUGH_TABLE_BINDING}
        # roughplastic's transmittance tables, for the receiver's diffuse reflectance
        self.rough_buffer = ctx.buffer(materials.rough_tables(scene.materials).tobytes())
        self.program = glsl.program(ctx, HERE, fragment="ssdo.frag", defines=defines)
        self.vao = ctx.vertex_array(self.program, [])
        self.indirect = ctx.texture((width, height), 4, dtype="f4")
        self.environment = ctx.texture((width, height), 4, dtype="f4")
        self.fbo = ctx.framebuffer([self.indirect, self.environment])
        from ..denoise import Blur
        # Without an environment its term is 0 everywhere, and so would be its blur.
        self._blur_environment = env_mode != ENV_MODES["none"]
        self.blur = Blur(ctx, width, height, 2 if self._blur_environment else 1)
        self._directions = None

    def run(self, frame, camera, material_buffer=None):
        prog = self.program
        self.fbo.use()
        names = ("position", "normal", "albedo", "material", "direct_diffuse")
        glsl.use_frame_textures(prog, frame, names)
        if material_buffer is not None:
            material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
        self.rough_buffer.bind_to_storage_buffer(materials.ROUGH_TABLE_BINDING)
        screen.set_uniforms(prog, camera, self.width, self.height, self.settings)
        if self._directions is None:  # view space: the camera's
            self._directions = self.ctx.buffer(
                environment.direction_table(self._samples, camera.view_matrix()).tobytes())
        self._directions.bind_to_storage_buffer(environment.ENV_DIRECTION_BINDING)
        if self._env.present:
            if self._direction_count:
                prog["u_env_directions"] = self._direction_count
            for i, tex in enumerate(self._env_textures):
                tex.use(len(names) + i)
            self._env.set_uniforms(prog, camera.view_matrix(), len(names), len(names) + 1)
        if "u_min_distance" in prog:  # the patch estimator's
            prog["u_min_distance"] = float(self.settings["min_distance"])
        self.vao.render(vertices=3)
        check_debug(self.ctx, "ssdo pass")
        ind, env = self.indirect, self.environment
        if self.settings["blur"] > 0 and self._blur_environment:
            ind, env = self.blur.run(frame, [ind, env], self.settings["blur"])
        elif self.settings["blur"] > 0:
            ind = self.blur.run(frame, [ind], self.settings["blur"])[0]
        return {"indirect_diffuse": ind, "environment_visible": env}
