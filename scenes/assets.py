"""Textures the built-in scenes reference, generated deterministically.

The files are committed next to the scenes (Mitsuba reads them by path); ``python -m
scenes.assets`` writes them again and ``tests/scenes`` checks that the committed files hold
exactly what this code generates.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from . import atomic

TEXTURE_DIR = Path(__file__).parent / "builtin" / "textures"

ROUGHNESS_MIN, ROUGHNESS_MAX = 0.02, 0.6  # GGX alpha at the ramp's left and right ends
BUMP_PERIODS = 6  # bumps per texture edge
BUMP_SLOPE = 0.35  # maximum tangent-space slope of the height field


def roughness_ramp(width: int = 256, height: int = 4) -> np.ndarray:
    """Single-channel GGX alpha, linear in u from ROUGHNESS_MIN to ROUGHNESS_MAX."""
    u = (np.arange(width) + 0.5) / width
    alpha = ROUGHNESS_MIN + (ROUGHNESS_MAX - ROUGHNESS_MIN) * u
    return np.repeat(alpha[None, :, None], height, axis=0).astype(np.float32)


def bumps_normal(size: int = 256) -> np.ndarray:
    """Tangent-space normal map of h = sin(ku) sin(kv), encoded as (n + 1) / 2 like Mitsuba."""
    k = 2.0 * np.pi * BUMP_PERIODS
    x = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(x, x, indexing="xy")
    amp = BUMP_SLOPE / k
    dh_du = amp * k * np.cos(k * u) * np.sin(k * v)
    dh_dv = amp * k * np.sin(k * u) * np.cos(k * v)
    n = np.stack([-dh_du, -dh_dv, np.ones_like(u)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return ((n + 1.0) * 0.5).astype(np.float32)


GENERATORS = {"roughness_ramp.exr": roughness_ramp, "bumps_normal.exr": bumps_normal}


def read_exr(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    try:
        return np.asarray(inp.read_image("float"), dtype=np.float32)
    finally:
        inp.close()


def write_exr(path: Path, data: np.ndarray) -> None:
    """Write ``data`` (H, W, C) float32 as a lossless (ZIP) float EXR, atomically."""
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(data.shape[1], data.shape[0], data.shape[2], "float")
    spec.attribute("compression", "zip")
    atomic.write_image(path, spec, data)


def generate(directory: Path = TEXTURE_DIR) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in GENERATORS.items():
        write_exr(directory / name, make())
        written.append(directory / name)
    return written


if __name__ == "__main__":
    for p in generate(Path(sys.argv[1]) if len(sys.argv) > 1 else TEXTURE_DIR):
        print(p)
