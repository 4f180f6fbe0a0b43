"""Reading one loaded Mitsuba object's parameters by name (``mi.traverse``), for the translator.

A parameter is a float, an RGB triple, or a ``bitmap`` texture (:class:`Texture`). Every texture
handed on is checked against Mitsuba's own lookup at probe points inside and outside [0, 1]^2
(:func:`probe_filter`): bilinear or nearest filtering with repeat wrap are reproduced, anything
else (``clamp``/``mirror`` wrap) is an error naming the parameter, never a silent mismatch.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .errors import SceneError
from .model import Texture

#: Mitsuba's luminance of linear sRGB (``eval_1`` of an RGB texture): scalar parameters
#: (roughness, metallic, weight, opacity, bump height) read an RGB bitmap through it.
LUMINANCE = (0.212671, 0.715160, 0.072169)
#: The largest difference between Mitsuba's lookup and ours at a probe point (float32 data).
PROBE_TOLERANCE = 1e-4
PROBES = 64
#: Texel centres probed beside those points to tell an 8-bit bitmap's two decodings apart.
DECISIVE_PROBES = 8

# Bookkeeping parameters that do not change what is rendered.
IGNORED_KEYS = {"sampling_weight", "silhouette_sampling_weight", "specular_sampling_weight"}


class Params:
    """Traversed parameters of one object, consumed by name; leftovers are errors."""

    def __init__(self, obj, plugin: str, source: Path, prefix: str = ""):
        import mitsuba as mi

        self.plugin, self.source, self.prefix, self.obj = plugin, source, prefix, obj
        self.items = {k[len(prefix):]: v for k, v in mi.traverse(obj).items()
                      if k.startswith(prefix)}
        self.used: set[str] = set()

    def error(self, parameter: str, rule: str) -> SceneError:
        return SceneError(f"{self.source}: plugin '{self.plugin}', parameter '{parameter}': {rule}")

    def has(self, name: str) -> bool:
        return any(k == name or k.startswith(name + ".") for k in self.items)

    def raw(self, key: str):
        self.used.add(key)
        return self.items[key]

    def array(self, key: str) -> np.ndarray:
        return np.array(self.raw(key), dtype=np.float64)

    def value(self, name: str, kind: str, default=None):
        """A float, an RGB triple, or (kind 'texture': RGB or scalar, 'scalar-texture': one
        channel, an RGB bitmap through :data:`LUMINANCE` as Mitsuba's ``eval_1``) a Texture.
        A scalar-texture given as an RGB constant is its channels' mean, which Mitsuba's
        constant ``eval_1`` takes (not the luminance a bitmap's takes)."""
        for key in (name, f"{name}.value"):
            if key in self.items:
                arr = np.atleast_1d(self.array(key)).ravel()
                if kind == "scalar-texture":
                    return float(arr.mean())
                return float(arr[0]) if kind == "float" else _rgb(arr)
        if f"{name}.data" in self.items:
            if kind not in ("texture", "scalar-texture"):
                raise self.error(name, "a texture is not supported here; use a constant")
            stored = np.array(self.raw(f"{name}.data"))
            to_uv = np.eye(3)
            if f"{name}.to_uv" in self.items:
                to_uv = np.array(self.raw(f"{name}.to_uv").matrix, dtype=np.float64).reshape(3, 3)
            if stored.ndim == 2:
                stored = stored[..., None]
            bad = int(np.count_nonzero(~np.isfinite(stored)))
            if bad:  # before the lookup is probed, which NaN texels make fail for other reasons
                raise self.error(name, f"the bitmap's texels must be finite; got {bad} NaN or "
                                       "infinite values")
            data, filter_ = self._decoded(name, stored, to_uv)  # probed
            texture = Texture(data=data, to_uv=to_uv, filter=filter_)
            if kind == "scalar-texture" and texture.channels != 1:
                if texture.channels != 3:
                    raise self.error(name, f"a scalar texture needs 1 or 3 channels; got "
                                           f"{texture.channels}")
                lum = np.tensordot(data, np.asarray(LUMINANCE, np.float32), axes=([2], [0]))
                texture = Texture(data=lum[..., None].astype(np.float32), to_uv=to_uv,
                                  filter=texture.filter)
            return texture
        if self.has(name):
            raise self.error(name, "only rgb/float constants and 'bitmap' textures are supported")
        if default is not None:
            return default
        raise self.error(name, "expected it to be present")

    def _decoded(self, name: str, stored: np.ndarray, to_uv) -> tuple[np.ndarray, str]:
        """(float32 linear texels, 'bilinear' or 'nearest'): the decoding and the filter that
        give Mitsuba's own lookup of the texture at the probe points. Float bitmaps (EXR, HDR,
        and 16-bit PNGs, which Mitsuba decodes on load into float16) are used as they are;
        8-bit ones (PNG, JPEG) Mitsuba keeps as integers and decodes texel by texel before it
        filters them: from sRGB (``raw`` false, the default) or linearly (``raw`` true, normal
        and roughness maps). The object does not say which, so both are probed, at the random
        points and at the centres of the texels where the two decodings differ most (where
        they differ at no texel, the two are the same texture)."""
        obj = child_object(self.obj, self.prefix + name)
        integer = np.issubdtype(stored.dtype, np.integer)
        if obj is None:
            if integer:
                raise self.error(name, f"an integer ({stored.dtype}) bitmap's decoding is read "
                                       "from Mitsuba's own lookup, and its texture object was "
                                       "not found")
            return np.asarray(stored, np.float32), "bilinear"
        centres = None
        if integer:
            unit = stored.astype(np.float64) / np.iinfo(stored.dtype).max
            decodings = {"sRGB": srgb_to_linear(unit), "linear": unit}
            apart = np.abs(decodings["sRGB"] - decodings["linear"]).max(axis=-1).ravel()
            texels = np.argsort(apart)[::-1][:DECISIVE_PROBES]
            texels = texels[apart[texels] > PROBE_TOLERANCE]
            centres = texel_centres(stored.shape[:2], to_uv, texels)
        else:
            decodings = {"float": stored}
        for data in decodings.values():
            data = np.asarray(data, np.float32)
            got = probe_filter(obj, Texture(data=data, to_uv=to_uv), extra_uv=centres)
            if got is not None:
                return data, got
        how = f" ({stored.dtype} texels decoded as {' or '.join(decodings)})" if integer else ""
        raise self.error(name, f"the bitmap's lookup is not reproduced{how}: only filter_type "
                               "'bilinear' or 'nearest' with wrap_mode 'repeat' are supported")

    def check_consumed(self):
        left = sorted(k for k in self.items if k not in self.used and k not in IGNORED_KEYS)
        if left:
            raise self.error(left[0], "not understood by the translator")


def child_object(obj, path: str):
    """The object at the dotted traversal ``path`` below ``obj`` (``nested_bsdf.reflectance``),
    or None."""
    import mitsuba as mi

    for part in path.split("."):
        found = []

        class _Find(mi.TraversalCallback):
            def put(self, name, value, *_):
                if name == part and isinstance(value, mi.Object):
                    found.append(value)

            def put_value(self, name, value, flags):
                pass

        obj.traverse(_Find())
        if not found:
            return None
        obj = found[0]
    return obj


def lookup(texture: Texture, uv: np.ndarray, filter: str) -> np.ndarray:
    """(N, C) values of ``texture`` at (N, 2) uvs: renderer/common/textures.glsl's lookup
    (bilinear) or the G-buffer's nearest one, repeat wrap, v = 0 at the file's first row."""
    data = np.asarray(texture.data, np.float64)
    h, w = data.shape[:2]
    p = (np.c_[uv, np.ones(len(uv))] @ np.asarray(texture.to_uv).T)[:, :2] * (w, h)
    if filter == "nearest":
        i = np.floor(p).astype(np.int64)
        return data[i[:, 1] % h, i[:, 0] % w]
    p = p - 0.5
    f = np.floor(p)
    t = p - f
    i0 = f.astype(np.int64)
    x0, y0, x1, y1 = i0[:, 0] % w, i0[:, 1] % h, (i0[:, 0] + 1) % w, (i0[:, 1] + 1) % h
    tx, ty = t[:, :1], t[:, 1:]
    top = data[y0, x0] * (1 - tx) + data[y0, x1] * tx
    bottom = data[y1, x0] * (1 - tx) + data[y1, x1] * tx
    return top * (1 - ty) + bottom * ty


def texel_centres(shape: tuple[int, int], to_uv, texels: np.ndarray) -> np.ndarray:
    """(N, 2) uvs of the centres of the texels at flat indices ``texels`` of an (H, W) bitmap
    under ``to_uv`` (:func:`lookup`'s mapping, inverted)."""
    h, w = shape
    row, col = np.divmod(np.asarray(texels, np.int64), w)
    q = np.c_[(col + 0.5) / w, (row + 0.5) / h, np.ones(len(row))]
    return (q @ np.linalg.inv(np.asarray(to_uv, np.float64)).T)[:, :2]


def probe_filter(obj, texture: Texture, extra_uv=None) -> str | None:
    """'bilinear' or 'nearest': whichever of our lookups gives Mitsuba's values of the texture
    object ``obj`` at :data:`PROBES` fixed uvs in [-1, 2]^2 (and at ``extra_uv``); None if
    neither does."""
    import drjit as dr
    import mitsuba as mi

    uv = np.random.default_rng(14).uniform(-1.0, 2.0, (PROBES, 2))
    if extra_uv is not None and len(extra_uv):
        uv = np.r_[uv, np.asarray(extra_uv, np.float64)]
    si = dr.zeros(mi.SurfaceInteraction3f, len(uv))
    si.uv = mi.Point2f(uv[:, 0].astype(np.float32), uv[:, 1].astype(np.float32))
    c = texture.channels
    if c == 3:
        got = np.array(obj.eval_3(si)).reshape(3, -1).T
    elif c == 1:
        got = np.array(obj.eval_1(si)).reshape(-1, 1)
    else:
        return "bilinear"
    for kind in ("bilinear", "nearest"):
        ours = lookup(texture, uv.astype(np.float32).astype(np.float64), kind)
        scale = max(1.0, float(np.abs(texture.data).max()))
        if np.abs(ours - got).max() <= PROBE_TOLERANCE * scale:
            return kind
    return None


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The sRGB transfer function's inverse, as Mitsuba decodes an 8-bit texel (values in
    [0, 1])."""
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _rgb(arr: np.ndarray) -> tuple[float, float, float]:
    if arr.size == 1:
        return (float(arr[0]),) * 3
    return tuple(float(x) for x in arr[:3])


def description_field(obj, name: str) -> str | None:
    m = re.search(rf"\b{name}\s*=\s*([\w.\-]+)", str(obj))
    return m.group(1) if m else None
