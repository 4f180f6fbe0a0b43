"""Images for people: tone mapping, amplified differences, side-by-side strips, atomic PNGs.

Everything here is a *view*: numbers are computed by :mod:`metrics` on the linear float data.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes import atomic

from . import magma

DIFF_AMPLIFICATION = 4.0  # difference images are scaled so small errors are visible
SRGB_CUTOFF = 0.0031308


def as_rgb(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image, dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    if img.shape[2] == 1:
        img = np.repeat(img, 3, axis=2)
    return img[..., :3]


def digest(image: np.ndarray) -> bytes:
    """Identity of an image's float32 values (two settings that render one image)."""
    import hashlib

    return hashlib.blake2b(np.ascontiguousarray(image, np.float32).tobytes(),
                           digest_size=16).digest()


def exposure_for(reference: np.ndarray) -> float:
    """One exposure per comparison, from the reference (99th percentile to 0.8), so the
    reference and the method are shown the same way."""
    lum = as_rgb(reference).mean(axis=2)
    p = float(np.percentile(lum, 99)) if lum.size else 1.0
    return 0.8 / p if p > 1e-8 else 1.0


def srgb(linear: np.ndarray) -> np.ndarray:
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= SRGB_CUTOFF, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def tonemap(image: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """Linear HDR -> 8-bit sRGB (H, W, 3) uint8; non-finite pixels shown magenta."""
    img = as_rgb(image) * exposure
    bad = ~np.isfinite(img).all(axis=2)
    out = srgb(np.nan_to_num(img, nan=0.0, posinf=1.0, neginf=0.0))
    out[bad] = (1.0, 0.0, 1.0)
    return (out * 255.0 + 0.5).astype(np.uint8)


def difference(reference: np.ndarray, test: np.ndarray, exposure: float) -> np.ndarray:
    """Signed difference, amplified: red where the method is too bright, blue too dark."""
    d = (as_rgb(test) - as_rgb(reference)).mean(axis=2) * exposure * DIFF_AMPLIFICATION
    out = np.zeros(d.shape + (3,), np.float32)
    out[..., 0] = np.clip(d, 0, 1)
    out[..., 2] = np.clip(-d, 0, 1)
    return (srgb(out) * 255 + 0.5).astype(np.uint8)


def heatmap(values: np.ndarray, vmax: float = 1.0) -> np.ndarray:
    """A [0, vmax] scalar map through matplotlib's magma (FLIP's own colour map)."""
    v = np.clip(np.nan_to_num(np.asarray(values, np.float64)) / max(vmax, 1e-12), 0, 1)
    return magma.rgb8(v)


def strip(images: list[np.ndarray], gap: int = 4) -> np.ndarray:
    """Images side by side with a dark gap."""
    h = max(i.shape[0] for i in images)
    parts = []
    for k, img in enumerate(images):
        pad = np.zeros((h, img.shape[1], 3), np.uint8)
        pad[: img.shape[0]] = img
        parts.append(pad)
        if k + 1 < len(images):
            parts.append(np.full((h, gap, 3), 24, np.uint8))
    return np.concatenate(parts, axis=1)


#: zlib level of the report's PNGs (lossless at any level). Measured on 60 report images here:
#: OpenImageIO's default (6) 4.3 ms an image, 3: 2.4 ms and 5 % larger files, 1: 2.2 ms and
#: 10 % larger. A report writes some 525 of them.
PNG_COMPRESSION = 3


def write_png(path: Path, rgb8: np.ndarray) -> Path:
    """Write an 8-bit RGB PNG atomically (temporary name in the same folder, then rename)."""
    import OpenImageIO as oiio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    spec = oiio.ImageSpec(rgb8.shape[1], rgb8.shape[0], 3, "uint8")
    spec.attribute("png:compressionLevel", PNG_COMPRESSION)
    return atomic.write_image(path, spec, rgb8)
