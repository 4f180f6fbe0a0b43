"""Methods that approximate the same ground truth, compared at equal time.

For each scene and ground-truth layer, every method's cost knob is swept (:func:`reports.sweep.run`,
the product's sweep: median times of the passes the output needs, RMSE against the truth with
the reference's noise taken out) and each method's Pareto front is interpolated log-log at common
times: the times where every method has a point at or below them. ``python -m reports.equal_time``
prints the table and writes the JSON; the numbers depend on the machine, which the JSON records.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from .machine import describe
from .sweep import run

#: (scene, methods with the knob values swept). Their layers: ao for SSAO/GTAO, indirect1.diffuse
#: for SSDO/SSGI, env.diffuse (the environment light that arrives) for SSDO's directional
#: occlusion against AO x image-based light on the environment-lit scenes.
PLAN = {
    "ao": [("ao-corner", "cornell", "furnace"),
           {"ssao": ("samples", (2, 4, 8, 16, 32, 64)), "gtao": ("slices", (1, 2, 4, 8, 16))}],
    "indirect1.diffuse": [("cornell", "corner-bleed", "far-wall", "env-sky"),
                          {"ssdo": ("samples", (4, 8, 16, 32, 64)),
                           "ssgi": ("rays", (1, 2, 4, 8, 16))}],
    "env.diffuse": [("env-sky", "env-interior"),
                    {"ssdo-do": ("env_directions", (4, 8, 16, 32, 64)),
                     "ssao-ibl": ("samples", (2, 4, 8, 16, 32, 64)),
                     "gtao-ibl": ("slices", (1, 2, 4, 8, 16))}],
}


def front(points: list[dict]) -> list[tuple[float, float]]:
    """(seconds, rmse) of the points no other beats in both, by time."""
    pts = sorted((p["seconds"], p["rmse"]) for p in points)
    out, best = [], math.inf
    for t, e in pts:
        if e < best:
            out.append((t, e))
            best = e
    return out


def at_time(fr: list[tuple[float, float]], t: float) -> float | None:
    """The front's RMSE at time t: log-log between its points, its best point beyond them; None
    before its cheapest point (the method cannot run that fast)."""
    if t < fr[0][0]:
        return None
    for (t0, e0), (t1, e1) in zip(fr, fr[1:]):
        if t0 <= t <= t1:
            if t1 == t0 or e0 <= 0 or e1 <= 0:
                return min(e0, e1)
            a = math.log(t / t0) / math.log(t1 / t0)
            return math.exp(math.log(e0) + a * (math.log(e1) - math.log(e0)))
    return fr[-1][1]


def measure(repeats: int = 5, layers=None, scenes=None) -> dict:
    rows = []
    for layer, (scenes_, methods) in PLAN.items():
        if layers and layer not in layers:
            continue
        for scene in scenes_:
            if scenes and scene not in scenes:
                continue
            fronts, sweeps = {}, {}
            for method, (knob, values) in methods.items():
                r = run(scene, method, {knob: [str(v) for v in values]}, repeats=repeats,
                        with_mitsuba=False)
                sweeps[method] = [{"setting": p["setting"], "seconds": p["seconds"],
                                   "rmse": p["rmse"], "algorithm_rmse": p["algorithm_rmse"]}
                                  for p in r["points"]]
                fronts[method] = front(r["points"])
            start = max(f[0][0] for f in fronts.values())  # every method can run this fast
            end = max(f[-1][0] for f in fronts.values())
            times = [start * (end / start) ** (i / 3) for i in range(4)] if end > start else [start]
            at = {m: [at_time(f, t) for t in times] for m, f in fronts.items()}
            rows.append({"layer": layer, "scene": scene, "times": times, "rmse_at": at,
                         "sweeps": sweeps})
    return {"machine": describe(), "repeats": repeats, "rows": rows}


def table(result: dict) -> str:
    lines = []
    for row in result["rows"]:
        ms = list(row["rmse_at"])
        lines.append(f"{row['layer']} on {row['scene']}: RMSE at equal time "
                     f"({' / '.join(ms)})")
        for i, t in enumerate(row["times"]):
            vals = " / ".join("-" if row["rmse_at"][m][i] is None else f"{row['rmse_at'][m][i]:.4g}"
                              for m in ms)
            best = min(ms, key=lambda m: math.inf if row["rmse_at"][m][i] is None
                       else row["rmse_at"][m][i])
            lines.append(f"  {t * 1e3:8.2f} ms: {vals}  (least: {best})")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    """``python -m reports.equal_time [OUT.json] [--layer LAYER ...] [--scene SCENE ...]``"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m reports.equal_time")
    ap.add_argument("out", nargs="?", type=Path, default=Path("reports/out/equal_time.json"))
    ap.add_argument("--layer", nargs="+", default=None)
    ap.add_argument("--scene", nargs="+", default=None)
    args = ap.parse_args(argv)
    out = args.out
    result = measure(layers=args.layer, scenes=args.scene)
    from . import schema

    out.parent.mkdir(parents=True, exist_ok=True)
    schema.write_text(out, json.dumps(result, indent=2) + "\n")
    print(table(result))
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
