"""``ssgi sweep``: a method's settings against time and error, and Mitsuba's equal-error time.

A screen-space method is biased: its error stops falling at some floor however much it runs,
while a path tracer's RMSE falls as s * spp^-rate: rate 0.5 with independent samples, more
where stratified ones (the library's multijitter) converge faster on smooth light, so the rate
is fitted, not assumed. For each setting we measure the method's time (median of repeats after
warm-up) and its RMSE against the reference (with the reference's own noise removed in
quadrature), fit Mitsuba's s, rate and seconds-per-spp from independent renders at a few spp
on the same machine in the same run, and solve the Mitsuba time that reaches the same error:
``t_M = t0 + c * (s / E)^(1 / rate)``. The ratio t_M / t_method is the honest speed-up, and the
smallest E over the settings is the error below which the method cannot go.
"""
from __future__ import annotations

import itertools
import math
import time

import numpy as np

import metrics
from renderer import registry
from groundtruth.layers import depends_on_radius
from scenes.errors import InputError

from . import images
from .compare import compare, unlit

MITSUBA_SPP = (2, 8, 32)  # independent renders for the s * spp^-rate fit
#: The fitted rate is kept within this range (3 noisy points may give anything): from half the
#: independent-sample rate to three times it.
RATE_RANGE = (0.25, 1.5)
INDEPENDENT_RATE = 0.5


def output_seconds(method: str, passes: dict) -> float:
    """Median seconds of the passes ``method``'s compared output needs
    (:attr:`renderer.registry.Method.output_timers`)."""
    return registry.get(method).seconds_of(passes)


MITSUBA_SEED0 = 10_000  # far from the references' seeds, so the renders are independent
MAX_POINTS = 64


def parse_params(items: tuple[str, ...]) -> dict[str, list[str]]:
    grid: dict[str, list[str]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        vals = [v.strip() for v in values.split(",")]
        if not sep or not name.strip() or not any(vals):
            raise InputError(f"--param takes NAME=V1,V2,...; got {item!r}")
        if not all(vals):  # "4,,8": a value left out, not one to skip without a word
            raise InputError(f"--param {name.strip()!r} has an empty value; got {item!r}")
        if name.strip() in grid:
            raise InputError(f"--param {name.strip()!r} is given twice")
        seen: dict = {}
        for v in vals:  # one point per value: 0.2 and 0.20 are the same point
            try:
                key = float(v)
            except ValueError:
                key = v
            if key in seen:
                raise InputError(f"--param {name.strip()}: the value {v!r} repeats "
                                 f"{seen[key]!r}; give each grid value once")
            seen[key] = v
        grid[name.strip()] = vals
    if not grid:
        raise InputError("sweep needs at least one --param NAME=V1,V2,...")
    n = math.prod(len(v) for v in grid.values())
    if n > MAX_POINTS:
        raise InputError(f"a sweep grid may have at most {MAX_POINTS} points; got {n}")
    return grid


#: ``--param scene.NAME=...``: the scene's ``<default name="NAME">``, where NAME alone would
#: also be a setting of the method.
SCENE_PREFIX = "scene."


def classify_grid(grid: dict, loaded, method: str, declared: dict) -> dict[str, str | None]:
    """grid name -> the scene parameter it sets, or None for a method setting; every check a
    grid needs before anything renders. Refused: a name that is both a ``<default>`` of the
    scene and a setting of the method (a sweep of ssao's ``samples`` had swept the scene's
    sampler); two names for one setting (``samples`` and ``ssao.samples``: the table showed
    values never rendered); a setting only of passes the compared output does not read
    (``pcf_radius`` for SSAO: identical points, a "best" picked by timing noise); two values
    that parse the same (``true``, ``1``)."""
    from renderer.declarations import FRAME_PASSES
    from renderer.pipeline import declared_settings, split_settings

    ms = registry.get(method)
    settings = declared_settings(loaded.data, method)
    # the passes the compared output is made from (Method.output_timers, by pass name)
    reads = {*(FRAME_PASSES if ms.lit else FRAME_PASSES[:1]), *(p.name for p in ms.passes)}
    out: dict[str, str | None] = {}
    targets: dict[tuple, str] = {}

    def scene_param(name: str, param: str) -> str:
        if ("scene", param) in targets:  # `d` and `scene.d`: the later had won
            raise InputError(f"--param {name} and --param {targets[('scene', param)]} both set "
                             f"the scene's {param}; give it once")
        targets[("scene", param)] = name
        return param

    for name, values in grid.items():
        if name.startswith(SCENE_PREFIX):
            param = name[len(SCENE_PREFIX):]
            if param not in declared:
                raise InputError(f"--param {name}: the scene declares no <default name="
                                 f"\"{param}\"> (it declares: {', '.join(declared) or 'none'})")
            out[name] = scene_param(name, param)
            continue
        try:
            routed = split_settings(settings, {name: None})
        except InputError:
            if name in declared:
                out[name] = scene_param(name, name)
                continue
            raise
        if name in declared:
            raise InputError(f"--param {name} is both a <default> of the scene and a setting of "
                             f"{ms.name}; write {SCENE_PREFIX}{name} for the scene's, PASS.{name} "
                             f"for the method's")
        owners = [p for p, keys in routed.items() if keys]
        if not any(p in reads for p in owners):
            raise InputError(f"--param {name} is a setting of {', '.join(owners)}, which "
                             f"{ms.name}'s output {ms.output!r} does not read (its passes "
                             f"with settings: {', '.join(p for p in settings if p in reads)}): "
                             f"every point would render the same {ms.output}")
        key = name.rpartition(".")[2]
        for p in owners:
            if (p, key) in targets:
                raise InputError(f"--param {name} and --param {targets[(p, key)]} both set "
                                 f"{p}.{key}; give it once")
            targets[(p, key)] = name
        seen: dict = {}
        setting = settings[owners[0]][key]
        for v in values:
            parsed = setting.parse(v)
            if parsed in seen:
                raise InputError(f"--param {name}: the value {v!r} is {seen[parsed]!r} again "
                                 f"(both are {parsed!r}); give each grid value once")
            seen[parsed] = v
        out[name] = None
    return out


def _rmse_vs_truth(rmse: float, floor: float | None) -> float:
    """The error against the truth: the reference's own noise removed in quadrature."""
    if floor is None:
        return rmse
    return math.sqrt(max(rmse * rmse - floor * floor, 0.0))


def pareto(points: list[dict], x: str = "seconds", y: str = "rmse") -> None:
    """Mark ``pareto=True`` on points no other point beats in both x and y."""
    for p in points:
        p["pareto"] = not any((q[x] <= p[x] and q[y] <= p[y]) and (q[x] < p[x] or q[y] < p[y])
                              for q in points if q is not p)


def mitsuba_fit(loaded, method: str, reference: np.ndarray, ref_floor: float,
                method_params: dict, spps=MITSUBA_SPP, *, footprint: str) -> dict:
    """Fit RMSE(spp) = s * spp^-rate and t(spp) = t0 + c * spp from independent renders at
    the reference's ``footprint`` (at another one the fit would see the footprint's difference
    as an error that no spp removes). One fit per reference image and request in a process:
    methods judged against the same layer (SSDO and SSGI against indirect1.diffuse) share it,
    so their equal-error times come from one measurement (the bench had fitted each anew, and
    two fits of the same renders' errors gave times apart by their timing noise)."""
    import hashlib

    from groundtruth import render as gt

    ms = registry.get(method)
    ref = np.ascontiguousarray(reference, np.float32)
    key = (loaded.content_hash, tuple(loaded.resolution), ms.component, ms.reference,
           repr(sorted((method_params or {}).items())), footprint, tuple(spps), float(ref_floor),
           hashlib.blake2b(ref.tobytes(), digest_size=16).digest())
    if key not in _FITS:
        if len(_FITS) >= KEEP_FITS:
            del _FITS[next(iter(_FITS))]  # the oldest
        _FITS[key] = _fit(gt, loaded, ms, ref, ref_floor, method_params, spps, footprint)
    fit = _FITS[key]
    return {**fit, "points": [dict(p) for p in fit["points"]]}


#: Fits kept by :func:`mitsuba_fit` (a bench fits one per scene and reference layer).
KEEP_FITS = 16
_FITS: dict = {}


def _fit(gt, loaded, ms, reference, ref_floor, method_params, spps, footprint) -> dict:
    rows = []
    for i, n in enumerate(spps):
        def request(seed):
            return gt.settings(loaded, ms.component, spp=max(2, n), seed=seed, passes=2,
                               method_params=method_params, footprint=footprint)

        # Dr.Jit compiles a kernel per sample count: an untimed render at this point's count
        # first, or with an empty kernel cache the 8 and 32 spp points timed their compilation
        # (0.11 and 0.13 s against 0.008 s cached at 32x32: speed-ups of 23-35, not 0.4-0.5).
        gt.render(loaded, request(MITSUBA_SEED0 - 1 - i))
        s = request(MITSUBA_SEED0 + i)
        t0 = time.perf_counter()
        out = gt.render(loaded, s)
        seconds = time.perf_counter() - t0
        img = np.asarray(out.means[ms.reference], np.float32)
        rmse = metrics.rmse(reference, img)
        rows.append({"spp": s.spp, "seconds": seconds, "rmse": rmse,
                     "rmse_vs_truth": _rmse_vs_truth(rmse, ref_floor)})
    spp = np.array([r["spp"] for r in rows], float)
    e = np.array([r["rmse_vs_truth"] for r in rows])
    s, rate = error_law(spp, e)
    c, t0, law = time_law(spp, np.array([r["seconds"] for r in rows]))
    return {"points": rows, "s": s, "rate": rate, "seconds_per_spp": c, "t0": t0,
            "time_law": law, "variant": rows and out.variant}


def time_law(spp: np.ndarray, seconds: np.ndarray) -> tuple[float, float, str]:
    """(seconds per sample, fixed seconds, which law) of t(spp) = t0 + c * spp: the least-squares
    line where its intercept is >= 0 and its samples make at least ``RESOLVED_SHARE`` of the
    largest render's time. Else the times do not tell a fixed cost from a per-sample one (a
    small film, where launches dominate and the times may even fall with spp: a negative slope
    had been clamped to 1e-12 s a sample, so that 400 samples cost what 4 did; equal times give
    a slope of +-1e-18 by rounding alone), and t = c * spp through the point of most samples,
    whose time per sample bounds c from above (t0 >= 0): beyond that point Mitsuba's time is
    overstated, never understated."""
    last = int(np.argmax(spp))
    if len(spp) > 1:
        c, t0 = np.polyfit(spp, seconds, 1)
        if t0 >= 0 and c * spp[last] >= RESOLVED_SHARE * seconds[last]:
            return float(c), float(t0), "linear"
    return float(seconds[last] / spp[last]), 0.0, "proportional"


#: The share of the largest fit render's time its samples must make for the fitted line to be
#: taken (:func:`time_law`): below it the slope is within the times' noise (flat times of
#: 0.047, 0.040 and 0.047 s fit a slope giving 400 spp 0.08 s, against 0.59 s through 32 spp).
RESOLVED_SHARE = 0.25


def error_law(spp: np.ndarray, rmse: np.ndarray) -> tuple[float, float]:
    """(s, rate) of RMSE = s * spp^-rate, least squares in log-log over the points with an
    error (the rate within :data:`RATE_RANGE`; one point: the independent-sample rate)."""
    ok = rmse > 0
    if ok.sum() == 0:
        return 0.0, INDEPENDENT_RATE
    x, y = np.log(spp[ok]), np.log(rmse[ok])
    rate = (INDEPENDENT_RATE if ok.sum() == 1
            else float(np.clip(-np.polyfit(x, y, 1)[0], *RATE_RANGE)))
    return float(np.exp(np.mean(y + rate * x))), rate


def equal_error_seconds(fit: dict, error: float) -> float | None:
    """Mitsuba's seconds to reach RMSE ``error`` by the fit: t(n) at n = (s / error)^(1 / rate)
    samples, and a render has at least one. The linear law gives t0 + c * n. The proportional
    law's c * n holds from its point of most samples up (it overstates there, t0 >= 0); below
    it, it understated by the launches it leaves out: 0.45 spp of mirror-floor's SSR at 0.003 s,
    where a 2 spp render took 0.026 s. There the time is the least one measured at n samples or
    more, since fewer samples take no longer."""
    if error <= 0 or fit["s"] <= 0:
        return None
    n = max((fit["s"] / error) ** (1.0 / fit["rate"]), 1.0)
    if fit["time_law"] == "linear":
        return fit["t0"] + fit["seconds_per_spp"] * n
    measured = [p["seconds"] for p in fit["points"] if p["spp"] >= n]
    return min(measured) if measured else fit["seconds_per_spp"] * n


def run(scene, method: str, grid: dict[str, list[str]], *, resolution=None, spp=None,
        repeats: int = 5, warmup: int = 1, with_mitsuba: bool = True, spps=MITSUBA_SPP,
        progress=None, executor=None, monitor=None, footprint: str | None = None,
        scene_params: dict | None = None) -> dict:
    """Every point of ``grid`` (an empty grid is the default setting alone). ``executor``
    (:mod:`groundtruth.tasks`) may render the points' references on a cluster; the points
    themselves (method timing, the Mitsuba fit's timed renders) stay in this process, so that
    the two times of the equal-error ratio are measured on the same machine.
    ``scene_params``: ``<default>`` values of every point (a point's own scene parameter of
    the same name wins)."""
    import scenes

    from groundtruth.tasks import SerialExecutor, run_jobs

    from .compare import reference_request

    source = scenes.resolve(scene)
    declared = scenes.source.declared_defaults(source.path)
    method = registry.get(method).name  # a user method's name, not the path it was given by
    names = list(grid)
    points, fits, loaded_by_params = [], {}, {}
    jobs = []
    # checked on the scene with its own defaults (the passes and settings it builds), which the
    # points without scene parameters then render
    base = dict(scene_params or {})
    loaded_by_params[()] = scenes.load(source, resolution=resolution, parameters=base)
    kinds = classify_grid(grid, loaded_by_params[()], method, declared)
    both = sorted((name, kinds[name]) for name in grid if kinds[name] in base)
    if both:  # the --param value had rendered while the record kept --scene-set's
        name, param = both[0]
        raise InputError(f"--param {name} sets the scene's {param}, which --scene-set gives too "
                         f"({param}={base[param]}); give it once")
    for values in itertools.product(*(grid[n] for n in names)):
        setting = dict(zip(names, values))
        own = {kinds[k]: v for k, v in setting.items() if kinds[k] is not None}
        method_settings = {k: v for k, v in setting.items() if kinds[k] is None}
        key_params = tuple(sorted(own.items()))
        if key_params not in loaded_by_params:  # method settings alone do not change the scene
            loaded_by_params[key_params] = scenes.load(source, resolution=resolution,
                                                       parameters={**base, **own})
        loaded = loaded_by_params[key_params]
        why = unlit(loaded, registry.get(method))
        if why:  # before any reference is rendered (a not-judged point had been exit 70)
            raise InputError(f"{source.name} {method} is not judged ({why}): a sweep has no "
                             "error to measure")
        jobs.append((setting, own, method_settings, loaded))
    if not any(job[3] is loaded_by_params[()] for job in jobs):
        # every point sets a scene parameter: the defaults' scene only answered the checks,
        # and its live Mitsuba objects would slow the points' renders (scenes.LoadedScene)
        loaded_by_params.pop(()).release_mitsuba()

    def needs(job):
        return [reference_request(job[3], method, job[2], spp=spp, footprint=footprint)]

    def on_start(i, job):
        if progress:
            progress(i, len(jobs), " ".join(f"{k}={v}" for k, v in job[0].items()))

    def one(job):
        setting, scene_params, method_settings, loaded = job
        cmp = compare(None, method, loaded=loaded, settings=method_settings, spp=spp,
                      repeats=repeats, warmup=warmup, metric_names=("rmse", "relmse"),
                      footprint=footprint, budget_footprint=False, null_outputs=False)
        rec = cmp.record
        if rec.get("not_judged"):  # known only from the reference: no light reaches the camera
            raise InputError(f"{rec['scene']} {method} is not judged ({rec['not_judged']}): a "
                             "sweep has no error to measure")
        rmse = next(m for m in rec["metrics"] if m["name"] == "rmse")
        floor = rmse["noise_floor"]
        point = {"setting": setting, "seconds": output_seconds(method, rec["timing"]["passes"]),
                 "frame_seconds": rec["timing"]["method_ms"] / 1e3,
                 "rmse": _rmse_vs_truth(rmse["value"], floor), "rmse_raw": rmse["value"],
                 "rmse_floor": floor,
                 "relmse": next(m["value"] for m in rec["metrics"] if m["name"] == "relmse"),
                 "passes": rec["timing"]["passes"], "settings": rec["settings"],
                 # a radius other than the scene's own leaves the sample plan: the floor moves
                 "reference_spp": rec["reference"]["spp"],
                 "reference_spp_from": rec["reference"]["spp_from"]}
        # The algorithm's own error (against the screen-bound layer, or the reference for a
        # method without one), beside its noise floor: what a setting can still improve.
        # which points rendered the same image (a setting the output's passes ignore here:
        # ssr-hiz's rays on a mirror, whose one ray is the mirror direction)
        point["_digest"] = images.digest(cmp.output)
        alg = rec["budget"]["terms"][-1]
        point["algorithm_rmse"] = alg["rmse"]
        point["algorithm_floor"] = alg.get("noise_floor", floor)
        # One fit per layer: SSDO's indirect1.diffuse is the same quantity at every radius (its
        # images differ in the last bits), and a sweep of the radius had fitted it once per
        # value, from renders with the same errors, with times apart by their noise alone
        # (speed-ups of 0.29 and 0.69). AO's layer, and a .near one, are other images.
        radius = rec["reference"]["method_params"]["radius"]
        key = (tuple(sorted(scene_params.items())),
               radius if depends_on_radius(rec["reference"]["layer"]) else None)
        if with_mitsuba and key not in fits:
            # "radii": the first rendered the fit's references, the others share it
            fits[key] = {"fit": mitsuba_fit(loaded, method, cmp.reference, floor or 0.0,
                                            rec["reference"]["method_params"], spps,
                                            footprint=rec["reference"]["footprint"]),
                         "radii": []}
        if with_mitsuba:
            if radius not in fits[key]["radii"]:
                fits[key]["radii"].append(radius)
            fit = fits[key]["fit"]
            t_m = equal_error_seconds(fit, point["rmse"])
            point["mitsuba_seconds"] = t_m
            point["speedup"] = None if t_m is None else t_m / max(point["seconds"], 1e-12)
        return point

    # one scene's Mitsuba objects at a time: the fit's timed renders beside the other points'
    # scenes would run slower (scenes.LoadedScene)
    step = scenes.one_scene_at_a_time(one, jobs, lambda job: job[3])
    points = run_jobs(jobs, step, executor=executor or SerialExecutor(), needs=needs,
                      ordered=True, on_start=on_start, monitor=monitor, step_name="points")
    loaded = jobs[-1][3]
    first_of: dict = {}
    for p in points:
        digest = p.pop("_digest")
        if digest in first_of:
            p["same_output_as"] = first_of[digest]
        else:
            first_of[digest] = p["setting"]
    pareto(points)
    identical = len(points) > 1 and len(first_of) == 1
    # one image at every point: no setting is better, whatever the rounding of their errors
    best = None if identical else min(points, key=lambda p: p["rmse"])
    return {"scene": source.name, "method": method, "grid": grid, "scene_params": base,
            "resolution": list(loaded.resolution), "points": points,
            "mitsuba": [dict(f["fit"], scene_params={**base, **dict(k[0])}, radius=f["radii"][0],
                             radii=f["radii"]) for k, f in fits.items()],
            "error_floor": points[0]["rmse"] if identical else best["rmse"],
            "error_floor_setting": None if identical else best["setting"],
            "identical_outputs": identical}
