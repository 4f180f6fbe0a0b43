"""``ssgi bench``: the costs inside the renderer and against Mitsuba, in one run.

Numbers only ever come from here (and ``ssgi sweep``), never from timed assertions in tests.
Every figure records the machine it was measured on, and every timing its repeats: the median,
the samples and their spread (:func:`spread`), which ``ssgi bench --compare``
(:mod:`reports.bench_compare`) weighs a change against.
"""
from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time

from .machine import describe

SIZES = (512, 1024)
QUICK_SIZES = (64, 128)
#: Film sides ``--size`` may ask for (the per-pass times, the SSR wall, the SSDO/SSAO ratio); the
#: SSR fetch counts stay at SIZES (QUICK_SIZES), the sizes their growth is defined between.
MIN_SIDE, MAX_SIDE = 16, 8192
#: The Mitsuba variants whose throughput a bench measures unless ``--variant`` names others.
THROUGHPUT_VARIANTS = ("llvm_ad_rgb", "scalar_rgb")
#: HDR-FLIP (metrics.flip_hdr, the default implementation) is timed at these sizes.
FLIP_SIZES = (256, 512)
QUICK_FLIP_SIZES = (64, 128)
# Each method's scenes and settings are its registry declaration's (Method.bench_scenes: the
# first for per-pass times, all for the equal-error points; Method.bench_settings): SSAO and
# SSDO at 16 samples each for their cost ratio, the march at stride 1 (the exact baseline the
# walk is measured against).
AO_DO_SETTINGS = {"samples": 16}
THROUGHPUT_SCENE, THROUGHPUT_RES, THROUGHPUT_SPP = "cornell", (256, 256), 64
# pass_times' row of the walk over the children bounds: ssr-hiz with pyramid = "quads".
QUADS_ROW = "ssr-hiz quads"


def spread(samples, unit: str) -> dict:
    """A timing's repeats: ``median``, ``min``, ``max``, ``mad`` (median absolute deviation),
    ``spread`` (the largest distance of a repeat from the median: the half-width of the band
    around the median that holds every repeat), ``repeats`` and the ``samples``."""
    xs = [float(x) for x in samples]
    med = statistics.median(xs)
    return {"unit": unit, "median": med, "min": min(xs), "max": max(xs),
            "mad": statistics.median(abs(x - med) for x in xs),
            "spread": max(abs(x - med) for x in xs), "repeats": len(xs), "samples": xs}


def parse_size(text: str) -> tuple[int, int]:
    """``--size``: N (a square film) or WxH, as ``--res`` reads it, each side within
    MIN_SIDE..MAX_SIDE -> (width, height)."""
    from scenes.errors import InputError
    from scenes.loader import split_resolution

    try:
        w, h = split_resolution(text)
    except InputError as exc:
        raise InputError(f"--size: {exc}") from None
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise InputError(f"--size: each side must be {MIN_SIDE}..{MAX_SIDE} pixels; got {text!r}")
    return w, h


def size_label(size: tuple[int, int]) -> int | str:
    """How a film size is written in the JSON: ``1024`` when square (as every earlier bench
    wrote it, so that --compare matches old runs), ``"1920x1080"`` otherwise; the rows of
    ``pass_times`` are keyed by its ``str``."""
    w, h = size
    return w if w == h else f"{w}x{h}"


def pass_scenes() -> dict[str, str]:
    from renderer import registry

    return {name: m.bench_scenes[0] for name, m in registry.builtin().items() if m.bench_scenes}


def pass_times(size: tuple[int, int], repeats: int) -> dict:
    """Per-pass times for each method on its representative scene at ``size`` (width, height),
    after one warm-up render: ``wall_ms`` (median) and ``wall`` (:func:`spread` of the repeats) per pass,
    ``total_ms`` (the sum of the medians) and ``total`` (the spread of the per-repeat sums); for
    the methods that trace rays, the mean depth fetches per traced ray (``fetches_per_ray``).
    Row :data:`QUADS_ROW` is ``ssr-hiz`` walking the children bounds; it and ``ssr-hiz`` carry
    the frame's total ``fetches``."""
    import numpy as np

    import scenes
    from renderer import registry
    from renderer.pipeline import Renderer

    out = {}
    cache = {}
    scene_of = pass_scenes()
    # A row per method, plus the walk over the children bounds (the same method and scene).
    jobs = {m: (m, scene) for m, scene in scene_of.items()}
    settings = {m: dict(registry.get(m).bench_settings) for m in jobs}
    if "ssr-hiz" in jobs:
        jobs[QUADS_ROW] = jobs["ssr-hiz"]
        settings[QUADS_ROW] = {**settings["ssr-hiz"], "pyramid": "quads"}
    for _, scene in jobs.values():
        if scene not in cache:
            cache[scene] = Renderer(scenes.load(scene, resolution=tuple(size)).data,
                                    keep_static=False)
    # One render per repeat (the renderer keeps medians only), round-robin over the methods:
    # each method's repeats spread over the whole measurement, so their spread sees the
    # machine's load change while it runs, not only from one render to the next.
    wall: dict[str, dict[str, list[float]]] = {m: {} for m in jobs}
    gpu: dict[str, dict[str, list[float]]] = {m: {} for m in jobs}
    last = {}
    # One untimed render of every method first, whether or not it compiles anything (a render
    # warms up only when it does: Renderer.render): a first run at a new size was seen up to
    # 27 % slower with programs compiled at the smaller one.
    for row, (method, scene) in jobs.items():
        cache[scene].render(method, settings[row], repeats=1)
    for i in range(repeats):
        for row, (method, scene) in jobs.items():
            res = cache[scene].render(method, settings[row], repeats=1)
            for name, t in res.timings.items():
                wall[row].setdefault(name, []).append(t["wall_ms"])
                if t.get("gpu_ms") is not None:
                    gpu[row].setdefault(name, []).append(t["gpu_ms"])
            last[row] = {k: res.outputs[k] for k in ("traced", "iterations") if k in res.outputs}
    for row, (method, scene) in jobs.items():
        w, g, outputs = wall[row], gpu[row], last[row]
        passes = {name: {"wall_ms": statistics.median(ws),
                         "gpu_ms": statistics.median(g[name]) if name in g else None,
                         "repeats": len(ws), "wall": spread(ws, "ms")} for name, ws in w.items()}
        totals = [sum(ws[i] for ws in w.values()) for i in range(repeats)]
        out[row] = {"scene": scene, "settings": settings[row], "passes": passes,
                    "total_ms": sum(p["wall_ms"] for p in passes.values()),
                    "total": spread(totals, "ms")}
        if "traced" in outputs:  # the ray-traced GI's rays, counted as SSR's are
            traced = float(np.sum(outputs["traced"], dtype=np.float64))
            fetches = float(np.sum(outputs["iterations"], dtype=np.float64))
            out[row]["rays"] = int(traced)
            out[row]["fetches_per_ray"] = fetches / traced if traced else None
        if method == "ssr-hiz":  # both walks' fetches over the whole frame, side by side
            out[row]["fetches"] = int(np.sum(outputs["iterations"], dtype=np.float64))
    return out


def ao_do_ratio(size: tuple[int, int], repeats: int) -> dict:
    """SSDO's pass time over SSAO's at :data:`AO_DO_SETTINGS`, paired, at ``size`` (width, height).

    One renderer of SSDO's bench scene keeps its frame passes (SSDO reads the lit frame, SSAO
    none of it), and each round renders the two passes back to back, the order alternating
    (SSAO first, then SSDO first), so that a change in the machine's load falls on both sides
    of a round's ratio. Two medians taken over a whole bench do not pair up that way: on
    2-core machines they gave 1.23 and, a week later on a more loaded one, 0.82 for the same
    code. ``ratio``: the median of
    the rounds' ratios (``ratios``: their :func:`spread`); ``minima``: the fastest SSDO over the
    fastest SSAO, the least disturbed run of each."""
    import scenes
    from renderer.pipeline import Renderer

    scene = pass_scenes()["ssdo"]
    r = Renderer(scenes.load(scene, resolution=tuple(size)).data, keep_static=True)
    # Two runs each first: programs compiled, and the frame passes reused from then on
    # (Renderer._run_static reuses the G-buffer after its second run with the same inputs).
    for method in ("ssao", "ssdo", "ssao", "ssdo"):
        r.render(method, AO_DO_SETTINGS)
    rounds = max(2, repeats + repeats % 2)  # even: each order as often
    times: dict[str, list[float]] = {"ssao": [], "ssdo": []}
    for i in range(rounds):
        for method in ("ssao", "ssdo") if i % 2 == 0 else ("ssdo", "ssao"):
            times[method].append(r.render(method, AO_DO_SETTINGS).timings[method]["wall_ms"])
    ratios = [d / a for d, a in zip(times["ssdo"], times["ssao"])]
    return {"size": size_label(size), "scene": scene, "settings": AO_DO_SETTINGS, "rounds": rounds,
            "ratio": statistics.median(ratios), "ratios": spread(ratios, "ratio"),
            "minima": min(times["ssdo"]) / min(times["ssao"]),
            "ssao": spread(times["ssao"], "ms"), "ssdo": spread(times["ssdo"], "ms")}


def ssr_fetches(sizes, n_rays: int, min_length: float) -> dict:
    """Fetches per ray of the walk and the stride-1 march; ``quads``: the same for the walk over
    the children bounds (``pyramid = "quads"``; the same rays and hits). ``min_length`` is in
    pixels at the largest size and scales with the size, so every size traces the same rays
    (drawn in normalised screen coordinates): the growth is then the cost of resolution alone."""
    from renderer.ssr_harness import stats

    top = max(sizes)
    rows, quads = {}, {}
    for s in sizes:
        length = min_length * s / top
        rows[str(s)] = {**stats.fetch_stats(s, s, n_rays=n_rays, min_length_px=length),
                        "min_length_px": length}
        quads[str(s)] = stats.fetch_stats(s, s, n_rays=n_rays, min_length_px=length,
                                          pyramid="quads")
    lo, hi = (rows[str(s)] for s in sizes)
    qlo, qhi = (quads[str(s)] for s in sizes)
    return {"sizes": list(sizes), "per_size": rows, "min_length_px_at_largest": min_length,
            "walk_over_march": {k: v["hiz"] / v["linear"] for k, v in rows.items()},
            "march_growth": hi["linear"] / lo["linear"], "walk_growth": hi["hiz"] / lo["hiz"],
            "quads": {"per_size": quads, "walk_growth": qhi["hiz"] / qlo["hiz"]}}


_THROUGHPUT_SNIPPET = """
import json, time, sys
import scenes
from groundtruth import render as gt
loaded = scenes.load(sys.argv[1], resolution=(int(sys.argv[2]), int(sys.argv[3])))
s = gt.settings(loaded, "full", spp=2, seed=1, passes=2)
gt.render(loaded, s)
s = gt.settings(loaded, "full", spp=int(sys.argv[4]), seed=2, passes=2)
t0 = time.perf_counter(); out = gt.render(loaded, s); dt = time.perf_counter() - t0
w, h = loaded.resolution
print(json.dumps({"variant": out.variant, "seconds": dt, "samples_per_second": w * h * s.spp / dt}))
"""


def mitsuba_throughput(variant: str, res=THROUGHPUT_RES, spp=THROUGHPUT_SPP) -> dict:
    """Samples per second of path tracing (component ``full``) in a fresh process per variant."""
    import os

    env = dict(os.environ, SSGI_VARIANT=variant)
    proc = subprocess.run([sys.executable, "-c", _THROUGHPUT_SNIPPET, THROUGHPUT_SCENE,
                           str(res[0]), str(res[1]), str(spp)], capture_output=True, text=True,
                          env=env, timeout=1800)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"variant": variant, "error": proc.stderr.strip().splitlines()[-1:] or ["failed"]}
    return {**json.loads(lines[-1]), "scene": THROUGHPUT_SCENE, "resolution": list(res), "spp": spp}


def equal_error(resolution, repeats: int, quick: bool) -> list[dict]:
    from renderer import registry

    from . import sweep

    rows = []
    for method, m in registry.builtin().items():
        scenes_ = m.bench_scenes if method != "direct" else ()
        for scene in scenes_[:1] if quick else scenes_:
            r = sweep.run(scene, method, {}, resolution=resolution, repeats=repeats,
                          spps=(2, 4) if quick else sweep.MITSUBA_SPP)
            p = r["points"][0]
            rows.append({"scene": scene, "method": method, "method_seconds": p["seconds"],
                         "rmse": p["rmse"], "mitsuba_seconds": p.get("mitsuba_seconds"),
                         "speedup": p.get("speedup"), "mitsuba_fit": r["mitsuba"][0]})
    return rows


def flip_times(sizes, repeats: int) -> dict:
    """Seconds per HDR-FLIP image (:func:`metrics.flip_hdr`, its default implementation) at
    each size, on a log-normal HDR pair, after one warm-up call: :func:`spread` of the repeats.
    ``python -m reports.flip_bench timings`` sets them beside flip-evaluator's."""
    import metrics
    from metrics import flip as mflip

    from .flip_bench import synthetic_pair

    out = {"implementation": mflip.IMPLEMENTATION, "sizes": {}}
    for size in sizes:
        ref, test = synthetic_pair(size)
        metrics.flip_hdr(ref, test)
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            metrics.flip_hdr(ref, test)
            samples.append(time.perf_counter() - t0)
        out["sizes"][str(size)] = {"seconds": spread(samples, "s")}
    return out


def run(*, quick: bool = False, repeats: int = 5, sizes=None, variants=None) -> dict:
    """The whole bench. ``sizes``: the films of the per-pass times as (width, height) pairs, the
    last also of the SSR wall and the SSDO/SSAO ratio (default SIZES, QUICK_SIZES square);
    ``variants``: the Mitsuba variants whose throughput is measured (THROUGHPUT_VARIANTS)."""
    t0 = time.perf_counter()
    fetch_sizes = QUICK_SIZES if quick else SIZES
    films = [(s, s) for s in fetch_sizes] if sizes is None else [tuple(s) for s in sizes]
    labels = [size_label(f) for f in films]
    keys = [str(x) for x in labels]
    variants = tuple(THROUGHPUT_VARIANTS if variants is None else variants)
    result = {"machine": describe(), "quick": quick, "sizes": labels, "repeats": repeats}
    result["pass_times"] = {k: pass_times(f, repeats) for f, k in zip(films, keys)}
    hi = result["pass_times"][keys[-1]]
    result["ssdo_over_ssao"] = ao_do_ratio(films[-1], repeats)
    # The tracer passes are timed under their method names; the pyramid build ("hiz") is part
    # of the walk's cost.
    hiz_p = hi["ssr-hiz"]["passes"]
    walk = (hiz_p.get("ssr-hiz", {}).get("wall_ms") or 0) + (hiz_p.get("hiz", {}).get("wall_ms") or 0)
    march = hi["ssr-linear"]["passes"].get("ssr-linear", {}).get("wall_ms")
    walk = walk or None
    quads_p = (hi.get(QUADS_ROW) or {}).get("passes", {})
    quads = ((quads_p.get("ssr-hiz", {}).get("wall_ms") or 0)
             + (quads_p.get("hiz", {}).get("wall_ms") or 0)) or None
    result["ssr_wall"] = {"size": labels[-1], "scene": pass_scenes()["ssr-hiz"], "walk_ms": walk,
                          "march_stride1_ms": march,
                          "speedup": None if not (walk and march) else march / walk,
                          "walk_quads_ms": quads}
    result["ssr_fetches"] = ssr_fetches(fetch_sizes, n_rays=200 if quick else 2000,
                                        min_length=32 if quick else 256)
    tp_res = (32, 32) if quick else THROUGHPUT_RES
    tp_spp = 4 if quick else THROUGHPUT_SPP
    result["mitsuba_throughput"] = {v: mitsuba_throughput(v, tp_res, tp_spp) for v in variants}

    def over(a, b):
        x, y = (result["mitsuba_throughput"].get(v, {}).get("samples_per_second") for v in (a, b))
        return None if not (x and y) else x / y

    result["llvm_over_scalar"] = over("llvm_ad_rgb", "scalar_rgb")
    result["cuda_over_llvm"] = over("cuda_ad_rgb", "llvm_ad_rgb")
    result["equal_error"] = equal_error((48, 48) if quick else (128, 128), repeats, quick)
    result["flip"] = flip_times(QUICK_FLIP_SIZES if quick else FLIP_SIZES, repeats)
    result["seconds"] = time.perf_counter() - t0
    return result
