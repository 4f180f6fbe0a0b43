"""Deltas against a baseline report, and which of them are significant regressions.

A change counts as a regression when the error (in the metric's error form, see
:func:`metrics.error_form`) grows by more than ``REL_TOLERANCE`` of the baseline value,
``FLOOR_MARGIN`` noise floors and ``ABS_MARGIN``: smaller moves are within what the references'
own Monte Carlo noise, the tolerance and float rounding allow. Where the two references are
other draws, the floor is both draws' together (in quadrature): a baseline at 8 spp beside a
run at 256 had been judged by the new, smaller floor alone, and cornell's direct light, the
renderer unchanged, read as a regression of relMSE and mean bias. A metric with no floor to
weigh (SSIM, PSNR, HDR-FLIP in a report) is compared only where both references are the same
draw (sample count and seed). The metrics against the visible part and the screen-bound layer
(the algorithm's own error, ``against`` ``visible`` and ``screen``) are compared as those
against the reference are.

A baseline is matched by scene, method and identity: the scene hash (the file's content, the
files it references, its parameters and film size), the method settings and the reference's
layer and footprint. A baseline of other scenes only is refused before any work
(:func:`check_comparable`); a comparison whose baseline is another version is reported as not
comparable, never given deltas across resolutions.
"""
from __future__ import annotations

import math

import metrics
from scenes.errors import InputError

from .schema import find
from .thresholds import ABS_MARGIN, metrics_of

REL_TOLERANCE = 0.05  # 5 % relative growth of an error is the smallest change we flag
FLOOR_MARGIN = 3.0  # and it must exceed three noise floors
# and ABS_MARGIN, the gate's own: furnace's SSDO has an RMSE of 0 and a floor of 0, where
# another driver's rounding gives 1e-9
#: The layers a comparison's metrics are measured against, where its record keeps them.
LAYERS = ("reference", "visible", "screen")


def _error(m: dict) -> float:
    r = metrics.MetricResult.from_dict(m)
    return metrics.error_form(r.name, r.value)


def comparable(new: dict, old: dict) -> str | None:
    """Why the baseline's comparison ``old`` cannot be compared with ``new``, or None: another
    scene content (file, referenced files, parameters) or film size (both in the scene hash),
    other method settings, another reference layer, pixel footprint or estimator
    (:func:`estimator_of`; a baseline from before it was recorded has none)."""
    if not old.get("scene_hash") or old.get("scene_hash") != new.get("scene_hash"):
        return (f"the baseline's {old.get('scene')} is another scene version or film size "
                f"({_film(old)} against {_film(new)}; scene hashes "
                f"{str(old.get('scene_hash'))[:12]} and {str(new.get('scene_hash'))[:12]})")
    if old.get("settings") != new.get("settings") and None not in (old.get("settings"),
                                                                   new.get("settings")):
        keys = sorted(k for k in set(old["settings"]) | set(new["settings"])
                      if old["settings"].get(k) != new["settings"].get(k))
        return f"other method settings ({', '.join(keys) or 'passes'})"
    for field in ("component", "layer", "footprint", "estimator"):
        a = (old.get("reference") or {}).get(field)
        b = (new.get("reference") or {}).get(field)
        if a != b:
            return f"another reference {field} ({_said(a)} against {_said(b)})"
    return None


def estimator_of(meta: dict) -> dict:
    """What makes a reference's expected value, beyond the scene and its layer: the cache format
    (which also versions the footprints' rays) and the integrator's version. Another sample
    count or seed is the same estimate with other noise, which the floors allow for; these
    are another estimate (the centre rays' square changed cornell's direct light at the
    edges through pixel centres, and so its relMSE from 1.37e-3 to 9.9e-4)."""
    return {"cache_format": meta.get("cache_format"),
            "integrator_version": meta.get("integrator_version")}


def _samples(c: dict) -> tuple:
    """The reference's draw: its sample count and seed (the same pair, the same image)."""
    ref = c.get("reference") or {}
    return ref.get("spp"), ref.get("seed")


def _said(value) -> str:
    if value is None:
        return "none recorded"
    if isinstance(value, dict):
        return ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in value.items())
    return str(value)


def _film(c: dict) -> str:
    r = c.get("resolution")
    return f"{r[0]}x{r[1]}" if isinstance(r, list) and len(r) == 2 else "unknown size"


def check_comparable(baseline: dict, loaded: list, path) -> None:
    """Before any work: a baseline must hold a comparison of at least one scene this report
    renders, of the same content at the same film size (the scene hash); one of other scenes
    only would check nothing and is refused."""
    wanted = {(ld.name, ld.content_hash) for ld in loaded}
    have = {(c["scene"], c.get("scene_hash")) for c in baseline["comparisons"]}
    if not wanted & have:
        held = sorted({f"{c['scene']} {_film(c)}" for c in baseline["comparisons"]})
        asked = sorted(f"{ld.name} {ld.resolution[0]}x{ld.resolution[1]}" for ld in loaded)
        raise InputError(f"baseline {path} holds no comparison of this report's scenes at their "
                         f"content and film size (it holds: {', '.join(held[:6]) or 'none'}"
                         f"{', ...' if len(held) > 6 else ''}; this report: "
                         f"{', '.join(asked[:6])}{', ...' if len(asked) > 6 else ''})"
                         + _why_not(baseline, loaded))


def _why_not(baseline: dict, loaded: list) -> str:
    """Where a scene of the same name and film is in both, why it is not the same scene (the
    two lists alone would read the same)."""
    by_name = {ld.name: ld for ld in loaded}
    for c in baseline["comparisons"]:
        ld = by_name.get(c["scene"])
        if ld is None or _film(c) != f"{ld.resolution[0]}x{ld.resolution[1]}":
            continue
        if not c.get("scene_hash"):
            return (f"; its {c['scene']} has no scene_hash, so it cannot be told to be this "
                    "content (re-run ssgi report for a baseline)")
        return (f"; its {c['scene']} has scene_hash {c['scene_hash'][:12]}, this one "
                f"{ld.content_hash[:12]}: the scene file or a file it references differs")
    return ""


def compared_nothing(report: dict) -> bool:
    """A baseline was given and not one comparison could be weighed against it (a report from
    before the count was kept has none, and is taken to have compared)."""
    base = report.get("baseline")
    return isinstance(base, dict) and base.get("compared", 1) == 0


def not_comparable(report: dict) -> list[str]:
    """``scene method: why`` for each comparison whose baseline could not be compared, or not
    on every metric."""
    out = []
    for c in report["comparisons"]:
        why = []
        if c.get("baseline_not_comparable"):
            why.append(c["baseline_not_comparable"])
        elif c.get("baseline_missing_metrics"):
            why.append(f"{', '.join(c['baseline_missing_metrics'])} in one of the two only")
        if c.get("baseline_not_compared_metrics"):
            why.append(f"{', '.join(c['baseline_not_compared_metrics'])} not compared (another "
                       "reference sample count or seed, and no noise floor to tell its noise "
                       "from a change)")
        if why:
            out.append(f"{c['scene']} {c['method']}: {'; and '.join(why)}")
    return out


def compare_to_baseline(report: dict, baseline: dict) -> list[dict]:
    """Fill each comparison's ``baseline_delta`` and return the significant regressions. A
    baseline comparison of another scene version, film size or settings is not compared: the
    comparison's ``baseline_not_comparable`` says why."""
    regressions = []
    for c in report["comparisons"]:
        old = find(baseline, c["scene"], c["method"])
        c["baseline_delta"] = None
        if c.get("error"):  # a problem of its own already
            continue
        # Said, not skipped: a comparison the baseline lacks (or failed in) had passed as one
        # with no regression
        why = ("not in the baseline" if old is None else
               "it failed in the baseline" if old.get("error") else comparable(c, old))
        if why is not None:
            c["baseline_not_comparable"] = why
            continue
        deltas = {}
        resampled = _samples(old) != _samples(c)
        for against in LAYERS:
            new_ms, old_ms = metrics_of(c, against) or [], metrics_of(old, against) or []
            if against != "reference" and not (new_ms and old_ms):
                continue  # no such layer (AO), or a baseline from before it was recorded
            old_metrics = {m["name"]: m for m in old_ms}
            missing = sorted(set(old_metrics) ^ {m["name"] for m in new_ms})
            if missing:
                c.setdefault("baseline_missing_metrics", []).extend(
                    _label(name, against) for name in missing)
            for m in new_ms:
                if m["name"] not in old_metrics:
                    continue
                key = _label(m["name"], against)
                delta = _delta(m, old_metrics[m["name"]], resampled)
                if delta is None:
                    # Another draw of the reference moves the metric by its noise, and nothing
                    # here says by how much: a change would be the samples', not the method's
                    # (ao-corner's SSAO SSIM 0.90 -> 0.84 from 16 spp to 8, the method unchanged).
                    c.setdefault("baseline_not_compared_metrics", []).append(key)
                    continue
                deltas[key] = delta
                if delta["regression"]:
                    regressions.append({"scene": c["scene"], "method": c["method"],
                                        "metric": m["name"], "against": against, **delta})
        c["baseline_delta"] = deltas
    return regressions


def _label(name: str, against: str) -> str:
    """A delta's key: the metric's name against the reference, ``name vs visible`` else."""
    return name if against == "reference" else f"{name} vs {against}"


def _floor(m: dict) -> float | None:
    """The metric's noise floor in its error form; None: none to weigh (none measured, or an
    error form that does not scale with a floor value: PSNR, SSIM). A floor of 0 is a floor:
    a reference without variance, the same image at any sample count (furnace's AO)."""
    if m.get("noise_floor") is None or m["name"] in ("psnr", "ssim"):
        return None
    return abs(metrics.error_form(m["name"], float(metrics.MetricResult.from_dict(m).noise_floor)))


def _delta(new: dict, old: dict, resampled: bool) -> dict | None:
    """The rule on one metric (module docstring); None where it cannot weigh it."""
    new_e, old_e = _error(new), _error(old)
    floor_new, floor_old = _floor(new), _floor(old)
    if floor_new is None and resampled:
        return None
    floor_e = floor_new or 0.0
    if resampled and floor_old is not None:  # two draws, each with its own noise
        floor_e = math.hypot(floor_e, floor_old)
    limit = max(REL_TOLERANCE * abs(old_e), FLOOR_MARGIN * floor_e, ABS_MARGIN)
    # old/new/delta/limit in the error form (the rule's); the values as the metric gives them
    # beside, for people (SSIM's error form is 1 - SSIM)
    return {"old": old_e, "new": new_e, "delta": new_e - old_e, "limit": limit,
            "regression": (new_e - old_e) > limit, "old_value": old["value"],
            "new_value": new["value"]}
