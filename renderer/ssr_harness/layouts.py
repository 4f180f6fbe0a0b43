"""What the min-Z walk reads over other layouts of its pyramid: counted, and one of them built.

The walk (``trace.glsl``'s ``trace_hiz``) over the RG32F pyramid reads one texel, one cell's
min and max, per fetch. A texel that holds more cells turns some of its next reads into reads of
a texel it already holds. Counted here for the same walk, with the same values, decisions and
hits (the counting build of ``rays.comp`` with ``SSR_LAYOUT``), over two layouts and two ways
to hold:

* ``pairs``: a texel holds cells ``(2i, j)`` and ``(2i + 1, j)`` of a level, min and max (one
  RGBA32F texel, exact);
* ``quads``: a cell's parent texel holds its 4 children, min and max. That is 256 bits, more
  than one GL texel, so it counts an ideal of the built layout below (exact bounds; a hit reads
  the exact depth once more, counted);
* held: the ``last`` texel read, or the last one read at each ``levels`` (a register array).

``built`` is the walk the SSR pass runs with ``pyramid = "quads"``: coarse cells' bounds as half
floats rounded outwards (``renderer/hiz``), the last ``SSR_HELD_TEXELS`` texels held, level 0
read exactly from the RG32F pyramid (rounded bounds there, screening an exact read, made the
pass fetch 11,113,330 on mirror-floor against 10,893,063). Its decisions are its own (the
rounding fails a few more cells), its hits the RG32F walk's (checked on every run).

``python -m renderer.ssr_harness.layouts`` prints the table on ``ssgi bench``'s ray set (2,000
rays of at least 256 px at 1024x1024, the same rays at 512x512, smooth field) for an infinite
thickness and for the SSR pass's default 0.05, then the pass's own rays (:func:`pass_fetches`:
the pass's shader with the same counters, its fetch image summed over a scene's frame). At
1024x1024: rg 41.03 fetches per ray, built 27.66 (infinite thickness; growth from 512 x1.141
for both); the pass's fetches x0.785 on mirror-floor, x0.757 on glossy-ramp.

Fewer fetches are not less time on llvmpipe. The SSR pass at 1024x1024, both walks in one
process, interleaved (medians of 5): mirror-floor 488 ms (rg) against 599 ms (built),
glossy-ramp 2828 against 3766 ms; holding 1, 2 or 4 texels: 580, 595, 618 ms on mirror-floor
(rg 496 in that run); one texel per level (a 16-texel array): 1.57x rg's time. A CPU runs 8
lanes in step, so a fetch is spent whenever one lane misses, and every test pays the decoding;
a GPU's cost follows the memory traffic the count measures, but none was lent to time it.
Hence ``rg`` stays the default. A walk that read pairs was built and measured through the pass
too (all outputs but the fetch counts bit-identical): 13,874,606 fetches became 13,791,448
(-0.6 %; the count here gives the same number), while the pairs' build took the pyramid from
12 to 28-32 ms; it was not kept.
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
    """The SSR pass with the RG32F walk, its fetch image counting the reads over ``layout`` =
    (name, hold); ``None``: the RG32F walk's own fetches."""

    def __init__(self, ctx, width, height, layout):
        self._layout = layout
        super().__init__(ctx, width, height, tracer="hiz")

    def _defines(self, debug):
        counters = {} if self._layout is None else {
            k: v for k, v in layout_defines(*self._layout).items() if k.startswith("SSR_")}
        return {**counters, **super()._defines(debug)}


def layout_fetches(width: int, height: int, n_rays: int = 2000, min_length_px: float = 256,
                   seed: int = 0, *, thickness: float = np.inf, ctx=None) -> dict:
    """Mean fetches per ray of the RG32F walk (``"rg"``), per ``"layout/hold"`` of the same walk
    counted over that layout, and of the quads walk (``"built"``); the rays as
    :func:`renderer.ssr_harness.stats.fetch_stats` draws them. Raises if any hit differs from
    the RG32F walk's (none may: a count changes no decision, the rounding only adds tests)."""
    ctx = ctx or get_context()
    depth = smooth_field(width, height, seed)
    rt = RayTracer(ctx, width, height)
    try:
        rt.hiz.build_from_array(depth)
        rays, _, _ = long_rays(rt, depth, n_rays, min_length_px, seed, thickness)
        plain = rt.trace(rays, tracer="hiz", thickness=thickness, pyramid="rg")
        out = {"rays": int(len(rays)), "rg": float(plain["fetches"].mean())}
        runs = {f"{la}/{ho}": dict(kinds=True, layout=(la, ho)) for la in LAYOUTS for ho in HOLDS}
        for name, how in {**runs, "built": {"pyramid": "quads"}}.items():
            got = rt.trace(rays, tracer="hiz", thickness=thickness, **how)
            if not (np.array_equal(got["hit"], plain["hit"])
                    and np.array_equal(got["cell"], plain["cell"])):
                raise RuntimeError(f"the walk over {name} hit other pixels than the RG32F walk")
            out[name] = float(got["fetches"].mean())
        return out
    finally:
        rt.release()


def pass_fetches(scene: str, size: int, *, ctx=None) -> dict:
    """Total fetches of the SSR pass's walk over ``scene``'s frame at ``size`` x ``size``: with
    the RG32F pyramid (``"rg"``), per ``"layout/hold"`` that walk counted over the layout, and
    the pass as built (``"built"``). Raises if any run changed an output but the fetch image."""
    from .frames import scene_frame

    ctx = ctx or get_context()
    renderer, frame = scene_frame(scene, size, size)
    runs = {"rg": None, **{f"{la}/{ho}": (la, ho) for la in LAYOUTS for ho in HOLDS},
            "built": "built"}
    out, image = {}, None
    for name, layout in runs.items():
        p = (SSRPass(ctx, size, size, tracer="hiz", settings={"pyramid": "quads"})
             if layout == "built"
             else _CountingPass(ctx, size, size, layout))
        try:
            res = p.run(frame, renderer.camera, renderer.material_buffer)
            images = {k: t.read() for k, t in res.items() if k != "iterations"}
            if image is None:
                image = images
            elif images != image:
                raise RuntimeError(f"the walk over {name} changed the SSR pass's outputs")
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
    names = ["rg"] + [f"{layout}/{hold}" for layout in LAYOUTS for hold in HOLDS] + ["built"]
    print("mean fetches per ray (rg: the walk over the RG32F pyramid; built: pyramid = quads)")
    print(f"{'thickness':>9} {'size':>5} " + " ".join(f"{n:>13}" for n in names))
    for (thickness, size), row in rows.items():
        print(f"{thickness:>9} {size:>5} " + " ".join(f"{row[n]:>13.2f}" for n in names))
    for thickness in (np.inf, 0.05):
        a, b = rows[(thickness, 512)], rows[(thickness, 1024)]
        print(f"growth 512 -> 1024 at thickness {thickness}: "
              + ", ".join(f"{n} x{b[n] / a[n]:.3f}" for n in names))
    print("the SSR pass's own rays at 1024x1024 (its default settings): total fetches, and "
          "against the RG32F walk's")
    for scene in PASS_SCENES:
        row = pass_fetches(scene, 1024)
        print(f"{scene:>14} " + " ".join(f"{n} {v} ({v / row['rg']:.3f})"
                                         for n, v in row.items()))


if __name__ == "__main__":
    main()
