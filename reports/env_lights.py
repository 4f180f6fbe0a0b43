"""Direct parity on the environment-lit scenes against the number of environment lights.

The direct pass shadows the environment with ``env_lights`` shadow-mapped regions (cut mostly by
energy; renderer/direct, renderer/environment.py). ``python -m reports.env_lights [SCENE ...]``
runs ``ssgi compare SCENE --method direct --set env_lights=N`` through the product (pixel-centre
reference, the scene's own film) for each N in :data:`COUNTS`, and prints relMSE with its noise
floor and the median time of the shadow and direct passes; ``--json FILE`` writes the rows with
the machine they ran on. Times depend on the machine (llvmpipe on the development box).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .compare import compare
from .machine import describe

COUNTS = (0, 16, 64, 256)
SCENES = ("env-sky", "env-interior")


def _metric(record: dict, name: str) -> tuple[float, float | None]:
    m = next(r for r in record["metrics"] if r["name"] == name)
    return float(m["value"]), m.get("noise_floor")


def measure(scenes=SCENES, counts=COUNTS, repeats: int = 3) -> list[dict]:
    rows = []
    for scene in scenes:
        for n in counts:
            c = compare(scene, "direct", settings={"env_lights": n}, repeats=repeats,
                        null_outputs=False, budget_footprint=False,
                        metric_names=("relmse", "rmse", "mean_bias"))
            rec = c.record
            relmse, floor = _metric(rec, "relmse")
            passes = rec["timing"]["passes"]
            ms = {k: float(passes[k]["wall_ms"]) for k in ("shadows", "direct") if k in passes}
            rows.append({"scene": scene, "env_lights": n, "relmse": relmse,
                         "relmse_floor": floor, "mean_bias": _metric(rec, "mean_bias")[0],
                         "shadows_ms": ms.get("shadows", 0.0), "direct_ms": ms.get("direct", 0.0),
                         "resolution": rec["resolution"]})
    return rows


def table(rows: list[dict]) -> str:
    out = [f"{'scene':<14}{'lights':>7}{'relMSE':>11}{'floor':>10}{'bias':>10}"
           f"{'shadows ms':>12}{'direct ms':>11}"]
    for r in rows:
        out.append(f"{r['scene']:<14}{r['env_lights']:>7}{r['relmse']:>11.4g}"
                   f"{r['relmse_floor'] or 0:>10.2g}{r['mean_bias']:>+10.3g}"
                   f"{r['shadows_ms']:>12.1f}{r['direct_ms']:>11.1f}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.env_lights", description=__doc__)
    ap.add_argument("scenes", nargs="*", default=list(SCENES))
    ap.add_argument("--counts", type=int, nargs="+", default=list(COUNTS))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    rows = measure(args.scenes, args.counts)
    print(table(rows))
    if args.json:
        from scenes import atomic

        atomic.write_text(args.json, json.dumps({"machine": describe(), "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
