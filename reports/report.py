"""``ssgi report``: every applicable scene x method, as JSON, HTML and Markdown."""
from __future__ import annotations

import datetime as _dt
import shlex
import time
from collections import Counter
from pathlib import Path

from metrics import MetricInputError
from scenes.errors import InputError, is_interrupt

from . import baseline as baseline_mod
from . import evaluation, images, renders, schema, staging, views
from .compare import check_non_negative, evaluate, save_images, stage
from .budget import footprint_spp
from .machine import describe
from .phases import collect, phase
from .repeats import KNOB_REPEATS, REPORT_REPEATS
from .compare import applicable

# HDR-FLIP runs 13 exposures (seconds at 256x256); its Monte Carlo noise floor would need several
# more runs per comparison, so the report shows FLIP without a floor (`ssgi compare` has it).
REPORT_FLIP_FLOOR_DRAWS = 0


def knob_renders(loaded, method: str, st, repeats: int) -> list[tuple]:
    """The renders of :func:`quality_points`, on the staged comparison's renderer: per value
    of the method's cost knob, ``(value, image, seconds)``, with ``image`` None for the value
    the comparison itself rendered at (its settings resolve the same: it would render the same
    image again, and the comparison's own timing is at least as many runs)."""
    from renderer import registry
    from renderer.pipeline import resolve_settings

    from .compare import _plain
    from .sweep import output_seconds

    info = loaded.source.info
    ms = registry.get(method)
    if ms.knob is None or (info is not None and "hard-case" in info.tags):
        return []  # hard cases are there to stay finite and sane, not to be tuned
    rendered = st.source.get("kind") == "render"
    name = ms.knob.name
    out = []
    for v in ms.knob.values:
        if rendered and _plain(resolve_settings(loaded.data, method, {name: v})) == st.used:
            out.append((v, None, None))
            continue
        # the comparison's renderer; a method that renders the same work shares the render
        try:
            res, _ = renders.render(loaded.data, method, {name: v}, repeats=repeats, warmup=1,
                                    lighting=False)
            img = res.outputs[ms.output]
            img = img if img.shape[-1] == 3 else img.repeat(3, axis=-1)
            check_non_negative(method, ms.output, img)  # as the comparison's own output is
        except RuntimeError as exc:
            if is_interrupt(exc):
                raise
            raise RuntimeError(f"{name} = {v}: {' '.join(str(exc).split())}") from exc
        out.append((v, img, output_seconds(method, res.timings)))
    return out


def quality_points(ms, cmp, rendered: list[tuple]) -> list[dict]:
    """(setting, seconds, RMSE) for the method's knob values (:func:`knob_renders`' images);
    the value the comparison rendered at takes its output and timing (``"from":
    "comparison"``)."""
    import metrics

    if not rendered:
        return []
    out = []
    # The values that render one image (ssr-hiz's rays on a mirror, whose one ray is the
    # mirror direction) are one point at several costs: each later one says whose image it is.
    name = ms.knob.name
    own = {name: views.knob_value(cmp.record["settings"], name)}
    first_of: dict[bytes, dict] = ({images.digest(cmp.output): own}
                                   if cmp.record["output_source"].get("kind") == "render" else {})

    def own_error(point: dict, image) -> dict:
        # Against the whole reference a setting can look better by cancelling the light the
        # method cannot reach (gtao-ibl's 1 slice on env-sky); against the layer it can reach,
        # its own error shows (the budget's algorithm term, as RMSE).
        if cmp.screen is not None:
            point["algorithm_rmse"] = metrics.rmse(cmp.screen, image)
        return point

    def same(point: dict, image) -> dict:
        key = images.digest(image)
        if key in first_of:
            point["same_output_as"] = first_of[key]
        else:
            first_of[key] = point["setting"]
        return point

    for v, img, seconds in rendered:
        if img is None:
            out.append(own_error({"setting": {name: v}, "from": "comparison",
                                  "seconds": ms.seconds_of(cmp.record["timing"]["passes"]),
                                  "rmse": metrics.rmse(cmp.reference, cmp.output)}, cmp.output))
            continue
        out.append(own_error(same({"setting": {name: v}, "seconds": seconds,
                                   "rmse": metrics.rmse(cmp.reference, img)}, img), img))
    return out


def update_command(scenes: list[str], out: Path, baseline: Path | None, *,
                   methods: list[str] | None = None, resolution=None,
                   spp: int | None = None, scene_params: dict | None = None) -> str:
    """The command that makes this run's report the baseline: the same scenes, methods,
    resolution, samples and scene parameters, or the new baseline would hold other comparisons than this run's
    (a run of one method would be replaced by every method of its scenes)."""
    target = baseline or Path("reports/baseline.json")
    words = [*scenes]
    for m in methods or []:
        words += ["--method", str(m)]
    if resolution is not None:
        words += ["--res", f"{int(resolution[0])}x{int(resolution[1])}"]
    if spp is not None:
        words += ["--spp", str(int(spp))]
    for key, value in (scene_params or {}).items():
        words += ["--scene-set", f"{key}={value}"]
    words += ["--out", str(out)]
    return (f"ssgi report {' '.join(shlex.quote(w) for w in words)} && "
            f"cp {shlex.quote(str(out / 'report.json'))} {shlex.quote(str(target))}")


def check_output_dir(out: Path) -> None:
    """A folder the command writes into (:func:`scenes.outputs.check_output_dir`)."""
    from scenes.outputs import check_output_dir as check

    check(out)


#: What ``build`` writes into its folder, beside images/.
REPORT_FILES = ("report.json", "index.html", "summary.md")


def _check_outputs(out: Path, loaded: list, inputs: list, methods=None) -> None:
    """Before any work: one name per scene, every file the report writes short enough and no
    directory, none of them one of the inputs (scene files, the files they reference, the
    baseline), and no input (those, a user method's folder) inside ``images/``."""
    from renderer import registry
    from scenes.outputs import LONGEST_IMAGE_KIND, check_outputs, scene_inputs

    names: dict[str, object] = {}
    for ld in loaded:
        if ld.name in names and names[ld.name].source.path != ld.source.path:
            raise InputError(f"two scenes are named {ld.name!r} ({names[ld.name].source.path} "
                             f"and {ld.source.path}); a report names each scene once: rename "
                             "one file")
        if ld.name in names:  # a report holds one comparison per scene and method
            raise InputError(f"scene {ld.name!r} is given twice; a report names each scene once")
        names[ld.name] = ld
        inputs = inputs + scene_inputs(ld.source.path)
    check_outputs(out, REPORT_FILES, inputs, "--out")
    # images/ is replaced whole (reports/staging.py): an input inside it would be deleted
    replaced = (out / "images").resolve()
    folders = [Path(m.spec_path).parent for m in (registry.get(x) for x in methods or [])
               if m.spec_path]
    for given in [*inputs, *folders]:
        path = Path(given).resolve()
        if path == replaced or replaced in path.parents:
            raise InputError(f"--out {out}: {given} is inside {out / 'images'}, which a report "
                             "replaces whole; move it out of the report folder")
    longest = max((len(m) for m in _method_names()), default=0)
    for ld in names.values():
        check_outputs(out / "images", [f"{ld.name}.{'m' * longest}.{LONGEST_IMAGE_KIND}.png"],
                      [], "--out")


def _method_names() -> list[str]:
    from renderer import registry

    return list(registry.names())


def build(scene_specs: list[str], out: Path, *, baseline: Path | None = None, resolution=None,
          spp=None, cache_dir=None, repeats: int = REPORT_REPEATS, progress=None, executor=None,
          monitor=None, footprint: str | None = None, methods: list[str] | None = None,
          threads: int | None = None, scene_params: dict | None = None) -> dict:
    """``executor`` (:mod:`groundtruth.tasks`): serial in-process by default; a distributed one
    renders the missing references on its cluster while this process compares.
    ``threads``: how many evaluate a scene's comparisons after its renders
    (:mod:`reports.evaluation`; default one per core); the report is the same for any number.
    ``footprint``: the references' pixel footprint (default: :data:`reports.compare.FOOTPRINT`).
    ``methods``: only these (names or user method folders), on every scene they apply to.
    ``scene_params``: ``<default>`` values for every scene (each must declare them: a glass
    scene's ``glass=plastic``, README "Materials")."""
    from renderer import registry

    import scenes as lib

    from groundtruth.tasks import SerialExecutor, run_jobs

    from .compare import reference_request

    started = time.perf_counter()
    check_output_dir(out)
    check_output_dir(out / "images")  # `out/images` being a file is found now, not at the end
    # bad baseline: fail before rendering, naming it the baseline (it had read "report X")
    base = schema.load(baseline, what="--baseline") if baseline else None
    specs = scene_specs or lib.registry.names()
    loaded = [lib.load(s, resolution=resolution, parameters=scene_params)  # bad scene: now
              for s in specs]
    _check_outputs(out, loaded, [baseline] if baseline else [], methods)
    if base is not None:
        baseline_mod.check_comparable(base, loaded, baseline)
    images_dir = out / "images"
    scene_info = {}
    if methods:
        chosen = [registry.get(m).name for m in methods]  # a bad name or spec: fail early
        jobs = [(ld, m) for ld in loaded for m in applicable(ld, extra=methods) if m in chosen]
        idle = [m for m in chosen if not any(m == j[1] for j in jobs)]
        if idle:  # a report of nothing would pass for a clean one (exit 0, no problems)
            raise InputError(f"--method {idle[0]} applies to none of the scenes "
                             f"({', '.join(ld.name for ld in loaded)}); `ssgi scenes` lists "
                             "which methods each scene calls for")
    else:
        jobs = [(ld, m) for ld in loaded for m in applicable(ld)]
    for ld in loaded:  # a scene with no comparison too (scenes.one_scene_at_a_time)
        ld.release_mitsuba()
    for ld, _ in jobs:
        info = ld.source.info
        scene_info[ld.name] = {"description": info.description if info else str(ld.source.path),
                               "tags": list(info.tags) if info else [],
                               "path": str(ld.source.path)}

    def needs(job):
        # Both footprints: the comparison's own, and the other one its error budget starts
        # from (reports/budget.py), so a cluster renders both.
        ld, method = job
        if footprint == "area":  # an area comparison; its budget's chain needs the centre too
            return [reference_request(ld, method, spp=spp, cache_dir=cache_dir, footprint=fp)
                    for fp in ("area", "centre")]
        return [reference_request(ld, method, spp=spp, cache_dir=cache_dir, footprint="centre"),
                reference_request(ld, method, spp=footprint_spp(registry.get(method).component, spp),
                                  cache_dir=cache_dir, footprint="area")]

    batch = evaluation.Batch(threads)
    # A scene's evaluations run once all its comparisons are staged: in list order that is its
    # last job, but a distributed run stages each job when its references arrive.
    unstaged = Counter(id(job[0]) for job in jobs)

    def failed_record(ld, method, exc) -> dict:
        if is_interrupt(exc):  # Ctrl-C inside Dr.Jit or Mitsuba: stop, write nothing
            raise KeyboardInterrupt from exc
        # GL errors, non-finite outputs, data no metric can judge: this comparison failed
        # (exit 1); the rest of the report still runs.
        return {"scene": ld.name, "method": method, "error": schema.printable_line(exc),
                "metrics": [], "timing": {"method_ms": 0.0}}

    def one(job):
        # Here the references and every render of the comparison; its evaluation is queued
        # and runs with the rest of its scene's (reports/evaluation.py).
        ld, method = job
        try:
            st = stage(None, method, loaded=ld, spp=spp, cache_dir=cache_dir, repeats=repeats,
                       flip_floor_draws=REPORT_FLIP_FLOOR_DRAWS, footprint=footprint,
                       shared_renders=True)
        except (RuntimeError, MetricInputError) as exc:
            slot = evaluation.Slot().set(failed_record(ld, method, exc))
        else:
            knobs, knob_error = [], None
            with phase("gl"):
                try:
                    knobs = knob_renders(ld, method, st, KNOB_REPEATS)
                except RuntimeError as exc:
                    if is_interrupt(exc):
                        raise KeyboardInterrupt from exc
                    knob_error = f"at its knob's value {schema.printable_line(exc)}"
            slot = batch.add(second_half, ld, method, st, knobs, knob_error)
        unstaged[id(ld)] -= 1
        if not unstaged[id(ld)]:
            batch.run()
        return slot

    def second_half(ld, method, st, knobs, knob_error) -> dict:
        try:
            cmp = evaluate(st)
        except (RuntimeError, MetricInputError) as exc:
            return failed_record(ld, method, exc)
        with phase("images"):
            # into the staging folder (bound below, before any comparison runs)
            cmp.record["images"] = save_images(cmp, stage_dir, f"{ld.name}.{method}")
        if knob_error is not None:
            # NaN at another knob value: this comparison failed (its own numbers kept), the
            # rest of the report still runs
            cmp.record["timing"]["quality_points"] = []
            cmp.record["error"] = knob_error
        else:
            try:
                with phase("metrics"):
                    cmp.record["timing"]["quality_points"] = quality_points(st.ms, cmp, knobs)
            except (RuntimeError, MetricInputError) as exc:
                if is_interrupt(exc):
                    raise KeyboardInterrupt from exc
                cmp.record["timing"]["quality_points"] = []
                cmp.record["error"] = f"its knob's points: {schema.printable_line(exc)}"
        return cmp.record

    def on_start(i, job):
        if progress:
            progress(i, len(jobs), f"{job[0].name} {job[1]}")

    with collect() as tally, staging.staged(images_dir) as stage_dir:
        step = lib.one_scene_at_a_time(one, jobs, lambda job: job[0])
        slots = run_jobs(jobs, step, executor=executor or SerialExecutor(), needs=needs,
                         on_start=on_start, monitor=monitor, step_name="comparisons",
                         waiting=lambda: phase("references"))
        batch.run()  # nothing is left queued once every scene is staged; this is a guard
        comparisons = [slot.value for slot in slots]
        if progress:
            progress(len(jobs), len(jobs), "writing")
        generated = {"timestamp": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                     "machine": describe(), "repeats": int(repeats)}
        report = schema.new_report(comparisons, scenes=scene_info, generated=generated)
        if base is not None:
            made = {(c["scene"], c["method"]) for c in report["comparisons"]}
            report["baseline"] = {"path": str(baseline), "not_in_run": sorted(
                f"{c['scene']} {c['method']}" for c in base["comparisons"]
                if (c.get("scene"), c.get("method")) not in made)}
            report["regressions"] = baseline_mod.compare_to_baseline(report, base)
            # how many comparisons the baseline weighed on some metric: none is a check of
            # nothing (another cache format everywhere), which had passed as "No regressions"
            report["baseline"]["compared"] = sum(
                1 for c in report["comparisons"] if c.get("baseline_delta"))
        cmd = update_command(list(scene_specs), out, baseline, methods=methods,
                             resolution=resolution, spp=spp, scene_params=scene_params)
        for c in report["comparisons"]:
            c.setdefault("images", {})
        with phase("io"):  # all that can fail but the writes, before the old images go
            page = views.html(report, stage_dir, cmd)  # the images inline: any folder of them
            summary = views.markdown(report, cmd)
        with phase("images"):  # every comparison is done: the new images replace the old
            staging.swap_in(stage_dir, images_dir)
        with phase("io"):
            schema.write_text(out / "index.html", page)
            schema.write_text(out / "summary.md", summary)
    # Where the time went (wall seconds; "other": loading scenes, scheduling, the views' setup;
    # the JSON's own write comes after and is not in it). The evaluations' phases are their
    # share of the wall time the report waited for them (reports/phases.py); "evaluation" keeps
    # the threads' own seconds.
    total = time.perf_counter() - started
    generated["phases"] = {**{k: round(v, 3) for k, v in tally.items()},
                           "other": round(total - sum(tally.values()), 3),
                           "total": round(total, 3)}
    par = tally.parallel
    generated["evaluation"] = {"threads": max(par["threads"], 1), "wall": round(par["wall"], 3),
                               "busy_thread_seconds": round(par["busy"], 3),
                               "thread_seconds": {k: round(v, 3) for k, v in
                                                  par["phases"].items() if v}}
    schema.write(out / "report.json", report)  # last: its presence means the rest is there
    return report


def failed(report: dict) -> bool:
    return (bool(report.get("regressions")) or any(c.get("error") for c in report["comparisons"])
            or baseline_mod.compared_nothing(report))
