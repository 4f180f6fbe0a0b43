"""HDR-FLIP measured: its cost per image size (numpy against flip-evaluator), the numpy map's
agreement with the package on real and synthetic images, and what the exposure count buys.

    .venv/bin/python -m reports.flip_bench timings [--sizes 128 256 512 1024] [--repeats 5]
    .venv/bin/python -m reports.flip_bench equality [--float64]
    .venv/bin/python -m reports.flip_bench exposures

Every subcommand takes ``--json FILE``. The real images are the built-in library's comparisons
(reference and method output, as ``reports.compare.compare`` returns them, at each scene's
resolution; references not in the cache are rendered first). Timings are wall-clock seconds
per image through :func:`metrics.flip_hdr`, the two implementations called alternately so
that load on the machine hits both alike; CPU seconds and the load average are recorded too.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

from metrics import flip as mflip
from metrics import flip_numpy

FIXED = {"ppd": mflip.PPD, "start_exposure": mflip.HDR_START_EXPOSURE,
         "stop_exposure": mflip.HDR_STOP_EXPOSURE, "tonemapper": mflip.TONEMAPPER}
EXPOSURE_COUNTS = (2, 3, 4, 5, 7, 9, 13, 17, 25, 49)


def synthetic_pair(size: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A log-normal HDR reference (radiance over ~6 decades) and a test within +-20 %."""
    rng = np.random.default_rng(seed)
    ref = rng.lognormal(-1.0, 1.5, (size, size, 3))
    return ref, ref * rng.uniform(0.8, 1.2, ref.shape)


def _stats(samples: list[float]) -> dict:
    return {"median": statistics.median(samples), "min": min(samples), "max": max(samples),
            "samples": samples}


def timings(sizes=(128, 256, 512, 1024), repeats: int = 5, library: bool = True) -> dict:
    """Seconds per HDR-FLIP image at each size, numpy and (optionally) flip-evaluator."""
    impls = mflip.IMPLEMENTATIONS if library else ("numpy",)
    out = {"load_average_before": os.getloadavg(), "repeats": repeats, "sizes": {}}
    for size in sizes:
        ref, test = synthetic_pair(size)
        wall = {i: [] for i in impls}
        cpu = {i: [] for i in impls}
        for impl in impls:  # warm-up: imports, filter matrices, thread pools
            mflip.flip_hdr(ref, test, implementation=impl)
        for _ in range(repeats if size < 1024 else max(1, repeats // 2)):
            for impl in impls:
                c0, w0 = time.process_time(), time.perf_counter()
                mflip.flip_hdr(ref, test, implementation=impl)
                wall[impl].append(time.perf_counter() - w0)
                cpu[impl].append(time.process_time() - c0)
        row = {impl: {"wall_s": _stats(wall[impl]), "cpu_s": _stats(cpu[impl])} for impl in impls}
        if library:
            row["speedup"] = row["flip-evaluator"]["wall_s"]["median"] / row["numpy"]["wall_s"]["median"]
        out["sizes"][str(size)] = row
        print(f"{size:5d}x{size:<5d} " + "  ".join(
            f"{impl} {row[impl]['wall_s']['median']:.3f} s (min {row[impl]['wall_s']['min']:.3f}, "
            f"cpu {row[impl]['cpu_s']['median']:.3f})" for impl in impls)
            + (f"  x{row['speedup']:.1f}" if library else ""), flush=True)
    out["load_average_after"] = os.getloadavg()
    return out


def real_pairs(scene_names=None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(reference, output) of every built-in scene and method but ``direct``, at the scene's
    own resolution, from :func:`reports.compare.compare` (no FLIP inside it)."""
    import scenes
    from reports import compare
    from scenes.registry import names

    pairs = {}
    for name in scene_names or names():
        loaded = scenes.load(name)
        for method in compare.applicable(loaded):
            if method == "direct":
                continue
            c = compare.compare(name, method, loaded=loaded, metric_names=("rmse",),
                                flip_floor_draws=0, null_outputs=False, budget_footprint=False,
                                repeats=1, warmup=0)
            pairs[f"{name}/{method}"] = (c.reference, c.output)
    return pairs


def hard_cases() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Synthetic pairs at FLIP's corners: 8 decades of radiance, flat images, one-pixel-wide
    images, odd sizes, a sharp edge between flat regions."""
    rng = np.random.default_rng(11)

    def log_uniform(shape):
        return np.exp(rng.uniform(np.log(1e-4), np.log(1e4), shape))

    lu = log_uniform((96, 96, 3))
    edge = np.full((64, 64, 3), 5.0)
    edge[24:40, 24:40] = 0.0
    odd = rng.uniform(0, 3, (65, 127, 3))
    return {
        "range 1e-4..1e4, independent": (lu, log_uniform(lu.shape)),
        "range 1e-4..1e4, test 0.9 x ref": (lu, 0.9 * lu),
        "constant 0.5 vs 0.25": (np.full((32, 32, 3), 0.5), np.full((32, 32, 3), 0.25)),
        "constant, identical": (np.full((32, 32, 3), 0.5), np.full((32, 32, 3), 0.5)),
        "1x1": (np.full((1, 1, 3), 0.5), np.full((1, 1, 3), 0.2)),
        "1x300": (rng.uniform(0, 2, (1, 300, 3)), rng.uniform(0, 2, (1, 300, 3))),
        "9x1": (rng.uniform(0, 2, (9, 1, 3)), rng.uniform(0, 2, (9, 1, 3))),
        "odd 65x127": (odd, odd * rng.uniform(0.8, 1.2, odd.shape)),
        "sharp edge, flat regions": (edge, np.full_like(edge, 5.0)),
    }


def _float64_module():
    """metrics.flip_numpy with every float32 made float64: the same formulas without float32
    rounding, to tell how far from them flip-evaluator itself is."""
    import importlib.util

    spec = importlib.util.find_spec("metrics.flip_numpy")
    source = spec.loader.get_source("metrics.flip_numpy").replace("F32 = np.float32", "F32 = np.float64")
    module = type(sys)("flip_numpy_float64")
    exec(compile(source, "flip_numpy_float64", "exec"), module.__dict__)  # noqa: S102
    return module


def equality(pairs: dict, float64: bool = False) -> dict:
    """Per pair: the package's mean (its own float32 sum and the map's exact mean), the numpy
    mean's difference from the latter, the largest per-pixel difference and how many pixels
    differ by more than 1e-4; with `float64`, the same two figures for the package and for
    numpy against a float64 evaluation."""
    import flip_evaluator

    from metrics.reduce import stable_mean

    f64 = _float64_module() if float64 else None
    lib_params = {"ppd": FIXED["ppd"], "startExposure": FIXED["start_exposure"],
                  "stopExposure": FIXED["stop_exposure"], "numExposures": mflip.HDR_NUM_EXPOSURES,
                  "tonemapper": FIXED["tonemapper"]}
    rows = {}
    for name, (ref, test) in pairs.items():
        if ref.shape[2] == 1:
            ref, test = np.repeat(ref, 3, 2), np.repeat(test, 3, 2)
        lmap, lmean, _ = flip_evaluator.evaluate(np.ascontiguousarray(ref, np.float32),
                                                 np.ascontiguousarray(test, np.float32), "HDR",
                                                 applyMagma=False, parameters=dict(lib_params))
        lib = np.asarray(lmap, np.float64)[:, :, 0]
        ours, _ = mflip.flip_hdr_map(ref, test)
        d = np.abs(ours - lib)
        row = {"shape": list(ref.shape[:2]), "library_mean_float32_sum": float(lmean),
               "library_mean": stable_mean(lib), "numpy_mean": stable_mean(ours),
               "mean_diff": abs(stable_mean(ours) - stable_mean(lib)),
               "max_pixel_diff": float(d.max()), "pixels_over_1e-4": int((d > 1e-4).sum())}
        if f64 is not None:
            exact = f64.hdr_flip_map(ref, test, num_exposures=mflip.HDR_NUM_EXPOSURES, **FIXED)
            for who, m in (("library", lib), ("numpy", ours)):
                row[f"{who}_vs_float64_max"] = float(np.abs(m - exact).max())
                row[f"{who}_vs_float64_over_1e-4"] = int((np.abs(m - exact) > 1e-4).sum())
        rows[name] = row
        extra = ("" if f64 is None else
                 f"  vs float64: library {row['library_vs_float64_max']:.1e}, "
                 f"numpy {row['numpy_vs_float64_max']:.1e}")
        print(f"{name:36s} {ref.shape[0]:4d}x{ref.shape[1]:<4d} FLIP {row['library_mean']:.5f}  "
              f"mean diff {row['mean_diff']:.1e}  max pixel diff {row['max_pixel_diff']:.1e} "
              f"({row['pixels_over_1e-4']} px > 1e-4)  float32-sum drift "
              f"{abs(row['library_mean_float32_sum'] - row['library_mean']):.1e}{extra}", flush=True)
    worst = {k: max(r[k] for r in rows.values()) for k in ("mean_diff", "max_pixel_diff")}
    print(f"worst over {len(rows)}: mean diff {worst['mean_diff']:.2e}, "
          f"max pixel diff {worst['max_pixel_diff']:.2e}")
    return {"pairs": rows, "worst": worst}


def exposure_study(pairs: dict, counts=EXPOSURE_COUNTS) -> dict:
    """HDR-FLIP over the fixed range against the exposure count, and which of the 13 one-stop
    exposures give each pixel its maximum (the map is the maximum over exposures)."""
    from metrics.reduce import stable_mean

    rows = {}
    for name, (ref, test) in pairs.items():
        if ref.shape[2] == 1:
            ref, test = np.repeat(ref, 3, 2), np.repeat(test, 3, 2)
        values = {n: stable_mean(flip_numpy.hdr_flip_map(ref, test, num_exposures=n, **FIXED))
                  for n in counts}
        levels = flip_numpy.exposures(FIXED["start_exposure"], FIXED["stop_exposure"],
                                      mflip.HDR_NUM_EXPOSURES)
        maps = flip_numpy.exposure_maps(ref, test, levels, ppd=FIXED["ppd"],
                                        tonemapper=FIXED["tonemapper"])
        full = maps.max(axis=0)
        winner = np.where(full > 0, maps.argmax(axis=0), -1)
        # The value without the darkest k exposures (the map's maximum over the rest).
        drop_low = {int(k): stable_mean(maps[k:].max(axis=0)) - stable_mean(full)
                    for k in range(1, len(levels) - 1)}
        drop_high = {int(k): stable_mean(maps[:len(levels) - k].max(axis=0)) - stable_mean(full)
                     for k in range(1, len(levels) - 1)}
        rows[name] = {
            "value_by_count": {str(n): v for n, v in values.items()},
            "change_from_13": {str(n): v - values[13] for n, v in values.items()},
            "winning_exposure_share": {f"{levels[i]:+g}": float(np.mean(winner == i))
                                       for i in range(len(levels))},
            "drop_darkest_k": drop_low, "drop_brightest_k": drop_high}
        print(f"{name:36s} " + " ".join(f"{n}:{values[n]:.4f}" for n in counts), flush=True)
    def worst(key, n):
        return max(abs(r[key][n]) for r in rows.values())

    summary = {"max_abs_change_from_13": {str(n): worst("change_from_13", str(n)) for n in counts},
               "max_abs_change_dropping_darkest_k": {
                   str(k): max(abs(r["drop_darkest_k"][k]) for r in rows.values())
                   for k in range(1, mflip.HDR_NUM_EXPOSURES - 1)},
               "max_abs_change_dropping_brightest_k": {
                   str(k): max(abs(r["drop_brightest_k"][k]) for r in rows.values())
                   for k in range(1, mflip.HDR_NUM_EXPOSURES - 1)}}
    print("largest |value(N) - value(13)| over the images: " + ", ".join(
        f"N={n}: {v:.1e}" for n, v in summary["max_abs_change_from_13"].items()))
    print("largest change dropping the darkest k stops: " + ", ".join(
        f"k={k}: {v:.1e}" for k, v in summary["max_abs_change_dropping_darkest_k"].items()))
    print("largest change dropping the brightest k stops: " + ", ".join(
        f"k={k}: {v:.1e}" for k, v in summary["max_abs_change_dropping_brightest_k"].items()))
    return {"images": rows, "summary": summary}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m reports.flip_bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    t = sub.add_parser("timings", help="seconds per image, numpy and flip-evaluator")
    t.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512, 1024])
    t.add_argument("--repeats", type=int, default=5)
    t.add_argument("--numpy-only", action="store_true")
    e = sub.add_parser("equality", help="numpy against flip-evaluator on real and hard cases")
    e.add_argument("--float64", action="store_true", help="also both against a float64 evaluation")
    e.add_argument("--scenes", nargs="*", default=None)
    x = sub.add_parser("exposures", help="the value against the exposure count, real images")
    x.add_argument("--scenes", nargs="*", default=None)
    for p in (t, e, x):
        p.add_argument("--json", type=str, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    from .machine import describe

    result = {"machine": describe(with_gl=False)}
    if args.what == "timings":
        result["timings"] = timings(args.sizes, args.repeats, library=not args.numpy_only)
    elif args.what == "equality":
        pairs = {**real_pairs(args.scenes), **{f"synthetic: {k}": v for k, v in hard_cases().items()}}
        result["equality"] = equality(pairs, float64=args.float64)
    else:
        result["exposures"] = exposure_study(real_pairs(args.scenes))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
