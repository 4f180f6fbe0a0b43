"""What SSAO and SSDO share: their settings, the seeded sample sequence, the uniforms."""
from __future__ import annotations

import numpy as np

from scenes.registry import DEFAULT_RADIUS

from . import frame as frame_mod
from . import materials
from .settings import Setting

MAX_SAMPLES = 256


def common_settings() -> tuple[Setting, ...]:
    return (
        Setting("radius", DEFAULT_RADIUS, float, lo=1e-6,
                doc="world-space sampling radius r (default: the scene's, scenes.method_radius)"),
        Setting("samples", 32, int, lo=1, hi=MAX_SAMPLES, doc="hemisphere directions per pixel"),
        Setting("steps", 8, int, lo=1, hi=64, doc="march steps per direction within r"),
        # Not SSR's `thickness` (scene units): a separate key, so that one --set under
        # `--method all` never means two things.
        Setting("thickness_r", 1.0, float, lo=1e-6, doc="assumed occluder thickness, units of r"),
        Setting("bias", 1e-3, float, lo=0.0, hi=0.5, doc="behind-surface tolerance, "
                "relative to depth"),
        Setting("seed", 0, int, lo=0, hi=2**31 - 1, doc="seed of the sample pattern"),
        Setting("blur", 1, int, lo=0, hi=8, doc="edge-aware blur radius in pixels (0: off)"),
    )


def defines() -> dict:
    return {**materials.defines(), **frame_mod.defines(), "MAX_SAMPLES": MAX_SAMPLES}


def sequence(samples: int, seed: int) -> np.ndarray:
    """(MAX_SAMPLES, 2) float32: ``samples`` stratified points in [0,1)^2 (a jittered
    1-D stratification in u1 and a random permutation of strata in u2), seeded."""
    rng = np.random.default_rng(seed)
    u1 = (np.arange(samples) + rng.random(samples)) / samples
    u2 = (rng.permutation(samples) + rng.random(samples)) / samples
    out = np.zeros((MAX_SAMPLES, 2), np.float32)
    out[:samples, 0], out[:samples, 1] = u1, u2
    return out


def set_uniforms(prog, camera, width, height, settings) -> None:
    prog["u_proj"].write(camera.projection_matrix().astype(np.float32).T.tobytes())
    prog["u_size"] = (float(width), float(height))
    prog["u_radius"] = float(settings["radius"])
    prog["u_thickness"] = float(settings["thickness_r"])
    prog["u_bias"] = float(settings["bias"])
    prog["u_samples"] = int(settings["samples"])
    prog["u_steps"] = int(settings["steps"])
    prog["u_seed"] = int(settings["seed"])
    prog["u_sequence"].write(sequence(int(settings["samples"]), int(settings["seed"])).tobytes())
