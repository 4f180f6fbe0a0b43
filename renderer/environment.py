"""Environment emitters for the rasterizer: ``constant`` and ``envmap``.

``envmap`` follows Mitsuba's lookup exactly (checked against ``emitter.eval`` in the tests): a
world direction d goes to the emitter's frame, v = to_world^-1 d, then
u = atan2(v.x, -v.z) / 2pi (wrapped), and the map is sampled bilinearly at
x = u W - 1/2 (repeat) and y = acos(v.y) / pi * (H - 1) (rows at the poles, clamped), times
``scale``. SceneData carries the map as Mitsuba stores it, with one wrap-padding column on each
side; :func:`strip_padding` removes it.

Diffuse light from an envmap is its irradiance E(n) = int L(d) max(n.d, 0) dw, integrated here
on a fine direction grid (Mitsuba's own lookup on every grid direction) into a small lat-long
irradiance map; the shaders read it bilinearly. Like the constant environment it is unshadowed
in ``direct`` (exact for convex objects); SSAO/SSDO supply visibility for it.
"""
from __future__ import annotations

import numpy as np

from scenes.model import SceneData

IRRADIANCE_SIZE = (64, 32)  # (W, H) of the irradiance map, texel centres at (i + 0.5) / size
INTEGRATION_SIZE = (256, 128)  # (W, H) of the direction grid E(n) is summed over
ENV_NONE, ENV_CONSTANT, ENV_MAP = 0, 1, 2


def defines() -> dict:
    return {"ENV_NONE": ENV_NONE, "ENV_CONSTANT": ENV_CONSTANT, "ENV_MAP": ENV_MAP}


def strip_padding(data: np.ndarray) -> np.ndarray:
    """Mitsuba's envmap data has a copy of the last column before the first and of the first
    after the last (for wrapping); return the image itself."""
    if data.shape[1] >= 3 and np.array_equal(data[:, 0], data[:, -2]) \
            and np.array_equal(data[:, -1], data[:, 1]):
        return np.ascontiguousarray(data[:, 1:-1])
    return np.ascontiguousarray(data)


def lookup(image: np.ndarray, to_world: np.ndarray, scale: float, d: np.ndarray) -> np.ndarray:
    """Mitsuba's envmap radiance for world directions d (N, 3) -> (N, 3), float64."""
    v = np.asarray(d, float) @ np.linalg.inv(to_world[:3, :3]).T
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-30)
    u = (np.arctan2(v[:, 0], -v[:, 2]) / (2 * np.pi)) % 1.0
    t = np.arccos(np.clip(v[:, 1], -1.0, 1.0)) / np.pi
    h, w = image.shape[:2]
    x, y = u * w - 0.5, t * (h - 1)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    xa, xb = x0 % w, (x0 + 1) % w
    ya, yb = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    img = image.astype(np.float64)
    top = img[ya, xa] * (1 - fx) + img[ya, xb] * fx
    bot = img[yb, xa] * (1 - fx) + img[yb, xb] * fx
    return (top * (1 - fy) + bot * fy) * scale


def latlong_directions(w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """World directions at texel centres of a (w, h) lat-long grid (u = atan2(x, -z) / 2pi,
    v = theta / pi) and each texel's solid angle."""
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    phi, theta = np.meshgrid(2 * np.pi * u, np.pi * v, indexing="xy")
    d = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    d_omega = (2 * np.pi / w) * (np.cos(np.pi * (v - 0.5 / h)) - np.cos(np.pi * (v + 0.5 / h)))
    return d.reshape(-1, 3), np.repeat(d_omega[:, None], w, axis=1).ravel()


def irradiance_map(image, to_world, scale) -> np.ndarray:
    """(H, W, 3) float32 irradiance E(n) on the IRRADIANCE_SIZE lat-long grid of normals."""
    dirs, d_omega = latlong_directions(*INTEGRATION_SIZE)
    radiance = lookup(image, to_world, scale, dirs) * d_omega[:, None]
    normals, _ = latlong_directions(*IRRADIANCE_SIZE)
    out = np.zeros((normals.shape[0], 3))
    for s in range(0, normals.shape[0], 256):
        cos = np.maximum(normals[s:s + 256] @ dirs.T, 0.0)
        out[s:s + 256] = cos @ radiance
    w, h = IRRADIANCE_SIZE
    return out.reshape(h, w, 3).astype(np.float32)


class Environment:
    """What the shading passes need to light with the scene's environment emitter(s)."""

    def __init__(self, scene: SceneData):
        self.kind = ENV_NONE
        self.constant = np.zeros(3)
        self.image = None
        self.irradiance = None
        self.to_world = np.eye(4)
        self.scale = 1.0
        for e in scene.emitters_of("constant"):
            self.kind = max(self.kind, ENV_CONSTANT)
            self.constant = self.constant + np.asarray(e.radiance, float)
        maps = scene.emitters_of("envmap")
        if len(maps) > 1:
            from .errors import RendererError

            raise RendererError(f"{scene.source}: at most one 'envmap' emitter is supported; "
                                f"got {len(maps)}")
        if maps:
            e = maps[0]
            self.kind = ENV_MAP
            self.image = strip_padding(np.asarray(e.data, np.float32)[..., :3])
            self.to_world, self.scale = np.asarray(e.to_world, float), float(e.scale)
            self.irradiance = irradiance_map(self.image, self.to_world, self.scale)

    def textures(self, ctx):
        """(radiance map, irradiance map) GL textures (1x1 placeholders without an envmap)."""
        if self.kind != ENV_MAP:
            z = np.zeros((1, 1, 4), np.float32).tobytes()
            return ctx.texture((1, 1), 4, z, dtype="f4"), ctx.texture((1, 1), 4, z, dtype="f4")
        out = []
        for img in (self.image, self.irradiance):
            rgba = np.concatenate([img, np.ones(img.shape[:2] + (1,), np.float32)], -1)
            t = ctx.texture((img.shape[1], img.shape[0]), 4, np.ascontiguousarray(rgba).tobytes(),
                            dtype="f4")
            t.filter = (ctx.NEAREST, ctx.NEAREST)
            out.append(t)
        return tuple(out)

    def set_uniforms(self, prog, view_matrix: np.ndarray, radiance_unit: int, irradiance_unit: int):
        """Environment uniforms of common/environment.glsl."""
        prog["u_env_kind"] = int(self.kind)
        prog["u_env_constant"] = tuple(float(x) for x in self.constant)
        view_to_world = np.linalg.inv(view_matrix)[:3, :3]
        to_local = np.linalg.inv(self.to_world[:3, :3]) @ view_to_world
        for name, value in (("u_env_view_to_world", view_to_world), ("u_env_view_to_local", to_local)):
            if name in prog:
                prog[name].write(np.asarray(value, np.float32).T.tobytes())
        if "u_env_scale" in prog:
            prog["u_env_scale"] = float(self.scale)
        for name, unit in (("u_env_radiance_map", radiance_unit),
                           ("u_env_irradiance_map", irradiance_unit)):
            if name in prog:
                prog[name] = unit
