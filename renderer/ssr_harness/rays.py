"""The SSR tracers on given screen-space rays over any depth buffer.

``trace_rays`` runs the same GLSL (``renderer/ssr/trace.glsl``) that the SSR pass runs, on an
SSBO of rays, and returns the hit pixel, the hit flag and the exact number of depth fetches per
ray; on request also the walk's fetches by kind (a counting build of the same shader) or the
fetches of a perfect walk (``cover.glsl``, the lower bound). The equivalence tests,
:func:`renderer.ssr_harness.fetch_stats` and ``ssgi bench`` use it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..context import check, check_debug, get_context
from ..glsl import compute
from ..hiz import HiZ
from ..ssr import tracers
from ..ssr.pass_ import HIT_DEPTH_SCALE
from ..ssr.tracers import SSR_BIG, SSR_HIZ_UNIT, SSR_QUADS_UNIT, TRACERS

HERE = Path(__file__).parent
LOCAL_SIZE = 64  # work-group size of rays.comp and view_rays.comp
# SSBO binding points of rays.comp and view_rays.comp; these and LOCAL_SIZE are injected under
# the same names.
RAYS_BINDING = 2  # in: two vec4 per ray
HITS_BINDING = 3  # out: ivec4 (hit x, hit y, fetches, hit) per ray
SEGMENTS_BINDING = 4  # out (view_rays.comp): vec4 screen segment per ray
KINDS_BINDING = 5  # out (rays.comp built with SSR_COUNT_KINDS): len(KINDS) ints per ray
# The walk's counters, in this order (trace.glsl counts into index i under SSR_KIND_<NAME> = i,
# defines given to rays.comp's counting build only; the passes never count). The first
# FETCH_KINDS say how the walk reached each cell whose bounds it fetched (they sum to the
# fetches): its first test, a climb after a skip, the next cell at the same level after a
# narrow skip, a finer coarse cell after a failed test, a level-0 pixel. Then per ray: fetched
# coarse cells that could not be skipped (the walk's overhead over a perfect cover), the
# level-0 test that found the hit, and events that cost no fetch: re-tests answered by the
# remembered cell, bounds answered by a texel the walk holds (pyramid "quads", and the counted
# layouts), moves to where the ray enters a failed cell's depth range, descents by two levels,
# skips by the max channel (the ray behind max + thickness).
KINDS = ("start", "ascent", "lateral", "descent", "level0", "failed", "final", "reused", "held",
         "advance", "double_descent", "behind")
FETCH_KINDS = 5


def defines(pyramid: str = "rg") -> dict:
    """The ``#define``s of rays.comp and view_rays.comp (the tracers' own, for a walk over
    ``pyramid``: :data:`renderer.ssr.tracers.PYRAMIDS`, included)."""
    return {**tracers.defines(pyramid), "LOCAL_SIZE": LOCAL_SIZE,
            "RAYS_BINDING": RAYS_BINDING, "HITS_BINDING": HITS_BINDING,
            "SEGMENTS_BINDING": SEGMENTS_BINDING, "KINDS_BINDING": KINDS_BINDING}


def counting_defines(pyramid: str = "rg") -> dict:
    """:func:`defines` plus the kind counters of rays.comp's counting build."""
    return {**defines(pyramid), "SSR_COUNT_KINDS": 1, "SSR_KINDS": len(KINDS),
            **{f"SSR_KIND_{k.upper()}": i for i, k in enumerate(KINDS)}}


# Other layouts of the pyramid the walk's reads are counted over (trace.glsl's SSR_LAYOUT, in
# the counting build; :mod:`renderer.ssr_harness.layouts`), and what the walk holds of them.
LAYOUTS = {"pairs": 1, "quads": 2}
HOLDS = {"last": 0, "levels": 1}
# One held texel per level, and one for the level above the top (quads keep the top's bounds
# there): pyramids of up to 2^15 pixels a side.
LAYOUT_LEVELS = 17


def layout_defines(layout: str, hold: str) -> dict:
    """:func:`counting_defines` plus those of the walk counting its reads over ``layout``."""
    if layout not in LAYOUTS or hold not in HOLDS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)} and hold one of "
                         f"{', '.join(HOLDS)}; got {layout!r}, {hold!r}")
    return {**counting_defines("rg"), "SSR_LAYOUT": LAYOUTS[layout],
            "SSR_LAYOUT_HOLD": HOLDS[hold],
            **{f"SSR_LAYOUT_{k.upper()}": v for k, v in LAYOUTS.items()},
            **{f"SSR_HOLD_{k.upper()}": v for k, v in HOLDS.items()},
            "SSR_LAYOUT_LEVELS": LAYOUT_LEVELS}


# The tracers :meth:`RayTracer.trace` runs: the pass's two, and "cover", the perfect walk of
# cover.glsl (the fewest fetches a walk over the pyramid could make; a lower bound, no pass has it).
HARNESS_TRACERS = (*TRACERS, "cover")


class RayTracer:
    """The tracers over one pyramid; ``hiz`` is refilled by the caller or from an array. The
    pyramid's ``hit_limit`` must be >= the ``max_hit`` given to :meth:`trace` (equal: the
    walk skips the most)."""

    def __init__(self, ctx, width: int, height: int, hiz: HiZ | None = None):
        self.ctx = ctx
        self.hiz = hiz or HiZ(ctx, width, height, quads=True)  # either walk can read it
        self._variants = {}  # the builds of rays.comp, made on first use

    def _shader(self, variant, pyramid: str):
        key = (variant, pyramid)
        if key not in self._variants:
            extra = (counting_defines(pyramid) if variant == "kinds" else
                     layout_defines(*variant[1:]) if isinstance(variant, tuple) else
                     {**defines(pyramid), "SSR_COVER": 1} if variant == "cover" else
                     defines(pyramid))
            self._variants[key] = compute(self.ctx, HERE, "rays.comp", extra)
        return self._variants[key]

    def trace(self, rays: np.ndarray, *, tracer: str, thickness: float = np.inf,
              max_hit: float = np.inf, stride: int = 1, jitter: float = 0.0,
              max_steps: int = 1 << 20, start_level: int = 0, kinds: bool = False,
              layout: tuple[str, str] | None = None, pyramid: str = "rg") -> dict:
        """``rays``: (N, 6) float32 ``x0, y0, k0, x1, y1, k1`` (pixels from the bottom-left
        corner, k = 1 / linear depth > 0); ``tracer`` one of :data:`HARNESS_TRACERS`. Returns
        ``cell`` (N, 2) int, ``hit`` (N,) bool, ``fetches`` (N,) int; with ``kinds`` (the walk,
        ``"hiz"``, only) also ``kinds`` (N, len(KINDS)) int, from rays.comp's counting build
        (the same walk, compiled with its counters). ``layout`` ((layout, hold) of
        :data:`LAYOUTS` and :data:`HOLDS`, with ``kinds``): ``fetches`` and ``kinds`` count the
        texels the same walk would read over that layout (:mod:`renderer.ssr_harness.layouts`;
        the walk over the RG32F pyramid). ``pyramid``: what the walk reads
        (:data:`renderer.ssr.tracers.PYRAMIDS`)."""
        if tracer not in HARNESS_TRACERS:
            raise ValueError(f"tracer must be one of {', '.join(HARNESS_TRACERS)}; got {tracer!r}")
        if kinds and tracer != "hiz":
            raise ValueError(f"kinds are counted by the walk ('hiz') only; got tracer {tracer!r}")
        if layout is not None and not kinds:
            raise ValueError("a layout's reads are counted by the counting build: pass kinds=True")
        if layout is not None:
            layout_defines(*layout)  # a bad name fails before anything is built
            if pyramid != "rg":
                raise ValueError("a layout's reads are counted over the RG32F walk's: "
                                 f"pyramid must be 'rg' with a layout; got {pyramid!r}")
        defines(pyramid)
        if pyramid == "quads" and self.hiz.quads is None:
            raise ValueError("the quads walk reads children bounds: give the tracer a pyramid "
                             "built with HiZ(..., quads=True)")
        rays = np.asarray(rays, np.float32)
        if rays.ndim != 2 or rays.shape[1] != 6:
            raise ValueError(f"rays must be (N, 6); got {rays.shape}")
        if not np.isfinite(rays).all() or (rays[:, [2, 5]] <= 0).any():
            raise ValueError("rays must be finite with k = 1/depth > 0")
        n = len(rays)
        if n == 0:
            out = {"cell": np.zeros((0, 2), int), "hit": np.zeros(0, bool),
                   "fetches": np.zeros(0, int)}
            return {**out, "kinds": np.zeros((0, len(KINDS)), int)} if kinds else out
        s = self._shader(("layout", *layout) if layout is not None else
                         "kinds" if kinds else "cover" if tracer == "cover" else None, pyramid)
        packed = np.zeros((n, 2, 4), np.float32)
        packed[:, 0, :3], packed[:, 1, :3] = rays[:, :3], rays[:, 3:]
        src = self.ctx.buffer(packed.tobytes())
        dst = self.ctx.buffer(reserve=n * 16)
        counts = self.ctx.buffer(reserve=n * 4 * len(KINDS)) if kinds else None
        try:
            src.bind_to_storage_buffer(RAYS_BINDING)
            dst.bind_to_storage_buffer(HITS_BINDING)
            if kinds:
                counts.bind_to_storage_buffer(KINDS_BINDING)
            tracers.bind(self.hiz)
            values = {"u_hiz": SSR_HIZ_UNIT, "u_quads": SSR_QUADS_UNIT,
                      "u_size": (self.hiz.width, self.hiz.height), "u_top": self.hiz.levels - 1,
                      "u_thickness": float(min(thickness, SSR_BIG)),
                      "u_max_hit": float(min(max_hit, SSR_BIG)),
                      "u_tracer": TRACERS.get(tracer, -1), "u_count": n, "u_stride": int(stride),
                      "u_jitter": float(jitter), "u_max_steps": int(max_steps),
                      "u_start_level": int(start_level)}
            for k, v in values.items():
                if k in s:  # the cover build has no use for the tracer's own uniforms
                    s[k] = v
            s.run((n + LOCAL_SIZE - 1) // LOCAL_SIZE)
            self.ctx.memory_barrier()
            out = np.frombuffer(dst.read(), np.int32).reshape(n, 4)
            by_kind = (np.frombuffer(counts.read(), np.int32).reshape(n, len(KINDS))
                       if kinds else None)
            check_debug(self.ctx, f"ssr {tracer} rays")
        finally:
            src.release()
            dst.release()
            if counts is not None:
                counts.release()
        result = {"cell": out[:, :2].astype(int), "hit": out[:, 3] == 1,
                  "fetches": out[:, 2].astype(int)}
        if kinds:
            result["kinds"] = by_kind.astype(int)
        return result

    def release(self):
        """The pyramid (the shader's builds are glsl's, shared by every tracer of their text)."""
        self.hiz.release()
        self._variants.clear()


def trace_rays(depth: np.ndarray, rays: np.ndarray, *, tracer: str, ctx=None, **options) -> dict:
    """Trace ``rays`` over the (H, W) linear ``depth`` (row 0 = bottom) with ``tracer``
    (``"linear"`` or ``"hiz"``); ``options`` as :meth:`RayTracer.trace`."""
    ctx = ctx or get_context()
    depth = np.asarray(depth, np.float32)
    rt = RayTracer(ctx, depth.shape[1], depth.shape[0])
    try:
        rt.hiz.build_from_array(depth, hit_limit=options.get("max_hit", np.inf))
        return rt.trace(rays, tracer=tracer, **options)
    finally:
        rt.release()
        check(ctx, "trace_rays")


def trace_view_rays(hiz: HiZ, camera, origins: np.ndarray, directions: np.ndarray, *,
                    tracer: str, thickness: float = np.inf, max_distance: float = 1e4,
                    max_hit: float | None = None, max_steps: int = 1 << 20, ctx=None) -> dict:
    """The SSR pass's ray set-up and tracer on view-space rays over ``hiz`` (already built).

    Returns ``cell``, ``hit``, ``fetches`` as :meth:`RayTracer.trace` plus ``segment`` (N, 4):
    the clipped screen segment ``x0, y0, x1, y1`` (-1 where no part of the ray is in front of
    the near plane; both ends at the off-screen origin where the ray never enters the screen)."""
    ctx = ctx or get_context()
    o = np.asarray(origins, np.float32).reshape(-1, 3)
    d = np.asarray(directions, np.float32).reshape(-1, 3)
    n = len(o)
    packed = np.zeros((n, 2, 4), np.float32)
    packed[:, 0, :3], packed[:, 1, :3] = o, d
    shader = compute(ctx, HERE, "view_rays.comp", defines())
    src = ctx.buffer(packed.tobytes())
    dst, seg = ctx.buffer(reserve=max(n, 1) * 16), ctx.buffer(reserve=max(n, 1) * 16)
    try:
        src.bind_to_storage_buffer(RAYS_BINDING)
        dst.bind_to_storage_buffer(HITS_BINDING)
        seg.bind_to_storage_buffer(SEGMENTS_BINDING)
        tracers.bind(hiz)
        proj = camera.projection_matrix()
        values = {"u_hiz": SSR_HIZ_UNIT, "u_quads": SSR_QUADS_UNIT,
                  "u_size": (hiz.width, hiz.height),
                  "u_top": hiz.levels - 1, "u_thickness": float(min(thickness, SSR_BIG)),
                  "u_max_hit": float(camera.far * HIT_DEPTH_SCALE if max_hit is None else max_hit),
                  "u_proj": tuple(np.asarray(proj, np.float32).T.ravel()),
                  "u_near": float(camera.near), "u_max_distance": float(max_distance),
                  "u_tracer": TRACERS[tracer], "u_count": n, "u_max_steps": int(max_steps)}
        for k, v in values.items():
            if k in shader:
                shader[k] = v
        shader.run((n + LOCAL_SIZE - 1) // LOCAL_SIZE)
        ctx.memory_barrier()
        out = np.frombuffer(dst.read(), np.int32).reshape(-1, 4)[:n]
        segment = np.frombuffer(seg.read(), np.float32).reshape(-1, 4)[:n]
        check_debug(ctx, f"ssr {tracer} view rays")
    finally:
        src.release(), dst.release(), seg.release()
    return {"cell": out[:, :2].astype(int), "hit": out[:, 3] == 1,
            "fetches": out[:, 2].astype(int), "segment": segment.copy()}
