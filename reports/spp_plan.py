"""``python -m reports.spp_plan``: the library's sample plan (:mod:`groundtruth.spp_plan`)
proposed from a measured report and the shipped bounds.

A pixel-centre reference of a built-in scene may take 2, 4 or 8 times fewer samples than its
component's default (its noise then grows as :func:`groundtruth.spp_plan.noise_scale`
overstates it: by 2, 4 or 8 with the library's multijitter sampler, and each metric's floor by
that to the power :data:`metrics.FLOOR_NOISE_POWER` gives it, relMSE's as the square; never
fewer than :data:`groundtruth.spp_plan.MIN_SPP_PER_PASS` per pass) when the gate cannot tell,
which this module checks on every comparison that reads the reference:

- every gated bound keeps its margin: ``FLOOR_MARGIN`` grown floors stay within the bound's
  ``REL_MARGIN`` term (of the measured value less one grown floor, the value a noisier
  reference may give), so no bound becomes one set by noise;
- every judgement of a broken output stays: for each metric with a noise floor and each null
  (:mod:`reports.nulls`), whether the two are :func:`reports.thresholds.separable` is the same
  with the grown floor, also with the method's and the null's values each moved by one grown
  floor either way, as in the measured report. From a report at the defaults, the gate's
  caught and blind outputs are then those of the full-sample references; from one made with
  the plan, those of the plan's counts, each of which was so checked when it was proposed.

The fewest samples that pass both are proposed. A report made with the plan measures its
references at the planned counts; a proposal from it scales the noise from the measured
count to each proposed one by ``noise_scale`` (growing it as a cut may at most, shrinking it
as more samples at least do), so it may keep a count, halve it again (within ``MAX_HALVINGS``
of the default) or give it back. Both counts are the ones rendered
(:func:`groundtruth.render.rendered_spp`: multijitter renders 35 for 32 per pass); the plan
file holds the count asked for.
"""
from __future__ import annotations

import argparse
import sys
from functools import lru_cache
from pathlib import Path

import metrics
from scenes.registry import LIBRARY_SAMPLER

from .propose import REL_MARGIN
from . import schema
from .schema import ReportError
from .thresholds import (ABS_MARGIN, AGAINST, FLOOR_MARGIN, is_builtin, judged_record, load,
                         metrics_of, separable)

DEFAULT_REPORT = Path("reports/out/report.json")
DEFAULT_THRESHOLDS = Path(__file__).with_name("thresholds.toml")


def _reference_of(rec: dict) -> tuple[str, str] | None:
    from groundtruth.spp_plan import PLAN_FOOTPRINT

    ref = rec.get("reference") or {}
    if ref.get("footprint") != PLAN_FOOTPRINT or rec.get("error"):
        return None
    return rec["scene"], ref["component"]


def margin_room(value: float, floor: float) -> float:
    """The bound's margin that is not the floors' (:mod:`reports.propose`): its relative term,
    of the value less one floor (what a noisier reference may measure), or the absolute one."""
    return max(REL_MARGIN * (abs(value) - floor), ABS_MARGIN)


def margin_share(value: float, floor: float) -> float:
    """How much of that margin ``FLOOR_MARGIN`` floors take (<= 1: the margin holds)."""
    return FLOOR_MARGIN * floor / margin_room(value, floor)


def grown_floor(metric: str, floor: float, noise: float) -> float:
    """A noise floor once the reference's noise is ``noise`` times what it was measured at."""
    return floor * noise ** metrics.FLOOR_NOISE_POWER.get(metric, 1)


def judgements_kept(rec: dict, noise: float) -> bool:
    """Whether every (metric, broken output) pair of the record is judged separable or not as
    now with the reference's noise ``noise`` times as large (each floor grown by
    :func:`grown_floor`), also with the method's value and the broken output's each moved by
    one grown floor either way (both are measured against the noisier reference)."""
    for against in AGAINST:
        for m in metrics_of(rec, against):
            floor = m.get("noise_floor")
            if floor is None:
                continue
            floor = abs(floor)
            mine = metrics.error_form(m["name"], m["value"])
            for null in (rec.get("nulls") or {}).values():
                v = (null.get(against) or {}).get(m["name"])
                if v is None or null.get("equals_output"):
                    continue
                theirs = metrics.error_form(m["name"], v)
                now = separable(mine, theirs, floor)
                grown = grown_floor(m["name"], floor, noise)
                if any(separable(mine + a * grown, theirs + b * grown, grown) != now
                       for a in (-1, 0, 1) for b in (-1, 0, 1)):
                    return False
    return True


def references(report: dict, thresholds: Path) -> tuple[dict, dict, dict]:
    """Per pixel-centre reference (scene, component) of the library's scenes at their default
    parameters and library film, rendered at the count a default report chooses (the plan's
    or the default, not ``--spp``): the records that read it, the spp they were measured at,
    and its gated bounds as (label, metric, measured value, noise floor)."""
    from groundtruth.spp_plan import FROM_GIVEN
    from scenes.registry import get as library_scene

    records: dict[tuple[str, str], list[dict]] = {}
    spp: dict[tuple[str, str], int] = {}
    keys: dict[tuple[str, str], str] = {}
    for rec in report["comparisons"]:
        key = _reference_of(rec)
        if key is None or not is_builtin(rec):  # is_builtin: no scene parameters set
            continue  # the plan is for the library's scenes at their defaults only
        ref = rec["reference"]
        if "spp_from" not in ref:
            raise ReportError(f"{rec['scene']} {rec['method']}: the report was made before the "
                              "sample plan (no reference.spp_from); re-run ssgi report")
        if ref["spp_from"] == FROM_GIVEN \
                or list(rec["resolution"]) != list(library_scene(rec["scene"]).resolution):
            continue  # measured at another count or film than a default report renders
        if keys.setdefault(key, ref["key"]) != ref["key"]:
            raise ReportError(f"{key[0]} {key[1]}: the report's comparisons read two different "
                              f"centre references ({keys[key][:12]}, {ref['key'][:12]})")
        records.setdefault(key, []).append(rec)
        spp[key] = int(ref["spp"])
    bounds: dict[tuple[str, str], list[tuple[str, str, float, float]]] = {}
    for b in load(thresholds, report):
        rec = judged_record(b, report)
        key = None if rec is None else _reference_of(rec)
        if key not in records:
            continue
        m = next((x for x in metrics_of(rec, b.against) if x["name"] == b.metric), None)
        if m is not None:
            vs = "" if b.against == "reference" else f" vs {b.against}"
            bounds.setdefault(key, []).append((f"{b.method} {b.metric}{vs}", b.metric,
                                               m["value"], abs(m.get("noise_floor") or 0.0)))
    return records, spp, bounds


@lru_cache(maxsize=None)
def _library_scene(name: str):
    import scenes

    loaded = scenes.load(name)
    loaded.release_mitsuba()  # only its sampler is asked, and that is kept
    return loaded


def _rendered(scene: str, spp: int) -> int:
    """What a default report renders for ``spp`` asked on a library scene (its sampler's
    rounding, :func:`groundtruth.render.rendered_spp`)."""
    from groundtruth.render import rendered_spp

    return rendered_spp(_library_scene(scene), spp)


def propose(report: dict, thresholds: Path, source: str) -> str:
    """The plan file (TOML text) for the references the report's comparisons read."""
    import tomli_w

    from groundtruth import spp_plan
    from groundtruth.samples import DEFAULT_SPP

    records, spp, bounds = references(report, thresholds)
    entries = []
    for key in sorted(records):
        scene, component = key
        base = DEFAULT_SPP[component]
        now = spp[key]
        best = None
        for target in sorted(spp_plan.allowed_spp(component)):  # fewest first
            noise = spp_plan.noise_scale(LIBRARY_SAMPLER, now, _rendered(scene, target))
            grown = [(label, v, grown_floor(metric, f, noise))
                     for label, metric, v, f in bounds.get(key, [])]
            worst = max(((margin_share(v, f), label) for label, v, f in grown),
                        default=(0.0, None))
            if worst[0] <= 1.0 and all(judgements_kept(r, noise) for r in records[key]):
                best = (target, worst, {label: (v, f) for label, v, f in grown})
                break
        if best is None or best[0] >= base:
            continue
        target, (share, name), grown = best
        n_bounds = len(bounds.get(key, []))
        nearest = ""
        if name:
            v, f = grown[name]
            which = (f"{REL_MARGIN:.0%}" if margin_room(v, f) > ABS_MARGIN
                     else f"absolute {ABS_MARGIN:g}")
            nearest = (f"; the nearest its margin: {name}, {FLOOR_MARGIN:g} floors {share:.2f} "
                       f"of its {which} at {_rendered(scene, target)} spp")
        why = (f"{n_bounds} gated bound{'s' if n_bounds != 1 else ''}" + nearest
               + f"; every broken output judged as at {now} spp, on "
               f"{len(records[key])} comparison{'s' if len(records[key]) != 1 else ''} "
               f"({source})")
        entries.append({"scene": scene, "component": component, "spp": target, "reason": why})
    header = (
        "# The library's sample plan: pixel-centre references that take fewer samples than their\n"
        "# component's default (groundtruth/samples.py DEFAULT_SPP) because the gate cannot tell.\n"
        "# Proposed by `python -m reports.spp_plan` from a measured `make report` and the shipped\n"
        "# bounds, then reviewed. At the planned count every gated bound on the reference keeps\n"
        f"# {FLOOR_MARGIN:g} noise floors within its {REL_MARGIN:.0%} (or {ABS_MARGIN:g}) margin, and every\n"
        "# broken output is judged (separable or not) as with the default's samples, also with\n"
        "# the values moved by one floor. groundtruth/spp_plan.py applies it;\n"
        "# tests/reports/test_spp_plan_gate.py holds the shipped plan to this on the gate's report.\n")
    return header + tomli_w.dumps({"version": spp_plan.PLAN_VERSION, "reference": entries})


def main(argv: list[str] | None = None) -> int:
    from scenes import atomic

    ap = argparse.ArgumentParser(prog="python -m reports.spp_plan", description=__doc__.split("\n\n")[0])
    ap.add_argument("--report", type=Path, default=DEFAULT_REPORT)
    ap.add_argument("--thresholds", type=Path, default=DEFAULT_THRESHOLDS)
    ap.add_argument("--out", type=Path, default=None, help="write the plan here (default: stdout)")
    args = ap.parse_args(argv)
    try:
        report = schema.load(args.report)
        text = propose(report, args.thresholds,
                       f"the report of {report['generated'].get('timestamp', 'no date')}")
        if args.out is None:
            sys.stdout.write(text)
        else:
            atomic.write_text(args.out, text)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # atomic.WriteError among them: it names the file and why
        print(f"error: {exc}", file=sys.stderr)
        return 3 if exc.errno in atomic.RESOURCE_ERRNOS else 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
