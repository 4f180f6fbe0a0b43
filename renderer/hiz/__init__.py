"""Min-depth (min-Z) pyramid, exactly conservative at every size, with a max channel.

Footprint (the definition every tracer relies on): level 0 is the linear depth image itself,
``w x h``. Level ``k`` has ``ceil(w / 2^k) x ceil(h / 2^k)`` texels and texel ``(i, j)`` of level
``k`` holds the minimum of the level-0 pixels ``[i*2^k, (i+1)*2^k) x [j*2^k, (j+1)*2^k)``
clipped to the image. Level ``k+1`` is built from level ``k`` by a 2x2 reduction whose fetches
are clipped to level ``k``'s extent, so the last row/column of an odd level is never dropped;
the cells of every level are power-of-two aligned, which is what the stackless walk needs
(the level-``L`` cell of pixel ``(x, y)`` is ``(x >> L, y >> L)``). The top level is 1x1.

Channels: r = the minimum depth of the footprint (the min-Z pyramid proper); g = the maximum
depth of the footprint's *hittable* pixels (depth <= ``hit_limit``; 0 when it has none). The
walk skips a cell when the ray stays in front of r, or behind g + thickness.

Children bounds (``quads=True``, what the walk reads with ``pyramid = "quads"``): texel
``(i, j)`` of GL mip ``k - 1`` of ``quads`` (an RGBA32F texture a quarter of the padded width
and height, its 32-bit words read as bits) holds the bounds of the 4 level-``k`` children of
level-``k+1`` cell ``(i, j)``, for ``1 <= k <= top - 1``: child ``(2i + a, 2j + b)`` in
component ``a + 2b``, min (low 16 bits) and max (high 16 bits) as half floats rounded outwards
(min down, max up). One read answers for 4 cells, and a test on them can only fail more often
than the exact one, never skip a pixel it would not. A child outside the level is
``QUAD_EMPTY`` (min +inf, max 0: never entered). Level 0 has none: its test is on the exact
depth, one pixel per fetch (children bounds there made the walk fetch more, not less:
``renderer/ssr_harness/layouts.py``). Why float words: GL cannot build the mip chain of an
integer texture, and these words are never NaN (their high half is a max, never a half NaN).
A positive max below half's smallest normal (2^-14) is stored as that normal, so a word is a
float denormal only when its max is 0: a cell without a hittable pixel (the background).
Hardware that flushed such words to zero would read bounds (0, 0), still outward for those
cells (more descents, the same hits); llvmpipe keeps them.

Storage: one RG32F texture of ``next_pow2(w) x next_pow2(h)`` with a full GL mip chain; level
``k`` lives in the lower-left ``ceil(w/2^k) x ceil(h/2^k)`` texels of GL mip ``k`` (GL's own
mip sizes are ``floor``, too small for odd sizes, hence the padding). The padding is never read.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import frame as _frame
from ..context import check, check_debug, check_size
from ..glsl import compute

HERE = Path(__file__).parent
LOCAL_SIZE = 8  # compute work-group edge
# Binding points of copy_depth.comp and reduce.comp; these and LOCAL_SIZE are injected under
# the same names.
HIZ_POSITION_UNIT = 0  # copy_depth.comp: texture unit of the G-buffer position
HIZ_SRC_IMAGE = 0  # reduce.comp: image unit of level k - 1 (read)
HIZ_DST_IMAGE = 1  # both: image unit of the level written
HIZ_QUADS_IMAGE = 2  # reduce.comp with HIZ_QUADS: image unit of the children bounds written
# A missing child's bounds: half +inf (0x7C00) as its min, 0 as its max.
QUAD_EMPTY = 0x7C00
# Half's smallest normal, 2^-14, and its bits: the least positive max stored.
HALF_MIN_NORMAL, HALF_MIN_NORMAL_BITS = 2.0 ** -14, 0x0400


def level_sizes(width: int, height: int) -> list[tuple[int, int]]:
    """``[(w_k, h_k), ...]`` from level 0 to the 1x1 top: ``w_k = ceil(w / 2^k)``."""
    sizes = [(int(width), int(height))]
    while sizes[-1] != (1, 1):
        w, h = sizes[-1]
        sizes.append(((w + 1) // 2, (h + 1) // 2))
    return sizes


def _next_pow2(n: int) -> int:
    return 1 << max(0, (int(n) - 1).bit_length())


def reference(depth: np.ndarray, *, maximum: bool = False,
              hit_limit: float = np.inf) -> list[np.ndarray]:
    """Numpy reference: every level as the exact minimum over its footprint (rows as given);
    ``maximum=True``: the maximum over the footprint's pixels with depth <= ``hit_limit``."""
    depth = np.asarray(depth, np.float32)
    h, w = depth.shape
    if maximum:
        depth = np.where(depth <= hit_limit, depth, np.float32(0))
    out = []
    for k, (wk, hk) in enumerate(level_sizes(w, h)):
        s = 1 << k
        pad = np.full((hk * s, wk * s), -np.inf if maximum else np.inf, np.float32)
        pad[:h, :w] = depth
        blocks = pad.reshape(hk, s, wk, s)
        out.append(blocks.max(axis=(1, 3)) if maximum else blocks.min(axis=(1, 3)))
    return out


class HiZ:
    """The pyramid of one render size; ``build_*`` refills it, ``texture`` is what tracers read."""

    def __init__(self, ctx, width: int, height: int, *, quads: bool = False):
        check_size(width, height)
        self.ctx, self.width, self.height = ctx, int(width), int(height)
        self.sizes = level_sizes(width, height)
        self.levels = len(self.sizes)
        self.padded = (_next_pow2(width), _next_pow2(height))
        self.texture = ctx.texture(self.padded, 2, dtype="f4")
        # Allocates GL mips 0..levels-1 (storage only; contents are overwritten below).
        self.texture.build_mipmaps(0, self.levels - 1)
        self.texture.filter = (ctx.NEAREST_MIPMAP_NEAREST, ctx.NEAREST)
        self.texture.repeat_x = self.texture.repeat_y = False
        defs = {"LOCAL_SIZE": LOCAL_SIZE, "HIZ_POSITION_UNIT": HIZ_POSITION_UNIT,
                "HIZ_SRC_IMAGE": HIZ_SRC_IMAGE, "HIZ_DST_IMAGE": HIZ_DST_IMAGE,
                **_frame.defines()}
        self.quads = None
        if quads:  # allocated for any size (a sampler is bound); read only between 0 and top
            self.quads = ctx.texture((max(1, self.padded[0] // 4), max(1, self.padded[1] // 4)),
                                     4, dtype="f4")
            if self.levels > 3:
                self.quads.build_mipmaps(0, self.levels - 3)
            self.quads.filter = (ctx.NEAREST_MIPMAP_NEAREST, ctx.NEAREST)
            self.quads.repeat_x = self.quads.repeat_y = False
        self._reduce = compute(ctx, HERE, "reduce.comp", defs)
        self._copy = compute(ctx, HERE, "copy_depth.comp", defs)
        quad_defs = {"HIZ_QUADS": 1, "HIZ_QUADS_IMAGE": HIZ_QUADS_IMAGE, "QUAD_EMPTY": QUAD_EMPTY,
                     "HALF_MIN_NORMAL": HALF_MIN_NORMAL,
                     "HALF_MIN_NORMAL_BITS": HALF_MIN_NORMAL_BITS}
        self._reduce_quads = (None if self.quads is None else
                              compute(ctx, HERE, "reduce.comp", {**defs, **quad_defs}))
        check(ctx, "hiz allocation")

    def _groups(self, w: int, h: int) -> tuple[int, int]:
        return (w + LOCAL_SIZE - 1) // LOCAL_SIZE, (h + LOCAL_SIZE - 1) // LOCAL_SIZE

    def _reduce_all(self) -> None:
        for k in range(1, self.levels):
            (sw, sh), (dw, dh) = self.sizes[k - 1], self.sizes[k]
            # From level 2 on, the children (level k - 1) bounds too, into mip k - 2.
            shader = self._reduce if self.quads is None or k < 2 else self._reduce_quads
            self.texture.bind_to_image(HIZ_SRC_IMAGE, read=True, write=False, level=k - 1)
            self.texture.bind_to_image(HIZ_DST_IMAGE, read=False, write=True, level=k)
            if shader is not self._reduce:
                self.quads.bind_to_image(HIZ_QUADS_IMAGE, read=False, write=True, level=k - 2)
            shader["u_src_size"] = (sw, sh)
            shader["u_dst_size"] = (dw, dh)
            shader.run(*self._groups(dw, dh))
            self.ctx.memory_barrier()
        check_debug(self.ctx, "hiz reduction")

    def build_from_position(self, position, hit_limit: float = np.inf) -> None:
        """Level 0 from the G-buffer ``position`` texture (w = linear depth), then reduce."""
        position.use(HIZ_POSITION_UNIT)
        self._copy["u_hit_limit"] = float(min(hit_limit, 3e38))
        self.texture.bind_to_image(HIZ_DST_IMAGE, read=False, write=True, level=0)
        self._copy["u_position"] = HIZ_POSITION_UNIT
        self._copy["u_size"] = (self.width, self.height)
        self._copy.run(*self._groups(self.width, self.height))
        self.ctx.memory_barrier()
        self._reduce_all()

    def build_from_array(self, depth: np.ndarray, hit_limit: float = np.inf) -> None:
        """Level 0 from a (H, W) linear-depth array whose row 0 is the GL bottom row."""
        depth = np.ascontiguousarray(depth, np.float32)
        if depth.shape != (self.height, self.width):
            raise ValueError(f"depth must be {self.height}x{self.width}; got {depth.shape}")
        if not np.isfinite(depth).all():
            raise ValueError("depth must be finite (background: BACKGROUND_DEPTH_SCALE * far)")
        rg = np.stack([depth, np.where(depth <= hit_limit, depth, np.float32(0))], axis=-1)
        self.texture.write(rg.astype(np.float32).tobytes(),
                           viewport=(0, 0, self.width, self.height), level=0)
        self._reduce_all()

    def read_level(self, k: int, channel: int = 0) -> np.ndarray:
        """Level ``k`` as (h_k, w_k) float32, row 0 = GL bottom row; channel 0 = min, 1 = max."""
        pw, ph = max(1, self.padded[0] >> k), max(1, self.padded[1] >> k)
        data = np.frombuffer(self.texture.read(level=k), np.float32).reshape(ph, pw, 2)
        w, h = self.sizes[k]
        return data[:h, :w, channel].copy()

    def read_quads(self, k: int) -> np.ndarray:
        """The children bounds of level ``k``'s cells (``1 <= k <= top - 1``): (h_k, w_k, 2)
        float32 (min, max) decoded from the half floats, row 0 = GL bottom row."""
        if self.quads is None or not 1 <= k < self.levels - 1:
            raise ValueError(f"children bounds exist for levels 1..{self.levels - 2} of a "
                             f"pyramid built with quads=True; got level {k}")
        pw, ph = max(1, self.padded[0] >> (k + 1)), max(1, self.padded[1] >> (k + 1))
        words = np.frombuffer(self.quads.read(level=k - 1), np.uint32)  # float words as bits
        texels = words.reshape(ph, pw, 2, 2)
        halves = np.stack([texels & 0xFFFF, texels >> 16], axis=-1).astype(np.uint16)
        # texel (j, i), component a + 2b -> child (2j + b, 2i + a)
        cells = halves.view(np.float16).transpose(0, 2, 1, 3, 4).reshape(2 * ph, 2 * pw, 2)
        w, h = self.sizes[k]
        return cells[:h, :w].astype(np.float32)

    def use(self, hiz_unit: int, quads_unit: int | None = None) -> None:
        """Binds the pyramid (and, given a unit, the children bounds) for a tracer to read."""
        self.texture.use(hiz_unit)
        if quads_unit is not None:
            if self.quads is None:
                raise ValueError("this pyramid was built without children bounds (quads=True)")
            self.quads.use(quads_unit)

    def release(self) -> None:
        if self.quads is not None:
            self.quads.release()
        self.texture.release()  # the shaders are glsl's, shared with other pyramids
