"""What the library's sampler buys its references, and what a cut in samples costs it.

    .venv/bin/python -m reports.sampler_gain [SCENE...] [--component indirect1] [--spp 2048]
                                             [--footprint centre] [--cuts 2] [--json FILE]

For each built-in scene, the reference is rendered as ``ssgi reference`` renders it (the same
passes, seeds and statistics, :func:`groundtruth.render.render`) twice at ``--spp``: with the
scene's own sampler (:data:`scenes.registry.LIBRARY_SAMPLER`) and with ``independent``
samples, from a copy of the scene file that differs in the sampler's name only (beside links
to the scene's meshes and textures, at the library's radius and film). It prints:

- ``gain``: the independent reference's summed variance over the library sampler's, at equal
  samples (both estimates are the passes' own, so both are honest or the next figure says not;
  where the two samplers render different counts, the independent one's is scaled to the
  other's by 1 / N, exact for independent samples);
- ``chi``: the two means' summed squared difference over their summed variances. Two unbiased
  references with honest variances give 1; a biased pixel or a variance estimated too low
  gives more;
- ``growth``: the library sampler's variance growth per halving of the samples, from ``--spp``
  down ``--cuts`` times by 4 (its counts stay whole grids: 256, 64, 16 per pass). Independent
  samples grow by 2 exactly. The sample plan takes the noise to grow by
  2 ** :data:`groundtruth.spp_plan.NOISE_GROWTH` per halving, the variance by its square (4
  for multijitter): a growth above that is printed as such and the exit code is 1.

Timings are the renders' own and are not the point: both samplers cost the same to within
this machine's spread.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

DEFAULT_SCENES = ("mirror-floor", "cornell", "glossy-ramp", "env-sky")


def _copy_with_sampler(name: str, sampler: str, into: Path) -> Path:
    """The scene file with another sampler, beside links to the folders it reads."""
    from scenes.registry import LIBRARY_SAMPLER, get

    src = get(name).path
    text = src.read_text()
    declared = f'<sampler type="{LIBRARY_SAMPLER}">'
    if declared not in text:
        raise RuntimeError(f"{src}: no {declared} to replace")
    for sub in ("meshes", "textures"):
        link = into / sub
        if (src.parent / sub).is_dir() and not link.exists():
            link.symlink_to(src.parent / sub, target_is_directory=True)
    out = into / f"{name}-{sampler}.xml"
    out.write_text(text.replace(declared, f'<sampler type="{sampler}">'))
    return out


def _render(path: Path, name: str, component: str, spp: int, footprint: str):
    from groundtruth import render
    from scenes import load
    from scenes.registry import get, method_radius

    info = get(name)
    loaded = load(path, resolution=info.resolution)
    s = render.settings(loaded, component, spp=spp, footprint=footprint,
                        method_params=None if component in ("direct", "full")
                        else {"radius": method_radius(info)})
    out = render.render(loaded, s)
    layer = component if component in out.means else sorted(out.means)[0]
    return (out.means[layer].astype(np.float64), out.variances[layer].astype(np.float64),
            out.seconds, s.spp)


def measure(name: str, component: str, spp: int, footprint: str, cuts: int) -> dict:
    from scenes.registry import LIBRARY_SAMPLER

    with tempfile.TemporaryDirectory(prefix="ssgi-sampler-") as tmp:
        own = _copy_with_sampler(name, LIBRARY_SAMPLER, Path(tmp))
        ind = _copy_with_sampler(name, "independent", Path(tmp))
        m1, v1, t1, n1 = _render(own, name, component, spp, footprint)
        m0, v0, t0, n0 = _render(ind, name, component, spp, footprint)
        variances, counts = [v1.sum()], [n1]
        for k in range(1, cuts + 1):
            _, v, _, n = _render(own, name, component, spp >> (2 * k), footprint)
            variances.append(v.sum())
            counts.append(n)
    growth = [float((variances[i + 1] / variances[i])
                    ** (1 / np.log2(counts[i] / counts[i + 1]))) for i in range(cuts)]
    return {"scene": name, "component": component, "footprint": footprint,
            "sampler": LIBRARY_SAMPLER, "spp": n1, "independent_spp": n0,
            "gain": float(v0.sum() * n0 / n1 / max(v1.sum(), 1e-300)),
            "chi": float(((m1 - m0) ** 2).sum() / max((v1 + v0).sum(), 1e-300)),
            "seconds": t1, "independent_seconds": t0,
            "growth_counts": counts, "growth_per_halving": growth}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.sampler_gain",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*", default=list(DEFAULT_SCENES))
    ap.add_argument("--component", default="indirect1")
    ap.add_argument("--spp", type=int, default=2048)
    ap.add_argument("--footprint", default="centre")
    ap.add_argument("--cuts", type=int, default=2, help="halvings by 4 for the growth (default 2)")
    ap.add_argument("--json", type=Path, help="also write the rows here")
    args = ap.parse_args(argv)
    from groundtruth.layers import COMPONENTS
    from groundtruth.samples import DEFAULT_PASSES
    from groundtruth.spp_plan import NOISE_GROWTH
    from scenes.registry import LIBRARY_SAMPLER, names

    unknown = [n for n in args.scenes if n not in names()]
    problem = (f"unknown scene(s) {', '.join(map(repr, unknown))}: built-in names only "
               f"({', '.join(names())})" if unknown else
               f"--component must be one of {', '.join(COMPONENTS)}; got {args.component!r}"
               if args.component not in COMPONENTS else
               f"--spp must leave {DEFAULT_PASSES} or more samples after {args.cuts} cuts by 4 "
               f"(at least {DEFAULT_PASSES << (2 * args.cuts)}); got {args.spp}"
               if args.cuts < 0 or args.spp >> (2 * args.cuts) < DEFAULT_PASSES else None)
    if problem:
        print(f"sampler_gain: {problem}", file=sys.stderr)
        return 2

    warnings.simplefilter("ignore")  # Mitsuba's notes on the copies are not the figures
    bound = 4.0 ** NOISE_GROWTH[LIBRARY_SAMPLER]  # the variance growth the plan allows for
    rows, beyond = [], 0
    for name in args.scenes:
        r = measure(name, args.component, args.spp, args.footprint, args.cuts)
        rows.append(r)
        over = [g for g in r["growth_per_halving"] if g > bound]
        beyond += bool(over)
        print(f"{name:14s} {r['component']} {r['footprint']} {r['spp']} spp: "
              f"gain x{r['gain']:.2f} ({r['seconds']:.1f} s against "
              f"{r['independent_seconds']:.1f} s), chi {r['chi']:.3f}, growth per halving "
              f"{', '.join(f'{g:.2f}' for g in r['growth_per_halving'])} "
              f"(at {', '.join(map(str, r['growth_counts']))} spp)"
              + (f": above the plan's {bound:g}" if over else ""), flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 1 if beyond else 0


if __name__ == "__main__":
    sys.exit(main())
