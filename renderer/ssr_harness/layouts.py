"""What the min-Z walk would read over other layouts of its pyramid: counted, not built.

The walk (``trace.glsl``'s ``trace_hiz``) reads one RG32F texel, one cell's min and max, per
fetch. A texel that holds more cells turns some of its next reads into reads of a texel it
already holds. Counted here for the same walk, with the same values, decisions and hits (the
counting build of ``rays.comp`` with ``SSR_LAYOUT``), over two layouts and two ways to hold:

* ``pairs``: a texel holds cells ``(2i, j)`` and ``(2i + 1, j)`` of a level, min and max (one
  RGBA32F texel, exact);
* ``quads``: a cell's parent texel holds its 4 children, min and max. That is 256 bits, more
  than one GL texel, so the figure estimates a layout with quantised children bounds (16 bits
  each, rounded outwards) which would fail some more tests; a hit reads the exact depth once
  more, counted;
* held: the ``last`` texel read, or the last one read at each ``levels`` (a register array).

``python -m renderer.ssr_harness.layouts`` prints the table on ``ssgi bench``'s ray set (2,000
rays of at least 256 px at 1024x1024, the same rays at 512x512, smooth field) for an infinite
thickness and for the SSR pass's default 0.05.

The bench's rays are long; the SSR pass's are mostly short, so the table also counts the
pass's own rays (:func:`pass_fetches`: the pass's shader with the same counters, its fetch
image summed over a scene's frame). A walk that read pairs was built and measured through the
pass (mirror-floor, 1024x1024, all outputs but the fetch counts bit-identical): 13,874,606
fetches became 13,791,448 (-0.6 %; the count here gives the same number), while the pairs'
build took the pyramid from 12 to 28-32 ms. It was not kept: a layout has to pay for itself
on the pass's rays.
"""
from __future__ import annotations

import numpy as np

from ..context import get_context
from ..ssr import SSRPass
from .fields import smooth_field
from .rays import HOLDS, LAYOUTS, RayTracer, layout_defines
from .stats import long_rays

PASS_SCENES = ("mirror-floor", "glossy-ramp")  # the SSR scenes of the bench and the library


class _CountingPass(SSRPass):
    """The SSR pass (walk) whose fetch image counts the reads over ``layout`` = (name, hold)."""

    def __init__(self, ctx, width, height, layout):
        self._layout = layout
        super().__init__(ctx, width, height, tracer="hiz")

    def _defines(self, debug):
        counters = {k: v for k, v in layout_defines(*self._layout).items() if k.startswith("SSR_")}
        return {**counters, **super()._defines(debug)}


def layout_fetches(width: int, height: int, n_rays: int = 2000, min_length_px: float = 256,
                   seed: int = 0, *, thickness: float = np.inf, ctx=None) -> dict:
    """Mean fetches per ray of the walk (``"rg"``) and, per ``"layout/hold"``, of the same walk
    over that layout; the rays as :func:`renderer.ssr_harness.stats.fetch_stats` draws them.
    Raises if a layout's count changed any hit (it must not: only the counting differs)."""
    ctx = ctx or get_context()
    depth = smooth_field(width, height, seed)
    rt = RayTracer(ctx, width, height)
    try:
        rt.hiz.build_from_array(depth)
        rays, _, _ = long_rays(rt, depth, n_rays, min_length_px, seed, thickness)
        plain = rt.trace(rays, tracer="hiz", thickness=thickness)
        out = {"rays": int(len(rays)), "rg": float(plain["fetches"].mean())}
        for layout in LAYOUTS:
            for hold in HOLDS:
                got = rt.trace(rays, tracer="hiz", thickness=thickness, kinds=True,
                               layout=(layout, hold))
                if not (np.array_equal(got["hit"], plain["hit"])
                        and np.array_equal(got["cell"], plain["cell"])):
                    raise RuntimeError(f"counting over {layout}/{hold} changed the walk's hits")
                out[f"{layout}/{hold}"] = float(got["fetches"].mean())
        return out
    finally:
        rt.release()


def pass_fetches(scene: str, size: int, *, ctx=None) -> dict:
    """Total fetches of the SSR pass's walk over ``scene``'s frame at ``size`` x ``size``
    (``"walk"``), and per ``"layout/hold"`` of the same walk counted over that layout. Raises if
    a count changed any of the pass's outputs but the fetch image."""
    from .frames import scene_frame

    ctx = ctx or get_context()
    renderer, frame = scene_frame(scene, size, size)
    runs = {"walk": None, **{f"{la}/{ho}": (la, ho) for la in LAYOUTS for ho in HOLDS}}
    out, image = {}, None
    for name, layout in runs.items():
        p = (SSRPass(ctx, size, size, tracer="hiz") if layout is None
             else _CountingPass(ctx, size, size, layout))
        try:
            res = p.run(frame, renderer.camera, renderer.material_buffer)
            images = {k: t.read() for k, t in res.items() if k != "iterations"}
            if image is None:
                image = images
            elif images != image:
                raise RuntimeError(f"counting over {name} changed the SSR pass's outputs")
            out[name] = int(np.frombuffer(res["iterations"].read(), np.float32)
                            .astype(np.float64).sum())
        finally:
            p.release()
    return out


def main() -> None:
    rows = {}
    for thickness in (np.inf, 0.05):
        for size in (512, 1024):
            rows[(thickness, size)] = layout_fetches(size, size, 2000, 256 * size / 1024,
                                                     thickness=thickness)
    names = ["rg"] + [f"{layout}/{hold}" for layout in LAYOUTS for hold in HOLDS]
    print("mean fetches per ray (walk: the shipped RG32F layout)")
    print(f"{'thickness':>9} {'size':>5} " + " ".join(f"{n:>13}" for n in names))
    for (thickness, size), row in rows.items():
        print(f"{thickness:>9} {size:>5} " + " ".join(f"{row[n]:>13.2f}" for n in names))
    for thickness in (np.inf, 0.05):
        a, b = rows[(thickness, 512)], rows[(thickness, 1024)]
        print(f"growth 512 -> 1024 at thickness {thickness}: "
              + ", ".join(f"{n} x{b[n] / a[n]:.3f}" for n in names))
    print("the SSR pass's own rays at 1024x1024 (its default settings): total fetches, and "
          "against the walk's")
    for scene in PASS_SCENES:
        row = pass_fetches(scene, 1024)
        print(f"{scene:>14} " + " ".join(f"{n} {v} ({v / row['walk']:.3f})"
                                         for n, v in row.items()))


if __name__ == "__main__":
    main()
