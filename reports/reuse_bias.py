"""What a report records for a kept frame pass, against what the pass costs warm.

    .venv/bin/python -m reports.reuse_bias [SCENE ...] [--warm 5] [--json FILE]

A renderer reuses its G-buffer, shadow atlas and direct light while their inputs are unchanged
and records, for each reuse, the cost of the run that made them (``Renderer._run_static``,
``ShadowPass.run``). That run must not be one that paid llvmpipe's first-draw costs (a shader's
machine code is made at its first draw; a new texture's pages at its first write). For each
scene, in the library's order as a report renders them (one process, so llvmpipe warms up as
it does in a report), this renders ``direct`` as a report's comparison does (3 repeats after a
warm-up) and divides each frame pass's recorded milliseconds by the median of ``--warm`` runs
of a renderer that runs every pass every time. A ratio near 1 is an honest record; its median
and range over the scenes are the figures, the rest is this machine's noise.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from renderer.declarations import FRAME_PASSES
from scenes.errors import InputError


def measure(names=None, warm: int = 5, resolution=None) -> dict:
    """{"scenes": {scene: {pass: {"recorded", "warm", "ratio"}}}, "passes": {pass: {"median",
    "min", "max"}}} (milliseconds and their ratios)."""
    import scenes
    from renderer.pipeline import Renderer

    rows: dict = {}
    for name in names or scenes.registry.names():
        data = scenes.load(name, resolution=resolution).data
        recorded = Renderer(data).render("direct", repeats=3, warmup=1).timings
        fresh = Renderer(data, keep_static=False).render("direct", repeats=warm, warmup=1).timings
        rows[name] = {p: {"recorded": recorded[p]["wall_ms"], "warm": fresh[p]["wall_ms"],
                          "ratio": recorded[p]["wall_ms"] / fresh[p]["wall_ms"]}
                      for p in FRAME_PASSES if p in recorded and fresh[p]["wall_ms"] > 0}
    summary = {}
    for p in FRAME_PASSES:
        ratios = [r[p]["ratio"] for r in rows.values() if p in r]
        if ratios:
            summary[p] = {"median": statistics.median(ratios), "min": min(ratios),
                          "max": max(ratios), "scenes": len(ratios)}
    return {"scenes": rows, "passes": summary}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.reuse_bias",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*", help="library scenes (default: all, in order)")
    ap.add_argument("--warm", type=int, default=5, help="warm runs per scene (median)")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args(argv)
    if args.warm < 1:
        ap.error(f"--warm must be >= 1; got {args.warm}")
    try:
        result = measure(args.scenes, warm=args.warm)
    except InputError as exc:  # an unknown scene: one line, as the ssgi commands say it
        print(f"reuse_bias: {exc}", file=sys.stderr)
        return 2
    for name, row in result["scenes"].items():
        print(f"{name:18s} " + "  ".join(f"{p} {v['recorded']:.1f}/{v['warm']:.1f} ms"
                                         for p, v in row.items()))
    for p, s in result["passes"].items():
        print(f"{p}: recorded / warm median {s['median']:.3f} "
              f"(range {s['min']:.2f}-{s['max']:.2f}, {s['scenes']} scenes)")
    if args.json:
        from scenes import atomic

        from .machine import describe

        atomic.write_text(args.json, json.dumps({"machine": describe(), **result}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
