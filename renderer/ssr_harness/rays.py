"""The SSR tracers on given screen-space rays over any depth buffer.

``trace_rays`` runs the same GLSL (``renderer/ssr/trace.glsl``) that the SSR pass runs, on an
SSBO of rays, and returns the hit pixel, the hit flag and the exact number of depth fetches per
ray. The equivalence tests, :func:`renderer.ssr_harness.fetch_stats` and ``ssgi bench`` use it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..context import check, check_debug, get_context
from ..glsl import compute
from ..hiz import HiZ
from ..ssr import tracers
from ..ssr.pass_ import HIT_DEPTH_SCALE
from ..ssr.tracers import SSR_BIG, SSR_HIZ_UNIT, TRACERS

HERE = Path(__file__).parent
LOCAL_SIZE = 64  # work-group size of rays.comp and view_rays.comp
# SSBO binding points of rays.comp and view_rays.comp; these and LOCAL_SIZE are injected under
# the same names.
RAYS_BINDING = 2  # in: two vec4 per ray
HITS_BINDING = 3  # out: ivec4 (hit x, hit y, fetches, hit) per ray
SEGMENTS_BINDING = 4  # out (view_rays.comp): vec4 screen segment per ray


def defines() -> dict:
    """The ``#define``s of rays.comp and view_rays.comp (the tracers' own included)."""
    return {**tracers.defines(), "LOCAL_SIZE": LOCAL_SIZE, "RAYS_BINDING": RAYS_BINDING,
            "HITS_BINDING": HITS_BINDING, "SEGMENTS_BINDING": SEGMENTS_BINDING}


class RayTracer:
    """Both tracers over one pyramid; ``hiz`` is refilled by the caller or from an array. The
    pyramid's ``hit_limit`` must be >= the ``max_hit`` given to :meth:`trace` (equal: the
    walk skips the most)."""

    def __init__(self, ctx, width: int, height: int, hiz: HiZ | None = None):
        self.ctx = ctx
        self.hiz = hiz or HiZ(ctx, width, height)
        self.shader = compute(ctx, HERE, "rays.comp", defines())

    def trace(self, rays: np.ndarray, *, tracer: str, thickness: float = np.inf,
              max_hit: float = np.inf, stride: int = 1, jitter: float = 0.0,
              max_steps: int = 1 << 20, start_level: int = 0) -> dict:
        """``rays``: (N, 6) float32 ``x0, y0, k0, x1, y1, k1`` (pixels from the bottom-left
        corner, k = 1 / linear depth > 0). Returns ``cell`` (N, 2) int, ``hit`` (N,) bool,
        ``fetches`` (N,) int."""
        if tracer not in TRACERS:
            raise ValueError(f"tracer must be one of {', '.join(TRACERS)}; got {tracer!r}")
        rays = np.asarray(rays, np.float32)
        if rays.ndim != 2 or rays.shape[1] != 6:
            raise ValueError(f"rays must be (N, 6); got {rays.shape}")
        if not np.isfinite(rays).all() or (rays[:, [2, 5]] <= 0).any():
            raise ValueError("rays must be finite with k = 1/depth > 0")
        n = len(rays)
        if n == 0:
            return {"cell": np.zeros((0, 2), int), "hit": np.zeros(0, bool), "fetches": np.zeros(0, int)}
        packed = np.zeros((n, 2, 4), np.float32)
        packed[:, 0, :3], packed[:, 1, :3] = rays[:, :3], rays[:, 3:]
        src = self.ctx.buffer(packed.tobytes())
        dst = self.ctx.buffer(reserve=n * 16)
        try:
            src.bind_to_storage_buffer(RAYS_BINDING)
            dst.bind_to_storage_buffer(HITS_BINDING)
            self.hiz.texture.use(SSR_HIZ_UNIT)
            s = self.shader
            s["u_hiz"] = SSR_HIZ_UNIT
            s["u_size"] = (self.hiz.width, self.hiz.height)
            s["u_top"] = self.hiz.levels - 1
            s["u_thickness"] = float(min(thickness, SSR_BIG))
            s["u_max_hit"] = float(min(max_hit, SSR_BIG))
            s["u_tracer"] = TRACERS[tracer]
            s["u_count"] = n
            s["u_stride"] = int(stride)
            s["u_jitter"] = float(jitter)
            s["u_max_steps"] = int(max_steps)
            s["u_start_level"] = int(start_level)
            s.run((n + LOCAL_SIZE - 1) // LOCAL_SIZE)
            self.ctx.memory_barrier()
            out = np.frombuffer(dst.read(), np.int32).reshape(n, 4)
            check_debug(self.ctx, f"ssr {tracer} rays")
        finally:
            src.release()
            dst.release()
        return {"cell": out[:, :2].astype(int), "hit": out[:, 3] == 1,
                "fetches": out[:, 2].astype(int)}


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
        rt.hiz.release()
        rt.shader.release()
        check(ctx, "trace_rays")


def trace_view_rays(hiz: HiZ, camera, origins: np.ndarray, directions: np.ndarray, *,
                    tracer: str, thickness: float = np.inf, max_distance: float = 1e4,
                    max_hit: float | None = None, max_steps: int = 1 << 20, ctx=None) -> dict:
    """The SSR pass's ray set-up and tracer on view-space rays over ``hiz`` (already built).

    Returns ``cell``, ``hit``, ``fetches`` as :meth:`RayTracer.trace` plus ``segment`` (N, 4):
    the clipped screen segment ``x0, y0, x1, y1`` (-1 where no part of the ray is in front of
    the near plane)."""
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
        hiz.texture.use(SSR_HIZ_UNIT)
        proj = camera.projection_matrix()
        values = {"u_hiz": SSR_HIZ_UNIT, "u_size": (hiz.width, hiz.height),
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
        src.release(), dst.release(), seg.release(), shader.release()
    return {"cell": out[:, :2].astype(int), "hit": out[:, 3] == 1,
            "fetches": out[:, 2].astype(int), "segment": segment.copy()}
