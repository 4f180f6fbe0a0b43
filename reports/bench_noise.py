"""What ``ssgi bench --compare``'s rule flags on runs whose truth is known (the figures in
:mod:`reports.bench_compare`'s docstring).

    .venv/bin/python -m reports.bench_noise [--pairs 1000] [--timings 105] [--seed 1]

Pairs of made-up bench results go through :func:`reports.bench_compare.compare` itself, each
timing's repeats drawn log-normal around its own median (uniform in 1..100 ms) with the same
noise in both runs: 2 %, 5 % or 15 % for every timing, or ``mixed``, each timing's own drawn
log-uniform in 1..20 % (real timings differ so); at 2, 3, 5 and 20 repeats. Printed per case:

- ``false``: the share of pairs of identical runs in which at least one timing is flagged;
- ``20 %``: the share of pairs in which one timing made 1.2x slower is flagged slower;
- ``outlier``: the same for one made 1.5x slower while the old run has a 3x outlier repeat.
"""
from __future__ import annotations

import argparse

import numpy as np

from . import bench_compare as bc
from .bench import spread

NOISES = (0.02, 0.05, 0.15, "mixed")
MIXED = (0.01, 0.20)  # the range of the mixed case's per-timing noise
REPEATS = (2, 3, 5, 20)


def _result(rows: np.ndarray) -> dict:
    passes = {f"p{i}": {"wall": spread(row, "ms")} for i, row in enumerate(rows)}
    return {"machine": {}, "pass_times": {"64": {"m": {"passes": passes}}}}


def _slower(old: np.ndarray, new: np.ndarray) -> tuple[bool, bool]:
    """(any timing flagged, the first one flagged slower)."""
    changes = bc.compare(_result(old), _result(new))
    return (any(c.verdict in ("slower", "faster") for c in changes),
            changes[0].verdict == "slower")


def case(rng, noise, n: int, pairs: int, timings: int) -> dict:
    hits = {"false": 0, "20 %": 0, "outlier": 0}
    for _ in range(pairs):
        base = rng.uniform(1, 100, size=(timings, 1))
        sigma = (np.exp(rng.uniform(*np.log(MIXED), size=(timings, 1))) if noise == "mixed"
                 else np.full((timings, 1), noise))

        def run(factor=1.0):
            return base * np.exp(rng.normal(0, 1, (timings, n)) * sigma) * factor

        old = run()
        hits["false"] += _slower(old, run())[0]
        slow = run()
        slow[0] *= 1.2
        hits["20 %"] += _slower(old, slow)[1]
        outlier, slow = old.copy(), run()
        outlier[0, 0] *= 3.0
        slow[0] *= 1.5
        hits["outlier"] += _slower(outlier, slow)[1]
    return {k: v / pairs for k, v in hits.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=1000)
    ap.add_argument("--timings", type=int, default=105)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    if args.pairs < 1 or args.timings < 1:
        ap.error(f"--pairs and --timings must be >= 1; got {args.pairs}, {args.timings}")
    rng = np.random.default_rng(args.seed)
    print(f"ALPHA = {bc.ALPHA}, MIN_CHANGE = {bc.MIN_CHANGE:.0%}; {args.pairs} pairs of "
          f"{args.timings} timings per case")
    print(f"{'noise':>6} {'repeats':>8} {'false':>7} {'20 %':>6} {'outlier':>8}")
    for noise in NOISES:
        for n in REPEATS:
            r = case(rng, noise, n, args.pairs, args.timings)
            label = noise if isinstance(noise, str) else f"{noise:.0%}"
            print(f"{label:>6} {n:>8} {r['false']:>7.3f} {r['20 %']:>6.2f} {r['outlier']:>8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
