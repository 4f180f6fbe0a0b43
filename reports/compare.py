"""One comparison: a scene, a method, its ground-truth component, the numbers and the why.

The record is plain JSON data (see :mod:`reports.schema`); everything measured in seconds lives
under ``timing`` so the rest is byte-stable for the same inputs.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import metrics
from renderer import registry
from scenes.errors import InputError
from scenes.registry import method_radius, radius_origin, scene_unit_defaults

from . import budget, images, nulls, renders
from .baseline import estimator_of
from .phases import phase

#: The reference footprint a comparison uses unless told otherwise: the rasterizer samples
#: pixel centres, so a box-filtered reference would count every silhouette and shadow edge
#: that crosses a pixel as the method's error.
FOOTPRINT = "centre"
#: Against the visible part and the screen-bound layer: the algorithm's own error. mean_bias
#: too: a half of hard-depth-range's SSDO and SSGI and a double of env-sky's SSDO had been blind,
#: within the margins by RMSE and relMSE against every layer, and far by their mean.
VISIBLE_METRICS = budget.LAYER_METRICS
BLAME_PARTS = ("visible", "offscreen", "hidden")


@dataclass
class Comparison:
    record: dict
    reference: np.ndarray
    reference_variance: np.ndarray
    output: np.ndarray
    extra: dict = field(default_factory=dict)  # name -> image (blame maps, FLIP map)
    #: the layer the method's own error is measured against (the budget's screen-bound or
    #: visible layer), where its budget has one
    screen: np.ndarray | None = None


def _rgb(a: np.ndarray) -> np.ndarray:
    return images.as_rgb(a).astype(np.float32)


def _check_finite(name: str, image: np.ndarray) -> None:
    bad = int((~np.isfinite(image)).any(axis=-1).sum()) if image.ndim == 3 else int((~np.isfinite(image)).sum())
    if bad:
        raise RuntimeError(f"{name} has {bad} non-finite pixels: every output must be finite")


def check_non_negative(method: str, output_name: str, image: np.ndarray) -> None:
    """A rendered output's radiance is >= 0: negative pixels had been bad input to HDR-FLIP in
    ``ssgi compare`` (exit 2, naming neither), a failed comparison in a report and numbers in a
    sweep. (A file given by ``--image`` is the user's input, checked as such.)"""
    from renderer.errors import NegativeOutputError

    bad = int((image < 0).any(axis=-1).sum())
    if bad:
        raise NegativeOutputError(f"{output_name!r} of method {method!r} has {bad} pixels with "
                                  f"negative values (least {float(image.min()):.3g}): radiance "
                                  f"is >= 0")


def method_settings(loaded, method: str, settings: dict | None) -> tuple[dict, dict]:
    """(the renderer's resolved settings per pass, the ground truth's method params), decided
    once by the renderer (:func:`renderer.pipeline.resolve_settings`; a bad key or value is
    bad input before any reference is rendered). The radius keys both: a radius method's own r,
    else the scene's."""
    from renderer import pipeline

    resolved = pipeline.resolve_settings(loaded.data, method, settings)
    own = pipeline.radius_passes(loaded.data, method)
    radii = {s["radius"] for p, s in resolved.items() if "radius" in s and p in own}
    radius = radii.pop() if len(radii) == 1 else method_radius(loaded.data.info or None,
                                                               loaded.data)
    if not (math.isfinite(radius) and radius > 0):  # the passes' own bound is > 0 already
        raise InputError(f"setting 'radius' must be a finite number > 0; got {radius!r}")
    return resolved, {"radius": float(radius)}


def _blame(ref, prefix: str, uses_radius: bool) -> tuple[dict, dict]:
    """Energy fractions of the visible / off-screen / hidden parts, and for a method with a
    radius the share beyond it (SSR has none: its reach is max_distance, not r)."""
    total = _rgb(ref.layer(prefix))
    parts = {p: _rgb(ref.layer(f"{prefix}.{p}")) for p in BLAME_PARTS}
    lit = metrics.energy(total).sum()
    if lit <= 0:
        return {"energy": 0.0, "visible": None, "offscreen": None, "hidden": None,
                "far_share": None, "reach_share": None}, {}
    fr = metrics.blame_fractions(total, parts["visible"], parts["offscreen"], parts["hidden"],
                                 tolerance=0.02)
    summary = {"energy": float(lit), "visible": fr.visible, "offscreen": fr.offscreen,
               "hidden": fr.hidden, "far_share": None, "reach_share": None}
    if uses_radius:
        far = _rgb(ref.layer(f"{prefix}.far"))
        summary["far_share"] = metrics.far_field_share(total, far)
        # what the method can reach: senders on screen and within r (the shares above count
        # senders at any distance; cornell's SSDO: 90 % visible, 8.4 % within r)
        summary["reach_share"] = float(metrics.energy(_rgb(ref.layer(f"{prefix}.visible.near")))
                                       .sum() / lit)
        parts["far"] = far
    return summary, metrics.blame_fraction_maps(total, parts)


def compare(scene, method: str, *, resolution=None, scene_params=None, settings=None,
            spp: int | None = None, cache_dir=None, repeats: int = 3, warmup: int = 1,
            metric_names=None, loaded=None, flip_floor_draws: int | None = None,
            null_outputs: bool = True, footprint: str | None = None,
            budget_footprint: bool = True, image=None,
            shared_renders: bool = False) -> Comparison:
    """Render ``method`` on ``scene`` and compare it with its ground-truth component.

    ``footprint``: the reference's pixel footprint, ``"centre"`` (the default, :data:`FOOTPRINT`:
    rays through pixel centres, where the rasterizer samples) or ``"area"`` (the box-filtered
    pixel); the record's ``reference.footprint`` says which.
    ``flip_floor_draws``: Monte Carlo draws for HDR-FLIP's noise floor (None: the metrics
    default; 0: no floor). One HDR-FLIP at 256x256 costs seconds, so reports may skip it.
    ``null_outputs``: also measure the broken outputs of :mod:`reports.nulls` (``nulls``).
    ``budget_footprint``: render the other footprint's reference too, so that the error budget
    (:mod:`reports.budget`, ``budget``) starts from the box-filtered pixel; without it the
    budget starts at the pixel centre.
    ``image``: a file rendered elsewhere compared as ``method``'s output (:mod:`reports.external`)
    instead of rendering it; the record's ``output_source`` says which.
    ``shared_renders``: take the result of an earlier render that did the same work
    (:mod:`reports.renders`; a report's ``ssdo-do`` is its ``ssdo`` render); the record's
    ``timing.render_of`` names the method that rendered it.

    The work is :func:`stage` (the references and the render) then :func:`evaluate`."""
    return evaluate(stage(scene, method, resolution=resolution, scene_params=scene_params,
                          settings=settings, spp=spp, cache_dir=cache_dir, repeats=repeats,
                          warmup=warmup, metric_names=metric_names, loaded=loaded,
                          flip_floor_draws=flip_floor_draws, null_outputs=null_outputs,
                          footprint=footprint, budget_footprint=budget_footprint, image=image,
                          shared_renders=shared_renders))


@dataclass
class Staged:
    """A comparison's first half (:func:`stage`): its input checked, its references in memory
    and the method's output rendered or read. All that needs the GL context, Mitsuba or the
    reference cache is done, so :func:`evaluate` may run on any thread."""
    loaded: object
    ms: object
    settings: dict | None
    footprint: str
    budget_footprint: bool
    method_params: dict
    ref: object  # the comparison's reference
    other: object | None  # the other footprint's, where the budget or an area comparison needs it
    output: np.ndarray  # RGB float32, finite and (rendered) non-negative
    source: dict
    passes: list
    timings: dict
    used: dict | None
    render_of: str | None
    image: object
    spp_from: str  # where the reference's sample count came from
    radius_from: str
    metric_names: tuple | None
    flip_floor_draws: int | None
    null_outputs: bool


def stage(scene, method: str, *, resolution=None, scene_params=None, settings=None,
          spp: int | None = None, cache_dir=None, repeats: int = 3, warmup: int = 1,
          metric_names=None, loaded=None, flip_floor_draws: int | None = None,
          null_outputs: bool = True, footprint: str | None = None,
          budget_footprint: bool = True, image=None, shared_renders: bool = False) -> Staged:
    """The first half of :func:`compare` (its arguments): checks, both references (from the
    cache or rendered now) and the method's render, on the calling thread."""
    import groundtruth
    import scenes
    from groundtruth.render import settings as render_settings
    from renderer import pipeline

    ms = registry.get(method)
    method = ms.name
    footprint = groundtruth.check_footprint(FOOTPRINT if footprint is None else footprint)
    if loaded is None:
        loaded = scenes.load(scene, resolution=resolution, parameters=scene_params)
    check_applies(loaded, ms)
    _, method_params = method_settings(loaded, method, settings)
    radius_from = ("--set radius" if "radius" in (settings or {}) and ms.uses_radius else
                   radius_origin(loaded.data.info or None, loaded.data))
    if image is not None:  # checked before the reference: a bad file is bad input, at once
        from . import external

        given, source = external.read(image, ms, *loaded.resolution)
        external.check_origin(image, source, loaded, ms, method_params["radius"], radius_from)
    with phase("references"):
        ref = groundtruth.get_reference(loaded, ms.component, spp=spp, cache_dir=cache_dir,
                                        method_params=method_params, footprint=footprint)
    if image is None:
        with phase("gl"):
            if shared_renders:
                result, render_of = renders.render(loaded.data, method, settings,
                                                   repeats=repeats, warmup=warmup, lighting=False)
            else:
                result = pipeline.render(loaded.data, method, settings, repeats=repeats,
                                         warmup=warmup, lighting=False)
                render_of = method
        given, source = result.outputs[ms.output], {"kind": "render", "origin": ms.origin}
        passes, timings, used = list(result.passes), result.timings, _plain(result.settings)
    else:
        passes, timings, used, render_of = [], {}, None, None
    output = _rgb(given)
    _check_finite(f"{method} output '{ms.output}'", output)
    if image is None:
        check_non_negative(method, ms.output, output)
    other = None
    if budget_footprint or footprint == "area":
        # The centre reference at the comparison's spp (or, on an area comparison, the count a
        # centre comparison would use: the sample plan's or the default); the box-filtered one
        # beside a centre comparison at a share of the default (or of --spp).
        other_fp = "area" if footprint == "centre" else "centre"
        other_spp = budget.footprint_spp(ms.component, spp) if other_fp == "area" else spp
        with phase("references"):
            other = groundtruth.get_reference(loaded, ms.component, spp=other_spp,
                                              cache_dir=cache_dir, method_params=method_params,
                                              footprint=other_fp)
    # Here too, not in evaluate(): the sample count asks the scene's Mitsuba sampler, whose log
    # calls back into Python under Mitsuba's lock (two threads there deadlock on it and the GIL)
    spp_from = render_settings(loaded, ms.component, spp=spp, method_params=method_params,
                               footprint=ref.footprint).spp_from
    return Staged(loaded=loaded, ms=ms, settings=settings, footprint=footprint,
                  budget_footprint=budget_footprint, method_params=method_params, ref=ref,
                  other=other, output=output, source=source, passes=passes, timings=timings,
                  used=used, render_of=render_of, image=image, spp_from=spp_from,
                  radius_from=radius_from,
                  metric_names=None if metric_names is None else tuple(metric_names),
                  flip_floor_draws=flip_floor_draws, null_outputs=null_outputs)


def evaluate(st: Staged) -> Comparison:
    """The second half of :func:`compare`: the metrics, HDR-FLIP, the budget, the broken
    outputs and the blame of a :class:`Staged` comparison. It reads only what ``st`` holds, so
    comparisons staged one after the other may be evaluated side by side on threads."""
    loaded, ms, settings, footprint = st.loaded, st.ms, st.settings, st.footprint
    method, ref, image, used, output = ms.name, st.ref, st.image, st.used, st.output
    reference, variance = _rgb(ref.layer(ms.reference)), _rgb(ref.variance(ms.reference))
    names = st.metric_names or (loaded.source.info.metrics if loaded.source.info else
                                ("rmse", "relmse", "flip_hdr", "ssim", "mean_bias"))
    unjudged = not_judged(loaded, ms, reference)
    names, undefined = metrics.defined_metrics(names, reference, not_judged=unjudged)
    extra = {}
    try:
        with phase("metrics"):
            evaluated = metrics.evaluate(reference, variance, output,
                                         metrics=[n for n in names if n != "flip_hdr"])
        if "flip_hdr" in names:
            with phase("flip"):
                flip_result, extra["flip_map"] = _flip(reference, variance, output,
                                                       st.flip_floor_draws)
            evaluated.insert(list(names).index("flip_hdr"), flip_result)
    except metrics.MetricInputError as exc:
        if image is None:
            raise
        # a value no metric takes (HDR-FLIP's range, a negative radiance): say which file
        raise metrics.MetricInputError(f"--image {image}: {exc}") from None
    record = {
        "scene": loaded.name, "scene_path": str(loaded.source.path),
        "scene_hash": loaded.content_hash, "scene_params": dict(loaded.parameters),
        "method": method, "output": ms.output, "resolution": list(loaded.resolution),
        "settings": used, "passes": st.passes, "output_source": st.source,
        "reference": {"component": ms.component, "layer": ms.reference,
                      "spp": int(ref.meta.get("spp", 0)), "seed": int(ref.meta.get("seed", 0)),
                      "footprint": ref.footprint,
                      "variant": ref.meta.get("variant"), "key": ref.meta.get("key"),
                      "estimator": estimator_of(ref.meta),
                      "method_params": st.method_params, "spp_from": st.spp_from,
                      "radius_from": st.radius_from},
        "metrics": [r.to_dict() for r in evaluated],
        "visible": None, "blame": None, "mask_errors": None,
    }
    scaled = {k: v for k, v in scene_unit_defaults(loaded.data.info or None, loaded.data).items()
              if any(k in s for s in (used or {}).values()) and k not in (settings or {})}
    if scaled:
        record["scene_unit_defaults"] = scaled
    if undefined:
        record["undefined_metrics"] = undefined
    if unjudged:
        record["not_judged"] = unjudged
    # the visible layer, the budget, the broken outputs and the blame maps
    with phase("metrics"):
        vis = None
        if ms.visible and not unjudged:
            vis, vis_var = _rgb(ref.layer(ms.visible)), _rgb(ref.variance(ms.visible))
            defined, undefined_vis = metrics.defined_metrics(VISIBLE_METRICS, vis)
            against = metrics.evaluate(vis, vis_var, output, metrics=list(defined))
            record["visible"] = {"layer": ms.visible, "metrics": [r.to_dict() for r in against]}
            if undefined_vis:  # why a bound on one of them cannot be judged (reports/thresholds)
                record["visible"]["undefined_metrics"] = undefined_vis
        centre, area = ref, None
        if st.other is not None:
            centre, area = (ref, st.other) if footprint == "centre" else (st.other, ref)
        record["budget"], held = budget.of_comparison(
            ms, centre, area if st.budget_footprint else None, output)
        for name, r in (("centre", centre), ("area", area if st.budget_footprint else None)):
            if r is not None:  # which references the chain ran through (the area one at fewer spp)
                record["budget"][f"{name}_reference"] = {"key": r.meta.get("key"),
                                                         "spp": int(r.meta.get("spp", 0))}
        if st.null_outputs:
            record["nulls"] = nulls.measure(output, reference, names=names, visible=vis,
                                            visible_names=VISIBLE_METRICS,
                                            screen=None if held is None else held[0],
                                            off_value=ms.off_value)
        if ms.blame:
            summary, maps = _blame(ref, ms.blame, ms.uses_radius)
            record["blame"] = summary
            extra.update({f"blame_{k}": v for k, v in maps.items()})
            if summary["energy"]:
                parts = {p: _rgb(ref.layer(f"{ms.blame}.{p}")) for p in BLAME_PARTS}
                masks = metrics.blame_masks(reference, parts)
                record["mask_errors"] = {
                    k: (None if v is None else float(v))
                    for k, v in metrics.error_by_mask(reference, output, masks).items()}
                record["mask_pixels"] = {k: int(np.count_nonzero(m)) for k, m in masks.items()}
    timings = st.timings
    record["timing"] = {"passes": _plain(timings),
                        "method_ms": float(sum(t["wall_ms"] for t in timings.values())),
                        # the passes the compared output needs (what sweeps and plots time)
                        "output_seconds": ms.seconds_of(timings) if timings else None,
                        "reference_seconds": float(ref.render_seconds),
                        "reference_spp": int(ref.meta.get("spp", 0)),
                        "reference_cache_hit": bool(ref.cache_hit)}
    if st.render_of not in (None, method):
        record["timing"]["render_of"] = st.render_of
    return Comparison(record=record, reference=reference, reference_variance=variance,
                      output=output, extra=extra, screen=None if held is None else held[0])


def applicable(loaded, extra=()) -> tuple[str, ...]:
    """The methods a scene calls for (:func:`renderer.registry.for_scene`), plus the ``extra``
    (user) methods that apply to its materials."""
    names = registry.for_scene(loaded.data)
    more = tuple(m.name for m in map(registry.get, extra)
                 if m.name not in names and m.applies_to(loaded.data))
    # once each: one folder given as ./um and ./um/method.toml is one method (two comparisons
    # of it had made a report that ssgi check and --baseline refuse)
    return names + tuple(dict.fromkeys(more))


def check_applies(loaded, ms) -> None:
    """A built-in method runs on the scenes that call for it; a user method on any scene
    with the materials it needs."""
    names = registry.for_scene(loaded.data)
    if ms.origin == "built-in" and ms.name not in names or not ms.applies_to(loaded.data):
        raise InputError(f"method {ms.name!r} does not apply to scene {loaded.name!r} "
                         f"(applicable: {', '.join(names)})")


def reference_request(loaded, method: str, settings=None, *, spp=None, cache_dir=None,
                      footprint=None):
    """The reference :func:`compare` asks for, as a ``Prepared`` request
    (the same arguments to the same function, so the keys agree), after the same checks."""
    from groundtruth.reference import prepare


    _, method_params = method_settings(loaded, method, settings)  # bad input before submitting
    return prepare(loaded, registry.get(method).component, spp=spp, cache_dir=cache_dir,
                   method_params=method_params,
                   footprint=FOOTPRINT if footprint is None else footprint)


_FLIP_MEMO: dict[bytes, tuple] = {}
_FLIP_MEMO_SIZE = 8
_FLIP_LOCK = threading.Lock()  # comparisons are evaluated on threads (reports.evaluation)


def _flip_map(reference: np.ndarray, output: np.ndarray):
    """HDR-FLIP map, memoised on the images' bytes: the linear march and the min-Z walk give
    bit-identical images on mirrors, and one evaluation is 13 exposures' worth of filtering.
    Two threads asking for the same map at once may both compute it (the same bits)."""
    import hashlib

    key = hashlib.sha256(reference.tobytes() + b"|" + output.tobytes()
                         + str(reference.shape).encode()).digest()
    with _FLIP_LOCK:
        kept = _FLIP_MEMO.get(key)
    if kept is not None:
        return kept
    made = metrics.flip_hdr_map(reference, output)
    with _FLIP_LOCK:
        if key not in _FLIP_MEMO and len(_FLIP_MEMO) >= _FLIP_MEMO_SIZE:
            _FLIP_MEMO.pop(next(iter(_FLIP_MEMO)))
        _FLIP_MEMO[key] = made
    return made


def _flip(reference, variance, output, draws: int | None):
    """HDR-FLIP from one evaluation: the map is kept for the images, its mean is the value."""
    from metrics.reduce import stable_mean

    flip_map, used = _flip_map(reference, output)
    floor = None
    params = dict(used)
    if draws != 0:
        options = {} if draws is None else {"draws": draws}
        floor = metrics.noise_floor("flip_hdr", reference, variance, **options)
        params["floor_draws"] = draws if draws is not None else metrics.DEFAULT_DRAWS
    result = metrics.MetricResult(
        name="flip_hdr", value=stable_mean(flip_map), params=params, noise_floor=floor,
        mask_pixels=int(flip_map.size), lower_is_better=True, signed=False,
        floor_method=None if floor is None else "monte_carlo")
    return result, flip_map


def not_judged(loaded, ms, reference: np.ndarray) -> str | None:
    """Why a comparison can say nothing about the method, or None.

    A scene that emits no light (no emitter, or every one of zero intensity) has a black
    reference and, for every light-dependent method, a black output: rmse = relmse = flip = 0
    there is no score. Nor is a direct-light comparison whose reference is black (no light
    reaches what the camera sees). AO needs no light; a black one-bounce layer with light in
    the scene (a convex sphere in a furnace) is judged: the method must be black too."""
    if ms.component == "ao" or float(np.max(reference, initial=0.0)) > 0:
        return None
    why = unlit(loaded, ms)
    if why:
        return why
    if ms.component in ("direct", "full"):
        return "no light reaches what the camera sees: the reference is black"
    return None


def unlit(loaded, ms) -> str | None:
    """Why no comparison of method ``ms`` on this scene can be judged, known before anything is
    rendered: the scene emits no light, and the method needs some (:func:`not_judged`)."""
    if ms.component == "ao" or any(_emits(e) for e in loaded.data.emitters):
        return None
    return "the scene emits no light: reference and method are black by construction"


def _emits(emitter) -> bool:
    for name in ("intensity", "radiance", "irradiance"):
        if hasattr(emitter, name) and float(np.max(np.asarray(getattr(emitter, name)))) > 0:
            return True
    if getattr(emitter, "kind", None) == "envmap":
        return emitter.scale > 0 and float(np.max(emitter.data, initial=0.0)) > 0
    return False


def _plain(obj):
    """JSON-ready copy (numpy scalars to Python)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def save_images(cmp: Comparison, folder: Path, stem: str) -> dict[str, str]:
    """reference / method / amplified difference / FLIP map PNGs and the side-by-side strip;
    returns file names relative to ``folder``."""
    exposure = images.exposure_for(cmp.reference)
    ref8 = images.tonemap(cmp.reference, exposure)
    out8 = images.tonemap(cmp.output, exposure)
    diff8 = images.difference(cmp.reference, cmp.output, exposure)
    flip_map = cmp.extra.get("flip_map")
    if flip_map is None:
        flip_map, _ = metrics.flip_hdr_map(cmp.reference, cmp.output)
    flip8 = images.heatmap(flip_map)
    files = {"reference": ref8, "method": out8, "difference": diff8, "flip": flip8,
             "side_by_side": images.strip([ref8, out8, diff8, flip8])}
    for k, v in cmp.extra.items():
        if k.startswith("blame_"):
            files[k] = images.heatmap(v)
    names = {}
    for k, img in files.items():
        name = f"{stem}.{k}.png"
        images.write_png(folder / name, img)
        names[k] = name
    return names
