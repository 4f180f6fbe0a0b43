"""Environment emitters for the rasterizer: ``constant`` and ``envmap``.

``envmap`` follows Mitsuba's lookup exactly (checked against ``emitter.eval`` in the tests): a
world direction d goes to the emitter's frame, v = to_world^-1 d, then
u = atan2(v.x, -v.z) / 2pi (wrapped), and the map is sampled bilinearly at
x = u W - 1/2 (repeat) and y = acos(v.y) / pi * (H - 1) (rows at the poles, clamped), times
``scale``. SceneData carries the map as Mitsuba stores it, with one wrap-padding column on each
side; :func:`strip_padding` removes it.

Diffuse light from an envmap is its irradiance E(n) = int L(d) max(n.d, 0) dw, integrated here
on a fine direction grid (Mitsuba's own lookup on every grid direction) into a small lat-long
irradiance map; the shaders read it bilinearly.

Shadows: :func:`light_samples` cuts the environment (constant and map together) into ``count``
regions (median cut on a fine lat-long grid: eight octants first, then always the region with
the largest share of energy plus solid angle, at its energy median across its wider side) and
turns each region into a directional light at its energy centroid carrying the region's whole
radiance integral, so the lights hold all of the environment's energy (nothing is left over to
add unshadowed). The
direct pass gives each light a shadow map and uses them as a *ratio*: the exact unshadowed term
(the irradiance map) times the lights' shadowed over unshadowed sum. Where nothing occludes, the
ratio is exactly 1 and the term exactly the unshadowed one; the lights' own cosine error
(:attr:`LightSamples.cosine_error`, a few regions cannot follow cos theta across a hemisphere)
only enters where a surface is partly shadowed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from metrics.gi import LUMINANCE_WEIGHTS
from scenes.model import SceneData

#: (W, H) of the irradiance map: columns at u = (i + 0.5) / W, rows at theta = pi j / (H - 1),
#: poles included, as Mitsuba's own envmap lays out rows. A pole row holds one normal W times:
#: with rows at (j + 0.5) / H instead, the normal straight up read a row 2.8 degrees away at an
#: arbitrary azimuth (on the sky scene, 3 % low on every ground pixel).
IRRADIANCE_SIZE = (64, 33)
INTEGRATION_SIZE = (256, 128)  # (W, H) of the direction grid E(n) is summed over
ENV_NONE, ENV_CONSTANT, ENV_MAP = 0, 1, 2
MAX_LIGHTS = 1024  # directional lights one environment may be cut into (shadow tiles each)
#: SSBO of a pass's environment directions: per region, (view-space direction, 0) then
#: (irradiance, 0) (SSDO's directional occlusion marches them).
ENV_DIRECTION_BINDING = 4
#: The energy a region split balances, and the glossy shadow ratio's weight in GLSL.
LUMINANCE = np.array(LUMINANCE_WEIGHTS)


def defines() -> dict:
    return {"ENV_NONE": ENV_NONE, "ENV_CONSTANT": ENV_CONSTANT, "ENV_MAP": ENV_MAP,
            "LUMINANCE_WEIGHTS": "vec3({:.6f}, {:.6f}, {:.6f})".format(*LUMINANCE_WEIGHTS),
            "ENV_DIRECTION_BINDING": ENV_DIRECTION_BINDING}


def direction_table(samples: "LightSamples | None", view_matrix: np.ndarray) -> np.ndarray:
    """(2N, 4) float32 for the ENV_DIRECTION_BINDING buffer (one zero row pair without)."""
    if samples is None or samples.count == 0:
        return np.zeros((2, 4), np.float32)
    out = np.zeros((2 * samples.count, 4), np.float32)
    out[0::2, :3] = samples.directions @ np.asarray(view_matrix, float)[:3, :3].T
    out[1::2, :3] = samples.irradiance
    return out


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


def irradiance_normals() -> np.ndarray:
    """World normals of the irradiance map's texels (IRRADIANCE_SIZE), row-major."""
    w, h = IRRADIANCE_SIZE
    phi, theta = np.meshgrid(2 * np.pi * (np.arange(w) + 0.5) / w, np.pi * np.arange(h) / (h - 1),
                             indexing="xy")
    n = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    return n.reshape(-1, 3)


def irradiance_map(image, to_world, scale) -> np.ndarray:
    """(H, W, 3) float32 irradiance E(n) on the IRRADIANCE_SIZE lat-long grid of normals."""
    dirs, d_omega = latlong_directions(*INTEGRATION_SIZE)
    flux = lookup(image, to_world, scale, dirs) * d_omega[:, None]
    w, h = IRRADIANCE_SIZE
    iw, ih = INTEGRATION_SIZE
    return latlong_irradiance(flux.reshape(ih, iw, 3), np.pi * np.arange(h) / (h - 1),
                              w).astype(np.float32)


def has_environment(scene: SceneData) -> bool:
    return bool(scene.emitters_of("constant") or scene.emitters_of("envmap"))


@dataclass(frozen=True)
class LightSamples:
    """The environment as directional lights: ``directions`` (N, 3) world unit vectors towards
    the environment, ``irradiance`` (N, 3) each region's radiance integrated over its solid
    angle (the irradiance it gives a surface facing it), and ``cosine_error``: the largest
    error of the lights' unshadowed irradiance sum against the exact one over all normals,
    relative to the largest exact irradiance."""

    directions: np.ndarray
    irradiance: np.ndarray
    cosine_error: float
    solid_angle: np.ndarray  # (N,) sr of each region

    @property
    def spread(self) -> np.ndarray:
        """Each region's angular radius (of a cap of its solid angle): how soft its shadow is."""
        return np.arccos(np.clip(1.0 - self.solid_angle / (2 * np.pi), -1.0, 1.0))

    @property
    def count(self) -> int:
        return len(self.directions)


#: The first cut, before any by energy: upper and lower hemisphere, four quadrants each. Every
#: surface then has regions above its horizon, whatever the energy: under a sunny sky a pure
#: median cut leaves the dim lower hemisphere one or two regions, and a ceiling facing it saw
#: none and took its environment light unshadowed (the ratio has nothing to say without them).
START_CUT = tuple((r, c) for r in range(2) for c in range(4))


#: Which region is split next: the largest share of the energy plus AREA_WEIGHT times its
#: share of the sphere. By energy alone a sunny sky's dim half gets a few huge regions, each a
#: single shadow direction, and a dark room lit through windows shows their window-shaped
#: patches; with area counted too, about half the regions follow the solid angle.
AREA_WEIGHT = 1.0


def median_cut(energy: np.ndarray, row_width: np.ndarray, count: int) -> list[tuple]:
    """Split an (H, W) energy grid into ``count`` rectangles (r0, r1, c0, c1): the START_CUT
    octants when ``count`` allows, then always the region of the largest weight (AREA_WEIGHT)
    at its energy median across its wider side. ``row_width`` is each row's angular width per
    column (sin theta), so the wider side is judged on the sphere, not on the grid."""
    h, w = energy.shape
    area = np.repeat(np.asarray(row_width, float)[:, None], w, axis=1)
    total, area_total = max(float(energy.sum()), 1e-30), float(area.sum())
    regions = [(0, h, 0, w)]
    if count >= len(START_CUT) and h % 2 == 0 and w % 4 == 0:
        regions = [(r * h // 2, (r + 1) * h // 2, c * w // 4, (c + 1) * w // 4)
                   for r, c in START_CUT]
    while len(regions) < count:
        def weight(r):
            r0, r1, c0, c1 = r
            splittable = (r1 - r0 > 1) or (c1 - c0 > 1)
            share = energy[r0:r1, c0:c1].sum() / total + AREA_WEIGHT * (
                area[r0:r1, c0:c1].sum() / area_total)
            return share if splittable else -1.0
        k = max(range(len(regions)), key=lambda i: weight(regions[i]))
        r0, r1, c0, c1 = regions[k]
        if weight(regions[k]) < 0:
            break  # every region is one cell: the grid cannot be cut finer
        block = energy[r0:r1, c0:c1]
        tall = (r1 - r0) * np.pi / h
        wide = (c1 - c0) * 2 * np.pi / w * float(row_width[r0:r1].max())
        along_rows = (tall >= wide and r1 - r0 > 1) or c1 - c0 == 1
        profile = block.sum(axis=1) if along_rows else block.sum(axis=0)
        cum = np.cumsum(profile)
        cut = int(np.searchsorted(cum, 0.5 * cum[-1])) + 1 if cum[-1] > 0 else len(profile) // 2
        cut = min(max(cut, 1), len(profile) - 1)
        if along_rows:
            regions[k:k + 1] = [(r0, r0 + cut, c0, c1), (r0 + cut, r1, c0, c1)]
        else:
            regions[k:k + 1] = [(r0, r1, c0, c0 + cut), (r0, r1, c0 + cut, c1)]
    return regions


#: Results of the two costly steps (a cut, an irradiance map: 0.2 to 0.9 s each on this
#: machine) by the content they depend on: every direct, SSDO and AO x IBL pass of a scene,
#: in every renderer of a report, asks for the same ones.
_MEMO: dict = {}
MEMO_ENTRIES = 16


def _memo(key, compute):
    if key not in _MEMO:
        if len(_MEMO) >= MEMO_ENTRIES:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[key] = compute()
    return _MEMO[key]


def _content_key(*arrays) -> str:
    import hashlib

    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def light_samples(env: "Environment", count: int) -> LightSamples:
    """The environment cut into ``count`` directional lights (mostly by energy, see
    :func:`median_cut`)."""
    if not 1 <= count <= MAX_LIGHTS:
        from .errors import RendererError

        raise RendererError(f"environment lights must be 1..{MAX_LIGHTS}; got {count}")
    image = env.image if env.kind == ENV_MAP else np.zeros(0, np.float32)
    key = ("cut", count, env.kind, _content_key(np.asarray(env.constant, float), image,
                                                 np.asarray(env.to_world, float),
                                                 np.asarray([env.scale], float)))
    return _memo(key, lambda: _light_samples(env, count))


def _light_samples(env: "Environment", count: int) -> LightSamples:
    w, h = INTEGRATION_SIZE
    dirs, d_omega = latlong_directions(w, h)
    radiance = np.broadcast_to(env.constant, dirs.shape).astype(np.float64)
    if env.kind == ENV_MAP:
        radiance = radiance + lookup(env.image, env.to_world, env.scale, dirs)
    flux = radiance * d_omega[:, None]  # radiance integrated over each cell's solid angle
    energy = np.maximum(flux @ LUMINANCE, 0.0).reshape(h, w)
    theta = np.pi * (np.arange(h) + 0.5) / h
    out_d, out_e, out_w = [], [], []
    grid_d, grid_f, grid_w = dirs.reshape(h, w, 3), flux.reshape(h, w, 3), d_omega.reshape(h, w)
    for r0, r1, c0, c1 in median_cut(energy, np.sin(theta), count):
        out_w.append(float(grid_w[r0:r1, c0:c1].sum()))
        e = energy[r0:r1, c0:c1]
        d = grid_d[r0:r1, c0:c1]
        centroid = (d * (e if e.sum() > 0 else np.ones_like(e))[..., None]).sum(axis=(0, 1))
        norm = np.linalg.norm(centroid)
        out_d.append(centroid / norm if norm > 1e-12 else np.array([0.0, 1.0, 0.0]))
        out_e.append(grid_f[r0:r1, c0:c1].sum(axis=(0, 1)))
    directions, irradiance = np.array(out_d), np.array(out_e)
    normals, _ = latlong_directions(*IRRADIANCE_SIZE)
    exact = np.maximum(normals @ directions.T, 0.0) @ irradiance  # the lights' unshadowed sum
    nw, nh = IRRADIANCE_SIZE
    truth = latlong_irradiance(flux.reshape(h, w, 3), np.pi * (np.arange(nh) + 0.5) / nh,
                               nw).reshape(-1, 3)
    err = float(np.abs(exact - truth).max() / max(float(truth.max()), 1e-30))
    return LightSamples(directions, irradiance, err, np.array(out_w))


def latlong_irradiance(flux: np.ndarray, thetas: np.ndarray, width: int) -> np.ndarray:
    """Unshadowed irradiance (len(thetas), width, 3) at the normals of a lat-long grid (rows at
    polar angles ``thetas``, columns at u = (i + 0.5) / width) from the (H, W, 3) ``flux`` of a
    :func:`latlong_directions` grid (radiance x solid angle per cell); W a multiple of width.

    The same sum as :func:`irradiance_from`, which costs a second per map here: n . d =
    sin(theta_n) sin(theta_d) cos(phi_n - phi_d) + cos(theta_n) cos(theta_d) depends on the
    azimuths only through their difference, so each pair of rows is a circular convolution
    along the azimuth, summed over the direction rows in the Fourier domain."""
    h, w, _ = flux.shape
    if w % width:
        raise ValueError(f"the direction grid's width must be a multiple of the normals'; "
                         f"got {w} and {width}")
    theta_d = np.pi * (np.arange(h) + 0.5) / h
    # Output m sits at phi_n(0) + 2 pi m / W; direction j at 2 pi (j + 0.5) / W: their azimuth
    # difference depends on (m - j) mod W only.
    dphi = 2 * np.pi * (0.5 / width + (np.arange(w) - 0.5) / w)
    t = np.asarray(thetas, float)[:, None, None]
    kernel = np.maximum(np.sin(t) * np.sin(theta_d)[None, :, None] * np.cos(dphi)
                        + np.cos(t) * np.cos(theta_d)[None, :, None], 0.0)
    spectrum = np.einsum("tdf,dfc->tfc", np.fft.rfft(kernel, axis=2),
                         np.fft.rfft(np.asarray(flux, float), axis=1))
    # Round-off leaves about -1e-17 of the peak where the sum is exactly 0 (every cell behind
    # the normal): irradiance is never negative.
    return np.maximum(np.fft.irfft(spectrum, n=w, axis=1)[:, ::w // width], 0.0)


def irradiance_from(flux: np.ndarray, dirs: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Unshadowed irradiance at each normal from cells of ``flux`` (radiance x solid angle)
    arriving from ``dirs``: the direct sum, for any directions (the oracle of
    :func:`latlong_irradiance`)."""
    out = np.zeros((normals.shape[0], 3))
    for s in range(0, normals.shape[0], 256):
        out[s:s + 256] = np.maximum(normals[s:s + 256] @ dirs.T, 0.0) @ flux
    return out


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
            key = ("irradiance", _content_key(self.image, self.to_world,
                                              np.asarray([self.scale], float)))
            self.irradiance = _memo(key, lambda: irradiance_map(self.image, self.to_world,
                                                                self.scale))

    @property
    def present(self) -> bool:
        return self.kind != ENV_NONE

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
