"""HTML (self-contained) and Markdown views of a report; the report JSON is the data."""
from __future__ import annotations

import base64
from pathlib import Path

import jinja2

import metrics

from . import images, plots
from .sweep import pareto

SUMMARY_METRICS = ("rmse", "relmse", "flip_hdr")
#: The budget terms the summary tables lead with, as shares of the total signed error.
SUMMARY_TERMS = ("footprint", "beyond_radius", "offscreen", "hidden", "sender", "algorithm")
BLAME_MAPS = (("blame_visible", "visible fraction"), ("blame_offscreen", "off-screen fraction"),
              ("blame_hidden", "hidden fraction"), ("blame_far", "beyond radius"))


def fmt(v, missing: str = "–") -> str:
    """A metric value for people: 4 significant digits; JSON's "inf" strings as they are."""
    if v is None:
        return missing
    if isinstance(v, str):
        return v
    return f"{v:.4g}"


def budget_lines(b: dict | None) -> list[str]:
    """The error budget as text rows: each term's mean radiance (signed), its share of the
    total's and the RMSE of its image; the algorithm term beside its noise floor."""
    if not b:
        return []
    from .budget import SUM_TOLERANCE

    total = b["total"]["mean"]
    start = {"area": "box-filtered pixel", "centre": "pixel centre"}[b["against"]]
    closes = ("terms sum to the total" if b["sum_residual"] <= SUM_TOLERANCE else
              f"terms sum to the total only within {b['sum_residual']:.2g} of it")
    rows = [f"  error budget (from the {start} reference; {closes}):",
            f"    {'term':<15}{'mean':>12}{'share':>9}{'RMSE':>11}"]
    for t in b["terms"] + [{"name": "total", **b["total"]}]:
        share = "" if not total else f"{t['mean'] / total:>9.0%}"
        floor = f"  (noise floor {fmt(t['noise_floor'])})" if t.get("noise_floor") is not None else ""
        rows.append(f"    {t['name']:<15}{t['mean']:>+12.4g}{share:>9}{t['rmse']:>11.4g}{floor}")
    return rows


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.1f}%"


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def not_compared(report: dict) -> list[str]:
    """What the baseline could not judge (:func:`reports.baseline.not_comparable`), where one
    was given: "no regressions" alone would cover it too."""
    from .baseline import not_comparable

    return not_comparable(report) if report.get("baseline") else []


def _error_label(metric: str) -> str:
    """What the regression rule compares: "error 1 - ssim", or "error" where the error form
    is the metric itself."""
    from metrics.registry import error_form_words

    words = error_form_words(metric)
    return "error" if words == metric else f"error {words}"


def unjudged(report: dict) -> list[dict]:
    """The comparisons with no light to judge (their numbers are 0) that did not fail."""
    return [c for c in report["comparisons"] if c.get("not_judged") and not c.get("error")]


def not_judged(report: dict) -> list[str]:
    """``scene method: why`` for each of :func:`unjudged`."""
    return [f"{c['scene']} {c['method']}: {c['not_judged']}" for c in unjudged(report)]


#: How a regression names the layer it was measured against (reports.baseline.LAYERS).
LAYER_NAMES = {"visible": "visible part", "screen": "screen-bound layer"}


def problems(report: dict) -> list[dict]:
    out = []
    for r in report.get("regressions", []):
        against = r.get("against") or "reference"  # null (the schema allows it), as in check
        layer = "" if against == "reference" else f" against the {LAYER_NAMES[against]}"
        out.append({"anchor": f"{r['scene']}-{r['method']}",
                    "text": f"regression: {r['scene']} {r['method']} {r['metric']}{layer} "
                            f"{float(r['old_value']):.4g} -> {float(r['new_value']):.4g} "
                            f"({_error_label(r['metric'])} {r['old']:.4g} -> {r['new']:.4g}, "
                            f"limit +{r['limit']:.3g})"})
    for c in report["comparisons"]:
        if c.get("error"):
            out.append({"anchor": f"{c['scene']}-{c['method']}",
                        "text": f"failed: {c['scene']} {c['method']}: {c['error']}"})
    from .baseline import compared_nothing

    if compared_nothing(report):
        out.append({"anchor": "", "text": (
            f"baseline {report['baseline'].get('path')}: no comparison could be weighed against "
            "it, so this report checks nothing against it")})
    return out


def _decorate(c: dict, folder: Path) -> dict:
    d = dict(c)
    d["anchor"] = f"{c['scene']}-{c['method']}"
    d["w"], d["h"] = c["resolution"]
    scale = max(1, 256 // max(d["w"], 1))
    d["w"], d["h"] = d["w"] * scale, d["h"] * scale
    d["img"] = {k: _data_uri(folder / v) for k, v in c.get("images", {}).items()
                if (folder / v).is_file()}
    ms = [metrics.MetricResult.from_dict(m) for m in c["metrics"]]
    d["metric_rows"] = [{"name": m.name, "value_text": fmt(m.value),
                     "floor_text": fmt(m.noise_floor)} for m in ms]
    d["metric_text"] = {m.name: fmt(m.value) for m in ms}
    for name in SUMMARY_METRICS:
        d["metric_text"].setdefault(name, "–")
    vis = c.get("visible")
    d["visible_text"] = fmt(vis["metrics"][0]["value"]) if vis else "–"
    b = c.get("blame") or {}
    d["blame_text"] = {k: _pct(b.get(k)) for k in ("visible", "offscreen", "hidden", "far_share",
                                                   "reach_share")}
    d.update(_budget_view(c.get("budget"), c.get("not_judged")))
    return d


#: A budget's shares are shown when its total signed error is at least this part of the sum
#: of its terms' sizes (below, the terms mostly cancel and each share is mostly noise).
SHARE_MIN_TOTAL = 0.2


#: What a not-judged comparison's budget cells say: its terms are all 0 because reference and
#: method are both black (no light), which a row of zeros would present as a perfect method.
NOT_JUDGED = "not judged"


def _budget_view(b: dict | None, not_judged: str | None = None) -> dict:
    """Summary cells (each term's share of the total signed error), the table rows and the
    waterfall of one comparison's budget; ``not_judged``: the record's reason, if it has one."""
    if not b or not_judged:
        mark = NOT_JUDGED if not_judged else "–"
        return {"budget_cells": {t: mark for t in SUMMARY_TERMS}, "budget_rows": [],
                "budget_svg": "", "algorithm_text": mark}
    total = b["total"]["mean"]
    terms = {t["name"]: t for t in b["terms"]}
    # Where the terms cancel to a small total, a term's share of it is a ratio of two small
    # differences (env-sky's SSAO: footprint -656 %, algorithm +756 % of a total of +2.4e-4):
    # the terms' signed means are shown instead, as for a total of 0.
    shares = abs(total) >= SHARE_MIN_TOTAL * sum(abs(t["mean"]) for t in b["terms"]) > 0
    cells = {name: ("–" if name not in terms else
                    f"{terms[name]['mean'] / total:.0%}" if shares else fmt(terms[name]["mean"]))
             for name in SUMMARY_TERMS}
    alg = terms["algorithm"]
    rows = [{"name": t["name"], "mean": f"{t['mean']:+.4g}", "rmse": fmt(t["rmse"]),
             "share": f"{t['mean'] / total:.0%}" if shares else "–",
             "floor": fmt(t.get("noise_floor"), missing="")} for t in b["terms"]]
    rows.append({"name": "total", "mean": f"{total:+.4g}", "rmse": fmt(b["total"]["rmse"]),
                 "share": "100%" if shares else "–", "floor": ""})
    floor = alg.get("noise_floor")
    return {"budget_cells": cells, "budget_rows": rows,
            "budget_svg": plots.waterfall_svg(b["terms"], total),
            "algorithm_text": fmt(alg["rmse"]) + ("" if floor is None else f" ({fmt(floor)})")}


def knob_value(settings: dict | None, name: str):
    """The value a comparison's resolved ``settings`` ({pass: {key: value}}) give its knob."""
    return next((s[name] for s in (settings or {}).values() if name in s), None)


def _one_point_per_image(points: list[dict], image_of: dict) -> None:
    """Of the points that rendered one image (ssr-hiz's rays on a mirror), all but the cheapest
    are marked ``repeat``: they stay on the plot and off the Pareto front."""
    cheapest: dict = {}
    for p in points:
        key = image_of.get(id(p))
        if key is not None and (key not in cheapest or p["seconds"] < cheapest[key]["seconds"]):
            cheapest[key] = p
    for p in points:
        key = image_of.get(id(p))
        p["repeat"] = key is not None and cheapest[key] is not p


def _scene_plots(comparisons: list[dict]) -> list[dict]:
    """One speed-against-error plot per ground-truth layer of the scene: every method that
    approximates it, at its default settings and its cost knob's values, with the Pareto front
    over all of them, beside Mitsuba's curve for that layer."""
    groups: dict[str, list[dict]] = {}
    for c in comparisons:
        groups.setdefault(c["reference"]["layer"], []).append(c)
    plots_ = []
    for layer, cs in groups.items():
        points, curves = [], []
        image_of = {}  # point -> the image it rendered: (method, the setting that drew it)
        for c in cs:
            rmse = next((m["value"] for m in c["metrics"] if m["name"] == "rmse"), None)
            t = c["timing"]
            if t.get("output_seconds") is not None:
                own = {"label": c["method"], "rmse": rmse, "seconds": t["output_seconds"]}
                points.append(own)
                image_of[id(own)] = (c["method"], None)
            for q in t.get("quality_points", []):
                (k, v), = q["setting"].items()
                point = {"label": f"{c['method']} {k}={v}", "seconds": q["seconds"],
                         "rmse": q["rmse"], "series": c["method"]}
                points.append(point)
                drew = q.get("same_output_as") or q["setting"]
                # the comparison's own value (or a value that renders its image) is the
                # method's point above, another value's image that value's point
                image_of[id(point)] = (c["method"], None if q.get("from") == "comparison" or
                                       drew == {k: knob_value(c.get("settings"), k)}
                                       else tuple(drew.items()))
        _one_point_per_image(points, image_of)
        floor = next((m["noise_floor"] for m in cs[0]["metrics"] if m["name"] == "rmse"), None)
        if floor:
            t = cs[0]["timing"]
            curves.append({"label": f"Mitsuba ({layer})", "floor_rmse": float(floor),
                           "spp": t["reference_spp"], "seconds": t["reference_seconds"]})
        usable = [p for p in points if p["rmse"] is not None and p["seconds"] > 0
                  and not p.get("repeat")]
        pareto(usable)
        front = sorted((p for p in usable if p["pareto"]), key=lambda p: p["seconds"])
        methods = sorted({c["method"] for c in cs})
        svg = plots.speed_vs_error_svg(points, curves, f"{layer}: {', '.join(methods)} "
                                       "(log-log; the line is the Pareto front)", front=front)
        plots_.append({"layer": layer, "svg": svg,
                       "front": [f"{p['label']} ({p['seconds'] * 1e3:.3g} ms, RMSE "
                                 f"{p['rmse']:.3g})" for p in front]})
    return plots_


def html(report: dict, folder: Path, update_command: str) -> str:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]))
    comps = [_decorate(c, folder) for c in report["comparisons"] if not c.get("error")]
    by_scene: dict[str, list] = {}
    for c in comps:
        by_scene.setdefault(c["scene"], []).append(c)
    bad = {p["anchor"] for p in problems(report)}
    scenes = []
    for name, cs in by_scene.items():
        info = report["scenes"].get(name, {})
        cs.sort(key=lambda c: c["anchor"] not in bad)  # failures first within a scene
        scenes.append({"name": name, "description": info.get("description", ""),
                       "tags": info.get("tags", []), "comparisons": cs,
                       "plots": _scene_plots(cs), "bad": any(c["anchor"] in bad for c in cs)})
    scenes.sort(key=lambda s: not s["bad"])
    return env.get_template("report.html.j2").render(
        report=report, comparisons=comps, scenes=scenes, problems=problems(report),
        summary_metrics=SUMMARY_METRICS, summary_terms=SUMMARY_TERMS, blame_maps=BLAME_MAPS,
        amplification=f"{images.DIFF_AMPLIFICATION:g}", update_command=update_command,
        not_compared=not_compared(report), not_judged=not_judged(report),
        not_in_run=(report.get("baseline") or {}).get("not_in_run") or [])


def markdown(report: dict, update_command: str) -> str:
    lines = ["# ssgi-validate report", ""]
    probs = problems(report)
    if probs:
        lines += [f"**{len(probs)} problem(s):**", ""] + [f"- {p['text']}" for p in probs] + [""]
    else:
        lines += ["No regressions" + ("" if report.get("baseline") else " (no baseline given)") + ".", ""]
    skipped = not_compared(report)
    if skipped:
        lines += [f"Not compared with the baseline ({len(skipped)}):", ""]
        lines += [f"- {line}" for line in skipped] + [""]
    absent = (report.get("baseline") or {}).get("not_in_run") or []
    if absent:
        lines += [f"In the baseline, not made by this run ({len(absent)}):", ""]
        lines += [f"- {line}" for line in absent] + [""]
    unjudged = not_judged(report)
    if unjudged:
        lines += [f"Not judged ({len(unjudged)}):", ""] + [f"- {line}" for line in unjudged] + [""]
    head = ["scene", "method", *SUMMARY_TERMS, "algorithm RMSE (floor)", *SUMMARY_METRICS, "ms"]
    lines += ["Error budget: each term's share of the total signed error (mean radiance); "
              "the terms sum to the total. Where they cancel to a small total (a percentage "
              "would be a ratio of two small differences), a row gives the terms' signed means "
              "instead, without a % sign.", ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in report["comparisons"]:
        if c.get("error"):
            lines.append(f"| {c['scene']} | {c['method']} | error: {c['error']} |" + " |" * (len(head) - 3))
            continue
        d = _decorate_light(c)
        lines.append("| " + " | ".join([c["scene"], c["method"],
                                        *[d["budget_cells"][t] for t in SUMMARY_TERMS],
                                        d["algorithm_text"],
                                        *[d["metric_text"][m] for m in SUMMARY_METRICS],
                                        f"{c['timing']['method_ms']:.1f}"]) + " |")
    lines += ["", f"Update the baseline: `{update_command}`", ""]
    return "\n".join(lines)


def _decorate_light(c: dict) -> dict:
    ms = {m["name"]: m["value"] for m in c["metrics"]}
    vis = c.get("visible")
    b = c.get("blame") or {}
    budget = _budget_view(c.get("budget"), c.get("not_judged"))
    return {"metric_text": {k: fmt(ms.get(k)) for k in SUMMARY_METRICS},
            "visible_text": fmt(vis["metrics"][0]["value"]) if vis else "–",
            "blame_text": {k: _pct(b.get(k)) for k in ("offscreen", "hidden", "far_share")},
            "budget_cells": budget["budget_cells"], "algorithm_text": budget["algorithm_text"]}
