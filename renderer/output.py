"""Writing a render's outputs: one multi-layer EXR (tev-style channels ``<output>.R/G/B``,
``<output>.Y`` for scalars) and a tone-mapped PNG preview (``ssgi render`` gives it the method's
own output); both written to a temporary name in the target folder, then renamed
(:mod:`scenes.atomic`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes import atomic

from .errors import RendererError


def _channels(name: str, arr: np.ndarray) -> list[str]:
    if arr.shape[2] == 1:
        return [f"{name}.Y"]
    return [f"{name}.{c}" for c in "RGBA"[: arr.shape[2]]]


def write_exr(path: Path, outputs: dict, metadata: dict | None = None) -> Path:
    import OpenImageIO as oiio

    names = list(outputs)
    h, w = outputs[names[0]].shape[:2]
    planes, channels = [], []
    for n in names:
        a = np.asarray(outputs[n], np.float32)
        planes.append(a)
        channels += _channels(n, a)
    data = np.ascontiguousarray(np.concatenate(planes, axis=2))
    spec = oiio.ImageSpec(w, h, data.shape[2], "float")
    spec.channelnames = tuple(channels)
    spec.attribute("compression", "zip")
    for k, v in (metadata or {}).items():
        spec.attribute(f"ssgi:{k}", str(v))
    return atomic.write_image(path, spec, data, error=RendererError)


def tonemap(rgb: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """Linear HDR -> 8-bit sRGB (exposure in stops, clamp, sRGB transfer)."""
    x = np.clip(np.nan_to_num(rgb * 2.0 ** exposure, nan=0.0, posinf=1.0), 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.clip(np.round(srgb * 255.0), 0, 255).astype(np.uint8)


def write_png(path: Path, rgb: np.ndarray) -> Path:
    import OpenImageIO as oiio

    img = tonemap(rgb[..., :3] if rgb.shape[2] >= 3 else np.repeat(rgb, 3, axis=2))
    spec = oiio.ImageSpec(img.shape[1], img.shape[0], 3, "uint8")
    return atomic.write_image(path, spec, img, error=RendererError)
