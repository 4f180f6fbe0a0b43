"""Shadow maps: one atlas (R32F linear distance) holding every light's tiles.

* ``point`` lights and area-light samples: six cube faces, each a little wider than 90 degrees
  so the PCF footprint at a face edge stays inside the face.
* ``spot``: one perspective tile covering the cutoff cone (cube faces beyond 70 degrees).
* ``directional``: orthographic cascade tiles fitted to the frame (sample-distribution shadow
  maps): logarithmic slices of the depths the frame's pixels cover, read back from the
  G-buffer, and each tile only as wide as its slice's pixels seen from the light. At least
  ``cascades`` slices, more when the visible depths span too much for them
  (:func:`cascade_count`). The atlas is re-laid out when the count changes.
* environment regions: ``env_cascades`` orthographic tiles each, fitted as the directional
  cascades are (a tile over a whole ground plane 80 units wide would lose every object on it).
  A wide region (sky) casts a soft shadow that many regions average, so ``env_resolution``
  texels do; a narrow one (a sun, a window's bright patch) casts a sharp one and gets texels
  in proportion to its sharpness, up to ``resolution`` (see :func:`env_tile_size`).

Perspective tiles store the Euclidean distance to the light, orthographic tiles the depth along
the light's direction; the direct pass compares the receiver's own value with PCF and
slope-scaled bias. Each tile records the world size of one texel so bias and normal offset are
in texels, independent of scene scale.
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from scenes.model import SceneData

from .. import glsl, lights
from ..context import check_debug, max_texture_size
from ..errors import RendererError
from ..settings import Setting, declare

HERE = Path(__file__).parent
TILE_VEC4 = 10  # 2 mat4 + 2 vec4 per tile record (std430)
EDGE_MARGIN_TEXELS = 4.0  # extra texels around each tile's footprint for PCF
CUBE_FACES = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
SPOT_MAX_SINGLE_TILE = math.radians(70.0)
NEAR_FRACTION = 1e-7  # perspective tiles' near plane, of the scene's diagonal (log depth test)


def look_at(eye, forward, up_hint=None) -> np.ndarray:
    """World -> view (GL convention: -z forward)."""
    f = np.asarray(forward, float)
    f = f / np.linalg.norm(f)
    up = np.array([0.0, 1.0, 0.0]) if up_hint is None else np.asarray(up_hint, float)
    if abs(np.dot(up, f)) > 0.99:
        up = np.array([1.0, 0.0, 0.0]) if abs(f[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = r, u, -f
    m[:3, 3] = -m[:3, :3] @ np.asarray(eye, float)
    return m


def perspective(tan_half: float, near: float, far: float) -> np.ndarray:
    p = np.zeros((4, 4))
    p[0, 0] = p[1, 1] = 1.0 / tan_half
    p[2, 2] = -(far + near) / (far - near)
    p[2, 3] = -2.0 * far * near / (far - near)
    p[3, 2] = -1.0
    return p


def ortho(x0, x1, y0, y1, near, far) -> np.ndarray:
    p = np.eye(4)
    p[0, 0], p[0, 3] = 2 / (x1 - x0), -(x1 + x0) / (x1 - x0)
    p[1, 1], p[1, 3] = 2 / (y1 - y0), -(y1 + y0) / (y1 - y0)
    p[2, 2], p[2, 3] = -2 / (far - near), -(far + near) / (far - near)
    return p


def bbox_corners(lo, hi) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])], float)


def cascade_splits(near: float, far: float, count: int, lam: float = 0.9) -> list[float]:
    """The practical split scheme: lam * logarithmic + (1 - lam) * uniform."""
    n0 = max(near, far * 1e-6)
    out = [near]
    for i in range(1, count):
        f = i / count
        out.append(lam * n0 * (far / n0) ** f + (1 - lam) * (near + (far - near) * f))
    out.append(far)
    return out


#: An environment region this wide (angular radius) gets ``env_resolution`` texels; narrower
#: ones get more, in proportion, up to ENV_MAX_SCALE times as many per side (and never more than
#: ``resolution``): a 64-way cut of a uniform sky has regions of about 14 degrees, env-sky's
#: 3-degree sun is cut into regions of 0.7 to 3 degrees. Measured on env-sky (direct relMSE,
#: floor 0.001), with tiles fitted to the visible points: 256 texels for every region 0.0065;
#: sharp regions at up to 2x 0.0032, up to 4x 0.0024 for 1.8x the shadow texels.
ENV_REFERENCE_SPREAD = math.radians(14.0)
ENV_MAX_SCALE = 2


def env_tile_size(spread: float, env_resolution: int, resolution: int) -> int:
    """Texels per side of an environment region's tiles, from its angular radius."""
    scale = ENV_REFERENCE_SPREAD / max(spread, 1e-6)
    return int(min(max(env_resolution * scale, env_resolution), max(resolution, env_resolution),
                   env_resolution * ENV_MAX_SCALE))


#: A tight tile is at least this many of its far end's pixel footprints wide, so a slice
#: holding a handful of pixels (a thin sliver of a far wall) keeps texels no finer than needed.
MIN_TILE_PIXELS = 8.0
#: A directional light gets more than ``cascades`` slices when the visible depths span more
#: than (resolution / film width) per slice, the ratio at which a texel of a slice's far end
#: still covers no more than a pixel of its near end; at most MAX_CASCADES (the setting's top),
#: and no slice narrower than MIN_SLICE_RATIO. hard-depth-range (visible depths 0.018 to 4931,
#: 64 px): 3 log slices relMSE 0.25 (the floor seen through the panel's 1 cm gap is lit), 5
#: slices 1.8e-4.
MAX_CASCADES = 8
MIN_SLICE_RATIO = 1.5


def cascade_count(near: float, far: float, minimum: int, resolution: int, width: int) -> int:
    per_slice = max(resolution / max(width, 1), MIN_SLICE_RATIO)
    need = math.ceil(math.log(max(far / near, 1.0)) / math.log(per_slice) - 1e-9)
    return int(min(max(minimum, need), MAX_CASCADES))


class VisiblePoints:
    """The frame's covered pixels: view-space positions and linear depths (from the G-buffer),
    what the direct pass looks up in the shadow tiles."""

    def __init__(self, position: np.ndarray, camera):
        self.points = np.asarray(position[:, :3], np.float64)
        self.depth = np.asarray(position[:, 3], np.float64)
        self.near, self.far = float(self.depth.min()), float(self.depth.max())
        tan_x = math.tan(math.radians(camera.x_fov) / 2)
        self._pixel = 2.0 * tan_x / camera.width  # footprint per unit depth

    def in_slice(self, a: float, b: float) -> np.ndarray:
        """Points the direct pass may send to a tile whose slice is (a, b], with a relative
        slack of 1e-4 both ways (its split is compared in float32 there)."""
        return (self.depth >= a * (1 - 1e-4)) & (self.depth <= b * (1 + 1e-4))

    def footprint(self, depth: float) -> float:
        return depth * self._pixel


class Tile:
    def __init__(self, light: int, view: np.ndarray, proj: np.ndarray, size: int, ortho: bool,
                 texel: float, split=(0.0, 3.0e38), exclude: int = -1, depth_range=(0.0, 1.0)):
        self.light, self.view, self.proj, self.size = light, view, proj, size
        self.depth_range = depth_range
        self.ortho, self.texel, self.split, self.exclude = ortho, texel, split, exclude
        self.x = self.y = 0


class ShadowPass:
    name = "shadows"
    SETTINGS = declare(
        Setting("resolution", 1024, int, lo=16, hi=8192, doc="texels per side of a delta "
                "light's shadow tile (cube face, spot tile, cascade)"),
        Setting("area_resolution", 256, int, lo=16, hi=4096,
                doc="texels per side of an area-light sample's cube face"),
        Setting("cascades", 3, int, lo=1, hi=MAX_CASCADES, doc="directional-light cascades "
                "(at least; more when the visible depths need them)"),
        Setting("env_resolution", 256, int, lo=16, hi=4096,
                doc="texels per side of each environment light's shadow tiles"),
        # env-sky direct relMSE with 1 / 2 / 3 cascades: 0.053 / 0.0057 / 0.0032 (a ground 80
        # wide; tiles fitted to the visible points)
        Setting("env_cascades", 3, int, lo=1, hi=8, doc="cascades per environment light"),
    )

    def __init__(self, ctx, scene: SceneData, camera, settings: dict, records):
        # Texels a lookup reaches beyond its receiver in a cascade tile: the direct pass's
        # normal offset and PCF radius, plus the bilinear footprint (4 at the defaults).
        self.margin = max(EDGE_MARGIN_TEXELS, float(settings.get("normal_offset", 1.5))
                          + float(settings.get("pcf_radius", 1.0)) + 1.5)
        settings = {k: v for k, v in settings.items() if k in self.SETTINGS}
        self.ctx, self.scene, self.camera, self.settings = ctx, scene, camera, settings
        self.records = records
        # The atlas is redrawn only when its tiles change (see run): ``version`` counts the tile
        # sets; ``cost`` is the (wall, GPU) milliseconds of the last run that drew, which the
        # renderer measures and sets.
        self.version, self.drawn_version, self.draws = 0, None, 0
        # The atlas texture prepare() last probed, and whether the last draw came after it.
        self._probed, self._warm = None, False
        self._fitted = None  # digest of the visible points the tiles were last fitted to
        self.cost: tuple[float, float | None] = (0.0, None)
        lo, hi = scene.bbox()
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.extent = float(np.linalg.norm(self.hi - self.lo)) or 1.0
        self.atlas = self.depth = self.fbo = None
        self._layout()
        # unguarded (renderer/loop_limit.py): no loops, and a buffer write would turn off a
        # GPU's early depth test in the atlas's depth-tested draws
        self.programs = {ortho: glsl.program(ctx, HERE, vertex="shadow.vert",
                                             fragment="shadow.frag",
                                             defines={"SHADOW_ORTHO": int(ortho)}, guard=False)
                         for ortho in (False, True)}
        # Every mesh in one buffer: a tile is one draw (two when it leaves out an emitter's own
        # mesh), so hundreds of meshes times hundreds of tiles stay cheap.
        positions, indices, self.ranges, base = [], [], [], 0
        for mesh in scene.meshes:
            positions.append(np.asarray(mesh.positions, np.float32).reshape(-1, 3))
            idx = np.asarray(mesh.indices, np.uint32).ravel() + np.uint32(base)
            self.ranges.append((sum(len(i) for i in indices), len(idx)))
            indices.append(idx)
            base += len(positions[-1])
        self.index_count = sum(len(i) for i in indices)
        self.vaos = {}
        if self.index_count:
            vbo = ctx.buffer(np.ascontiguousarray(np.concatenate(positions)).tobytes())
            ibo = ctx.buffer(np.ascontiguousarray(np.concatenate(indices)).tobytes())
            self.vaos = {o: ctx.vertex_array(p, [(vbo, "3f", "in_position")], index_buffer=ibo,
                                             index_element_size=4)
                         for o, p in self.programs.items()}
        check_debug(ctx, "shadow setup")

    # -- tiles -----------------------------------------------------------------------------
    def _far_from(self, p) -> float:
        return float(np.max(np.linalg.norm(bbox_corners(self.lo, self.hi) - p, axis=1))) * 1.05 + 1e-3

    def _cube(self, i, rec, size):
        tan_half = 1.0 + 2.0 * EDGE_MARGIN_TEXELS / size
        near = max(NEAR_FRACTION * self.extent, 1e-9)
        far = max(self._far_from(rec.position), 2 * near)
        for axis in CUBE_FACES:
            view = look_at(rec.position, axis)
            self.tiles.append(Tile(i, view, perspective(tan_half, near, far), size, False,
                                   2.0 * tan_half / size, exclude=rec.exclude_mesh,
                                   depth_range=(near, far)))

    def _layout(self, visible=None) -> None:
        """Every light's tiles (cascades fitted to ``visible`` when given), packed into the
        atlas, which is reallocated when its size changes (a directional light's cascade
        count follows the visible depths)."""
        self.tiles, self.first_tile, self.tile_count = [], [], []
        for i, rec in enumerate(self.records):
            self.first_tile.append(len(self.tiles))
            self._tiles_for(i, rec, visible)
            self.tile_count.append(len(self.tiles) - self.first_tile[-1])
        self._pack()
        if self.atlas is not None and self.atlas.size == (self.width, self.height):
            return
        ctx = self.ctx
        for old in (self.atlas, self.depth, self.fbo):
            if old is not None:
                old.release()
        self.atlas = ctx.texture((self.width, self.height), 1, dtype="f4")
        self.atlas.filter = (ctx.NEAREST, ctx.NEAREST)
        self.atlas.repeat_x = self.atlas.repeat_y = False
        self.depth = ctx.depth_renderbuffer((self.width, self.height))
        self.fbo = ctx.framebuffer([self.atlas], self.depth)

    def _tiles_for(self, i, rec, visible=None):
        res = int(self.settings["resolution"])
        if rec.kind == lights.AREA_SAMPLE:
            self._cube(i, rec, int(self.settings["area_resolution"]))
        elif rec.kind == lights.ENV_SAMPLE:
            # Environment regions keep env_cascades: their shadows are soft and averaged over
            # every region, and each slice costs a tile per region.
            self._cascades(i, rec, self._env_size(rec), visible,
                           count=int(self.settings["env_cascades"]))
        elif rec.kind == lights.POINT or (rec.kind == lights.SPOT and rec.spread > SPOT_MAX_SINGLE_TILE):
            self._cube(i, rec, res)
        elif rec.kind == lights.SPOT:
            tan_half = math.tan(rec.spread) * (1.0 + 2.0 * EDGE_MARGIN_TEXELS / res)
            near = max(NEAR_FRACTION * self.extent, 1e-9)
            far = max(self._far_from(rec.position), 2 * near)
            self.tiles.append(Tile(i, look_at(rec.position, rec.direction),
                                   perspective(tan_half, near, far), res, False,
                                   2.0 * tan_half / res, depth_range=(near, far)))
        else:
            self._cascades(i, rec, res, visible)

    def _env_size(self, rec) -> int:
        return env_tile_size(rec.spread, int(self.settings["env_resolution"]),
                             int(self.settings["resolution"]))

    def _cascades(self, i, rec, res, visible=None, count=None):
        """Cascade tiles of directional light ``i`` (``count`` of them for an environment
        region). ``visible``: the frame's covered pixels (:class:`VisiblePoints`) when known:
        the slices are then logarithmic over the depths the camera sees, as many as that
        range needs (:func:`cascade_count`), and each tile covers only the points of its
        slice (sample-distribution shadow maps, Lauritzen et al. 2010), so equal depth ratios
        give equal texels per pixel. Without it, the practical split scheme over the scene's
        bounding box seen from the camera."""
        cam = self.camera
        view = cam.view_matrix()
        corners = bbox_corners(self.lo, self.hi)
        depths = -(corners @ view[:3, :3].T + view[:3, 3])[:, 2]
        if visible is not None:
            near = max(cam.near, visible.near * 0.98)
            far = float(np.clip(visible.far * 1.02, near * 1.01, cam.far))
            if count is None:
                count = cascade_count(near, far, int(self.settings["cascades"]), res, cam.width)
            splits = cascade_splits(near, far, count, lam=1.0)
        else:
            near = cam.near
            far = float(np.clip(depths.max(), cam.near * 1.01, cam.far))
            splits = cascade_splits(near, far, int(count or self.settings["cascades"]))
        cam_to_world = np.linalg.inv(view)
        tan_x = math.tan(math.radians(cam.x_fov) / 2)
        tan_y = tan_x / cam.aspect
        center = 0.5 * (self.lo + self.hi)
        lview = look_at(center - rec.direction * self.extent, rec.direction)
        box_l = corners @ lview[:3, :3].T + lview[:3, 3]
        view_to_light = lview @ cam_to_world
        in_light = None if visible is None else \
            visible.points @ view_to_light[:3, :3].T + view_to_light[:3, 3]
        for a, b in zip(splits[:-1], splits[1:]):
            pts = np.array([[sx * d * tan_x, sy * d * tan_y, -d, 1.0] for d in (a, b)
                            for sx in (-1, 1) for sy in (-1, 1)])
            world = (pts @ cam_to_world.T)[:, :3]
            sl = world @ lview[:3, :3].T + lview[:3, 3]
            x0, x1 = max(sl[:, 0].min(), box_l[:, 0].min()), min(sl[:, 0].max(), box_l[:, 0].max())
            y0, y1 = max(sl[:, 1].min(), box_l[:, 1].min()), min(sl[:, 1].max(), box_l[:, 1].max())
            if in_light is not None:
                # The pixels this tile serves are those the direct pass sends to it (depth in
                # the slice, which the visible depths' range brackets): their light-space box
                # is all the tile must hold; the margin covers normal offset and PCF.
                sel = visible.in_slice(a, b)
                if sel.any():
                    q = in_light[sel]
                    x0, x1 = q[:, 0].min(), q[:, 0].max()
                    y0, y1 = q[:, 1].min(), q[:, 1].max()
                    floor = MIN_TILE_PIXELS * visible.footprint(min(b, visible.far))
                    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
                    half = 0.5 * max(x1 - x0, y1 - y0, floor)
                    x0, x1, y0, y1 = cx - half, cx + half, cy - half, cy + half
            if x1 <= x0 or y1 <= y0:  # the slice misses the scene: a tiny valid tile
                x0, x1, y0, y1 = box_l[:, 0].min(), box_l[:, 0].max(), box_l[:, 1].min(), box_l[:, 1].max()
            # square texels, with the lookups' margin
            w = max(x1 - x0, y1 - y0) * (1.0 + 2.0 * self.margin / res)
            cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            zn = float(-box_l[:, 2].max()) - 0.01 * self.extent
            zf = float(-box_l[:, 2].min()) + 0.01 * self.extent
            proj = ortho(cx - w / 2, cx + w / 2, cy - w / 2, cy + w / 2, zn, zf)
            self.tiles.append(Tile(i, lview, proj, res, True, w / res, split=(a, b),
                                   depth_range=(zn, zf)))
        # the first and last cascades reach the camera's near and far planes for the lookup
        first = len(self.tiles) - (len(splits) - 1)
        self.tiles[first].split = (cam.near, self.tiles[first].split[1])
        self.tiles[-1].split = (self.tiles[-1].split[0], 3.0e38)

    def _pack(self):
        limit = max_texture_size()
        order = sorted(range(len(self.tiles)), key=lambda k: -self.tiles[k].size)
        total = sum(t.size ** 2 for t in self.tiles)
        big = self.tiles[order[0]].size if self.tiles else 1
        width = min(limit, big * max(1, math.ceil(math.sqrt(total) / big)))
        x = y = row = 0
        for k in order:
            t = self.tiles[k]
            if x + t.size > width:
                x, y, row = 0, y + row, 0
            t.x, t.y = x, y
            x += t.size
            row = max(row, t.size)
        self.width, self.height = max(width, 1), max(y + row, 1)
        if self.height > limit:
            raise RendererError(f"shadow atlas {self.width}x{self.height} exceeds "
                                f"GL_MAX_TEXTURE_SIZE {limit}; lower shadows.resolution")

    # -- GPU data for the direct pass --------------------------------------------------------
    def tile_table(self, camera) -> np.ndarray:
        """(T, 10, 4) float32: view->light-view, light projection (column-major), atlas rect
        (x0, y0, size in atlas uv, ortho), (texel scale, split near, split far, size)."""
        inv_view = np.linalg.inv(camera.view_matrix())
        out = np.zeros((max(len(self.tiles), 1), TILE_VEC4, 4), np.float32)
        for k, t in enumerate(self.tiles):
            out[k, 0:4] = (t.view @ inv_view).T
            out[k, 4:8] = t.proj.T
            out[k, 8] = (t.x / self.width, t.y / self.height, t.size / self.width, float(t.ortho))
            out[k, 9] = (t.texel, t.split[0], t.split[1], t.size)
        return out

    def fit_to_frame(self, frame) -> bool:
        """Refit the directional cascades to the points the frame's pixels cover; True when
        any tile changed (the direct pass then re-reads the tile and light tables)."""
        if not any(r.kind in (lights.DIRECTIONAL, lights.ENV_SAMPLE) for r in self.records):
            return False
        pos = frame.read("position")
        cov = frame.read("normal")[..., 3] > 0.5
        if not cov.any():
            return False
        digest = hashlib.blake2b(pos[cov].tobytes(), digest_size=16).digest()
        if digest == self._fitted:
            return False
        self._fitted = digest
        self._layout(VisiblePoints(pos[cov], self.camera))
        self.version += 1
        return True

    def prepare(self, frame=None) -> None:
        """Before a timed run, on an atlas never probed: fit the tiles to ``frame`` (a refit
        may make a new atlas, the one to probe), then draw each program once into one texel
        after clearing the whole atlas (which the next run then draws, whatever it held).
        llvmpipe makes a shader's machine code at its first draw, and the first write to a new
        atlas pays for its pages; the probe pays both outside the timed draw, so the first
        full draw after it costs what every later one does and can be reused at once
        (:meth:`run`). An atlas already probed is left to :meth:`run`'s own fit, so the frame
        is read back once a render. What a report records then, over the median of 5 warm
        draws (``python -m reports.reuse_bias``, the library's median, two runs): 1.068 and
        1.065; the second draw of an atlas never probed 1.048 and 1.001."""
        if self._probed is self.atlas:
            return
        if frame is not None:
            self.fit_to_frame(frame)
        self._begin()
        for ortho in sorted({t.ortho for t in self.tiles}):
            first = next(t for t in self.tiles if t.ortho == ortho)
            self._draw_tile(first, (first.x, first.y, 1, 1))
        self._end()
        self._probed, self.drawn_version = self.atlas, None

    def run(self, frame=None, *, reuse: bool = False) -> bool:
        """Fit the tiles to ``frame`` and draw the atlas; True when it was drawn. ``reuse``:
        keep the atlas when the tiles are the ones last drawn. The scene and the camera are
        the pass's own and never change, so equal tiles mean an equal atlas (static shadow
        maps, as an engine caches them for static lights and geometry); :attr:`cost` then
        still says what the atlas costs to make. It is reused only after a draw that did not
        pay llvmpipe's first-draw costs: one made after :meth:`prepare`, or the second."""
        if frame is not None:
            self.fit_to_frame(frame)
        if reuse and self.drawn_version == self.version and (self._warm or self.draws >= 2):
            return False
        self._warm = self._probed is self.atlas
        self._draw()
        self.drawn_version = self.version
        self.draws += 1
        return True

    def _begin(self) -> None:
        ctx = self.ctx
        self.fbo.use()
        self.fbo.clear(3.0e38, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        ctx.depth_func = "<"

    def _end(self) -> None:
        self.fbo.viewport = (0, 0, self.width, self.height)
        self.ctx.disable(self.ctx.DEPTH_TEST)
        check_debug(self.ctx, "shadow pass")

    def _draw(self) -> None:
        self._begin()
        for t in self.tiles:
            self._draw_tile(t, (t.x, t.y, t.size, t.size))
        self._end()

    def _draw_tile(self, t: Tile, viewport) -> None:
        self.fbo.viewport = viewport
        prog, vao = self.programs[t.ortho], self.vaos.get(t.ortho)
        prog["u_light_view"].write(t.view.astype(np.float32).T.tobytes())
        prog["u_light_proj"].write(t.proj.astype(np.float32).T.tobytes())
        prog["u_ortho"] = int(t.ortho)
        if "u_range" in prog:
            prog["u_range"] = tuple(float(x) for x in t.depth_range)
        if vao is None:
            return
        if t.exclude < 0:
            vao.render(vertices=self.index_count)
            return
        first, count = self.ranges[t.exclude]
        for a, n in ((0, first), (first + count, self.index_count - first - count)):
            if n:
                vao.render(vertices=n, first=a)
