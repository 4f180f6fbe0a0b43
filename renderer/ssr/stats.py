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
from .rays import RayTracer

FIELDS = {"smooth": smooth_field, "boxes": box_field}


def traced_length(rays: np.ndarray, result: dict) -> np.ndarray:
    """Screen distance (pixels) a ray covers before its hit, or its whole on-screen length."""
    x0, y0, x1, y1 = rays[:, 0], rays[:, 1], rays[:, 3], rays[:, 4]
    hx, hy = result["cell"][:, 0] + 0.5, result["cell"][:, 1] + 0.5
    full = np.hypot(x1 - x0, y1 - y0)
    return np.where(result["hit"], np.minimum(np.hypot(hx - x0, hy - y0), full), full)


def fetch_stats(width: int, height: int, n_rays: int = 2000, min_length_px: float = 256,
                seed: int = 0, *, field: str = "smooth", thickness: float = np.inf,
                ctx=None) -> dict:
    """Mean depth fetches per ray of the stride-1 march and of the min-Z walk.

    Depth: ``field`` (``smooth`` or ``boxes``, :mod:`renderer.ssr.fields`) at ``width x
    height``. Rays: :func:`~renderer.ssr.fields.surface_rays` drawn in normalised
    coordinates (the same rays at every resolution) whose traced screen length (to the hit, or
    the whole segment) is at least ``min_length_px``; the first ``n_rays`` of those are kept.
    Returns ``{"linear": mean, "hiz": mean, "ratio": hiz/linear, "rays": n, "agree": fraction
    of rays with the same hit pixel (or both missing), "hit_rate", "mean_length_px"}``.
    """
    if field not in FIELDS:
        raise ValueError(f"field must be one of {', '.join(FIELDS)}; got {field!r}")
    ctx = ctx or get_context()
    depth = FIELDS[field](width, height, seed)
    rt = RayTracer(ctx, width, height)
    try:
        rt.hiz.build_from_array(depth)
        kept, lin, walk, length = [], [], [], []
        batch, attempt = max(4 * n_rays, 1024), 0
        while sum(len(k) for k in kept) < n_rays and attempt < 64:
            rays = surface_rays(depth, batch, seed * 1000 + attempt,
                                min_length=min_length_px / max(width, height))
            a = rt.trace(rays, tracer="linear", thickness=thickness)
            ok = traced_length(rays, a) >= min_length_px
            b = rt.trace(rays[ok], tracer="hiz", thickness=thickness)
            kept.append(rays[ok])
            lin.append({k: v[ok] for k, v in a.items()})
            walk.append(b)
            length.append(traced_length(rays, a)[ok])
            attempt += 1
        cat = lambda parts, key: np.concatenate([p[key] for p in parts])[:n_rays]  # noqa: E731
        fl, fh = cat(lin, "fetches"), cat(walk, "fetches")
        hl, hh = cat(lin, "hit"), cat(walk, "hit")
        cl, ch = cat(lin, "cell"), cat(walk, "cell")
        agree = (hl == hh) & (~hl | (cl == ch).all(axis=1))
        return {"linear": float(fl.mean()), "hiz": float(fh.mean()),
                "ratio": float(fh.mean() / max(fl.mean(), 1e-12)), "rays": int(len(fl)),
                "agree": float(agree.mean()), "hit_rate": float(hl.mean()),
                "mean_length_px": float(np.concatenate(length)[:n_rays].mean())}
    finally:
        rt.hiz.release()
        rt.shader.release()
