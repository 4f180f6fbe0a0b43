"""Deterministic cost counters (depth fetches per ray) and wall-time benchmarks for SSR.

Fetch counts are exact integers from the GLSL tracers, so they are machine-independent: tests
assert on them. Wall time is only ever reported (:func:`benchmark`), never asserted.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from ..context import get_context
from .fields import box_field, smooth_field, surface_rays
from .rays import FETCH_KINDS, KINDS, RayTracer

FIELDS = {"smooth": smooth_field, "boxes": box_field}


def traced_length(rays: np.ndarray, result: dict) -> np.ndarray:
    """Screen distance (pixels) a ray covers before its hit, or its whole on-screen length."""
    x0, y0, x1, y1 = rays[:, 0], rays[:, 1], rays[:, 3], rays[:, 4]
    hx, hy = result["cell"][:, 0] + 0.5, result["cell"][:, 1] + 0.5
    full = np.hypot(x1 - x0, y1 - y0)
    return np.where(result["hit"], np.minimum(np.hypot(hx - x0, hy - y0), full), full)


def long_rays(rt, depth: np.ndarray, n_rays: int, min_length_px: float, seed: int,
              thickness: float) -> tuple[np.ndarray, dict, np.ndarray]:
    """The first ``n_rays`` of :func:`~renderer.ssr_harness.fields.surface_rays` over ``depth``
    (``rt``'s pyramid) whose traced length by the march is at least ``min_length_px``: the
    rays, the march's result on them and those lengths (drawn in batches until enough)."""
    height, width = depth.shape
    kept, lin, length = [], [], []
    batch, attempt = max(4 * n_rays, 1024), 0
    while sum(len(k) for k in kept) < n_rays and attempt < 64:
        rays = surface_rays(depth, batch, seed * 1000 + attempt,
                            min_length=min_length_px / max(width, height))
        a = rt.trace(rays, tracer="linear", thickness=thickness)
        lengths = traced_length(rays, a)
        ok = lengths >= min_length_px
        kept.append(rays[ok])
        lin.append({k: v[ok] for k, v in a.items()})
        length.append(lengths[ok])
        attempt += 1
    march = {k: np.concatenate([p[k] for p in lin])[:n_rays] for k in lin[0]}
    return np.concatenate(kept)[:n_rays], march, np.concatenate(length)[:n_rays]


def fetch_stats(width: int, height: int, n_rays: int = 2000, min_length_px: float = 256,
                seed: int = 0, *, field: str = "smooth", thickness: float = np.inf,
                start_level: int = 0, pyramid: str = "rg", ctx=None) -> dict:
    """Mean depth fetches per ray of the stride-1 march and of the min-Z walk.

    Depth: ``field`` (``smooth`` or ``boxes``, :mod:`renderer.ssr_harness.fields`) at ``width x
    height``. Rays: :func:`~renderer.ssr_harness.fields.surface_rays` drawn in normalised
    coordinates (the same rays at every resolution) whose traced screen length (to the hit, or
    the whole segment) is at least ``min_length_px``; the first ``n_rays`` of those are kept.
    Returns ``{"linear": mean, "hiz": mean, "ratio": hiz/linear, "rays": n, "agree": fraction
    of rays with the same hit pixel (or both missing), "hit_rate", "mean_length_px", "cover":
    mean fetches of a perfect walk (cover.glsl: the fewest any walk over the pyramid could make),
    "kinds": {kind: mean per ray}}``: the walk's counters (:data:`~renderer.ssr_harness.rays.KINDS`;
    the first five sum to ``hiz``), from the counting build, which must give the same hits and
    fetches as the plain one (checked). ``pyramid``: what the walk reads
    (:data:`renderer.ssr.tracers.PYRAMIDS`).
    """
    if field not in FIELDS:
        raise ValueError(f"field must be one of {', '.join(FIELDS)}; got {field!r}")
    ctx = ctx or get_context()
    depth = FIELDS[field](width, height, seed)
    rt = RayTracer(ctx, width, height)
    opts = dict(thickness=thickness)
    try:
        rt.hiz.build_from_array(depth)
        rays, lin, length = long_rays(rt, depth, n_rays, min_length_px, seed, thickness)
        walk = rt.trace(rays, tracer="hiz", start_level=start_level, pyramid=pyramid, **opts)
        fl, fh = lin["fetches"], walk["fetches"]
        hl, hh = lin["hit"], walk["hit"]
        cl, ch = lin["cell"], walk["cell"]
        agree = (hl == hh) & (~hl | (cl == ch).all(axis=1))
        counted = rt.trace(rays, tracer="hiz", start_level=start_level, kinds=True,
                           pyramid=pyramid, **opts)
        for key, plain in (("fetches", fh), ("hit", hh), ("cell", ch)):
            if not np.array_equal(counted[key], plain):
                raise RuntimeError(f"the walk's counting build differs from the plain one in "
                                   f"{key!r} on {int((counted[key] != plain).sum())} values")
        by_kind = counted["kinds"]
        assert (by_kind[:, :FETCH_KINDS].sum(1) == fh).all()
        cover = rt.trace(rays, tracer="cover", **opts)["fetches"]
        return {"linear": float(fl.mean()), "hiz": float(fh.mean()),
                "ratio": float(fh.mean() / max(fl.mean(), 1e-12)), "rays": int(len(fl)),
                "agree": float(agree.mean()), "hit_rate": float(hl.mean()),
                "mean_length_px": float(length.mean()),
                "cover": float(cover.mean()),
                "kinds": {k: float(v) for k, v in zip(KINDS, by_kind.mean(0))}}
    finally:
        rt.release()


def benchmark(width: int = 1024, height: int = 1024, scene: str = "mirror-floor", *,
              repeats: int = 5, warmup: int = 1, settings: dict | None = None,
              tracers=("hiz", "linear"), ctx=None) -> dict:
    """Wall time of the SSR pass with each tracer on one G-buffer of ``scene``.

    Both tracers run on the same frame in the same process, interleaved repeat by repeat;
    each sample is bracketed by ``ctx.finish()`` (PassTimer); the median of ``repeats`` after
    ``warmup`` is reported. Returns ``{tracer: {"hiz_ms", "trace_ms", "total_ms", "fetches",
    "fetches_per_pixel", "hit_rate"}, "speedup": linear total / hiz total, "gl": renderer string,
    ...}``. A benchmark, never a test: numbers depend on the machine.
    """
    from ..context import info
    from ..ssr import SSRPass
    from ..ssr.pass_ import traced_pixels
    from ..timing import PassTimer
    from .frames import read, scene_frame

    ctx = ctx or get_context()
    renderer, frame = scene_frame(scene, width, height)
    passes = {t: SSRPass(ctx, width, height, tracer=t, settings=settings) for t in tracers}
    timers = {t: PassTimer(ctx) for t in tracers}
    samples = {t: [] for t in tracers}
    outs = {}
    for i in range(warmup + repeats):
        for t in tracers:
            timers[t].enabled = i >= warmup
            t0 = time.perf_counter()
            outs[t] = passes[t].run(frame, renderer.camera, renderer.material_buffer, timers[t])
            ctx.finish()
            if i >= warmup:
                samples[t].append((time.perf_counter() - t0) * 1e3)
    result = {"scene": scene, "size": [width, height], "repeats": repeats, "warmup": warmup,
              "gl": info().get("GL_RENDERER")}
    for t in tracers:
        med = timers[t].medians()
        it = read(outs[t]["iterations"], width, height)
        traced = traced_pixels(frame.read("material"), frame.read("normal"))
        result[t] = {"hiz_ms": med["hiz"]["wall_ms"], "trace_ms": med[f"ssr-{t}"]["wall_ms"],
                     "total_ms": statistics.median(samples[t]),
                     "fetches": int(it.sum()),
                     "fetches_per_pixel": float(it[traced].mean()) if traced.any() else 0.0,
                     "hit_rate": float(read(outs[t]["hit_mask"], width, height)[traced].mean())
                     if traced.any() else 0.0}
        passes[t].release()
    if "hiz" in result and "linear" in result:
        result["speedup"] = result["linear"]["total_ms"] / max(result["hiz"]["total_ms"], 1e-9)
        result["trace_speedup"] = (result["linear"]["trace_ms"]
                                   / max(result["hiz"]["trace_ms"], 1e-9))
    return result
