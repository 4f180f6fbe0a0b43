"""One multi-layer EXR per reference: means, variances and the metadata in the header.

Channels: ``<layer>.R/G/B`` for the mean and ``variance.<layer>.R/G/B`` for the variance of
that mean (see :mod:`groundtruth.layers`), float32, ZIP-compressed. Metadata are header
attributes named ``ssgi:<field>``; dict values are JSON strings. Files are written by
:func:`scenes.atomic.write_image` (a temporary sibling moved into place with ``os.replace``), so
a reader sees either no file or a complete one.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from scenes import atomic

from . import layers

ATTR_PREFIX = "ssgi:"


class ExrError(Exception):
    """The file cannot be read as a complete reference (missing, truncated, wrong layout)."""


def write(path: Path, means: dict, variances: dict, meta: dict, check=None) -> None:
    """Write a reference atomically; it is read back to its last pixel before the rename, and
    ``check(temp)`` (a header check against the request, say) runs on it then."""
    import OpenImageIO as oiio

    names = list(means)
    h, w, _ = means[names[0]].shape
    channels, planes = [], []
    for n in names:
        channels += layers.mean_channels(n) + layers.variance_channels(n)
        planes += [means[n], variances[n]]
    data = np.ascontiguousarray(np.concatenate(planes, axis=2), dtype=np.float32)
    spec = oiio.ImageSpec(w, h, len(channels), oiio.FLOAT)
    spec.channelnames = tuple(channels)
    spec.attribute("compression", "zip")
    spec.attribute("Software", "ssgi-validate groundtruth")
    for key, value in meta.items():
        if isinstance(value, bool):
            value = int(value)
        if isinstance(value, dict | list | tuple):
            value = json.dumps(value, sort_keys=True)
        spec.attribute(ATTR_PREFIX + key, value)
    atomic.write_image(path, spec, data, check=check)


def read_meta(spec, fields) -> dict:
    meta = {}
    for field in fields:
        value = spec.getattribute(ATTR_PREFIX + field)
        if isinstance(value, str) and value[:1] in "{[":
            try:
                value = json.loads(value)
            except ValueError:
                pass
        meta[field] = value
    return meta


def read(path: Path, fields) -> tuple[dict, dict, dict]:
    """(means, variances, meta) of a reference EXR; :class:`ExrError` if it is not complete."""
    import OpenImageIO as oiio

    if not Path(path).is_file():
        raise ExrError("not a regular file")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise ExrError(f"cannot open: {' '.join(oiio.geterror().split())}")
    try:
        spec = inp.spec()
        meta = read_meta(spec, fields)
        data = inp.read_image(0, 0, 0, spec.nchannels, "float")
        if data is None:
            raise ExrError(f"cannot read pixels: {' '.join(inp.geterror().split())}")
    except MemoryError:
        raise ExrError("its header declares more pixels than memory holds") from None
    finally:
        inp.close()
    data = np.asarray(data, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    index = {name: i for i, name in enumerate(spec.channelnames)}
    component = meta.get("component")
    try:
        names = layers.layer_names(component)
    except Exception:
        raise ExrError(f"unknown component {component!r} in the header") from None
    means, variances = {}, {}
    for n in names:
        try:
            means[n] = data[..., [index[c] for c in layers.mean_channels(n)]]
            variances[n] = data[..., [index[c] for c in layers.variance_channels(n)]]
        except KeyError as exc:
            raise ExrError(f"channel {exc.args[0]} is missing") from None
        if not (np.isfinite(means[n]).all() and np.isfinite(variances[n]).all()):
            raise ExrError(f"layer {n} has non-finite values")
    return means, variances, meta
