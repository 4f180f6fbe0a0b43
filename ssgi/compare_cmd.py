"""``ssgi compare SCENE --method M``: one method against its ground truth, as a table."""
from __future__ import annotations

from pathlib import Path

import click

from .common import (LONGEST_IMAGE_KIND, NamedPath, check_outputs, emit_json, method_help,
                     parse_res, parse_sets, resolution_option, scene_inputs)

FOOTPRINT_WORDS = {"centre": "pixel centres", "area": "pixel area"}
#: The images ``save_images`` writes (and the longest of the blame maps' names).
IMAGE_KINDS = ("reference", "method", "difference", "flip", "side_by_side", LONGEST_IMAGE_KIND)


def _spp_origin(ref: dict) -> str:
    """Name the sample plan where it chose the count (the default and --spp need no words)."""
    from groundtruth.spp_plan import FROM_PLAN

    return f" by {FROM_PLAN}" if ref.get("spp_from") == FROM_PLAN else ""


def _table(rec: dict) -> str:
    ref = rec["reference"]
    lines = [f"{rec['scene']} · {rec['method']} ({rec['output']} against {ref['layer']}, "
             f"{ref['spp']} spp{_spp_origin(ref)}, {FOOTPRINT_WORDS[ref['footprint']]}, "
             f"{rec['resolution'][0]}x{rec['resolution'][1]})"]
    from renderer import registry

    if registry.get(rec["method"]).uses_radius and ref.get("radius_from"):
        lines.append(f"  radius r = {ref['method_params']['radius']:.4g} "
                     f"({ref['radius_from']}; --set radius=R to choose)")
    scaled = rec.get("scene_unit_defaults") or {}
    if scaled:
        lines.append("  from the scene's size: " + ", ".join(
            f"{k} = {v:.4g}" for k, v in scaled.items()) + " (--set KEY=VALUE to choose)")
    if rec.get("not_judged"):
        lines.append(f"  not judged: {rec['not_judged']}")
        return "\n".join(lines)
    from reports.views import budget_lines

    lines += budget_lines(rec.get("budget"))
    lines.append(f"  {'metric':<12}{'value':>12}{'noise floor':>14}")
    for m in rec["metrics"]:
        floor = m["noise_floor"]
        lines.append(f"  {m['name']:<12}{_num(m['value']):>12}{_num(floor):>14}")
    if rec.get("visible"):
        for m in rec["visible"]["metrics"]:
            lines.append(f"  {m['name'] + ' vs visible':<24}{_num(m['value']):>12}   ({rec['visible']['layer']})")
    for m in (rec.get("budget") or {}).get("algorithm_metrics", []):
        lines.append(f"  {m['name'] + ' vs screen':<24}{_num(m['value']):>12}{_num(m['noise_floor']):>14}"
                     f"   ({rec['budget']['screen_layer']})")
    b = rec.get("blame")
    if b and b.get("visible") is not None:
        far = "" if b.get("far_share") is None else f"  beyond radius {b['far_share']:.1%}"
        lines.append(f"  blame: visible {b['visible']:.1%}  off-screen {b['offscreen']:.1%}  "
                     f"hidden {b['hidden']:.1%}{far}")
    t = rec["timing"]
    frames = max((p.get("repeats", 1) for p in t["passes"].values()), default=1)
    timed = f"median of {frames} frames" if frames > 1 else "one frame"
    hit = " (cache hit)" if t["reference_cache_hit"] else ""
    lines.append(f"  time: method {t['method_ms']:.2f} ms ({timed}); reference "
                 f"{t['reference_seconds']:.2f} s{hit}")
    return "\n".join(lines)


def _num(v) -> str:
    from reports.views import fmt

    return fmt(v, missing="-")


@click.command("compare")
@click.argument("scene")
@click.option("--method", "method", default=None, help=method_help())
@click.option("--image", type=NamedPath(path_type=Path), default=None,
              help="Compare this EXR, rendered elsewhere, instead of rendering (needs --as).")
@click.option("--as", "as_method", default=None, metavar="METHOD",
              help="With --image: the method whose output the image is, compared exactly as "
                   "that method's own output.")
@resolution_option
@click.option("--spp", type=int, default=None, help="Reference samples per pixel.")
@click.option("--footprint", default=None, metavar="centre|area",
              help="Reference pixel footprint: centre (rays through pixel centres, where the "
                   "rasterizer samples; the default) or area (the box-filtered pixel).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Method setting.")
@click.option("--scene-set", "scene_sets", multiple=True, metavar="KEY=VALUE",
              help="Scene <default> parameter.")
@click.option("--out", "out", type=NamedPath(path_type=Path), default=Path("reports/out/compare"),
              help="Folder for the side-by-side image.")
@click.option("--json", "as_json", is_flag=True, help="Print the comparison record.")
@click.option("--watch", is_flag=True,
              help="Compare again whenever the method's GLSL, a user method's spec or shader, "
                   "or the scene file changes (one timed render, HDR-FLIP without its floor); "
                   "Ctrl-C stops.")
@click.option("--watch-runs", type=click.IntRange(1, 10_000), default=None, metavar="N",
              help="With --watch: stop after N runs, failed ones included (scripts, tests); "
                   "the exit code is the last run's.")
def compare(scene, method, image, as_method, res, spp, footprint, sets, scene_sets, out, as_json,
            watch, watch_runs):
    """Render METHOD on SCENE (or read --image FILE --as METHOD) and compare it with the
    ground-truth component it approximates."""
    from groundtruth import check_footprint
    from reports.compare import compare as run, save_images
    from reports.report import check_output_dir
    from reports.staging import write_together
    from scenes.errors import InputError

    if spp is not None and spp <= 0:
        raise InputError(f"--spp must be positive; got {spp}")
    if (image is None) != (as_method is None):
        raise InputError("--image FILE and --as METHOD go together")
    if image is not None and method is not None:
        raise InputError("--image compares a given image: --method does not apply (name its "
                         "method with --as)")
    if image is not None and sets:
        # The image's r is the engine's: the reference is rendered at it. Nothing else of
        # --set shapes what an image is compared with (the table's hint had said to choose r
        # with --set, which was refused).
        from renderer import registry

        keys = sorted(parse_sets(sets))
        if keys != ["radius"] or not registry.get(as_method).uses_radius:
            takes = ("only radius (the r the image was made with)"
                     if registry.get(as_method).uses_radius else "nothing")
            raise InputError(f"--image compares a given image: of --set, {as_method} takes "
                             f"{takes}; got {', '.join(keys)}")
    if image is None and method is None:
        raise InputError("compare needs --method METHOD (or --image FILE --as METHOD)")
    if watch and (image is not None or as_json):
        raise InputError("--watch re-renders a method: it takes neither --image nor --json")
    if watch_runs is not None and not watch:
        raise InputError("--watch-runs N needs --watch")
    if footprint is not None:
        check_footprint(footprint)
    check_output_dir(out)
    import scenes

    def load():
        return scenes.load(scene, resolution=parse_res(res),
                           parameters=parse_sets(scene_sets, "--scene-set"))

    loaded = load()
    from renderer import registry

    stem = f"{loaded.name}.{registry.get(method if method is not None else as_method).name}"
    check_outputs(out, [f"{stem}.{kind}.png" for kind in IMAGE_KINDS],
                  scene_inputs(scene) + ([image] if image is not None else []), "--out")
    if watch:
        from renderer import glsl
        from renderer.pipeline import resolve_settings

        # --set is judged against the method as it is when the command starts, as without
        # --watch: a NaN radius had printed its line and waited for an edit that no edit could
        # make. (A user method's key declared later, while watching, needs a new command.)
        resolve_settings(loaded.data, method, parse_sets(sets))
        from reports.watch import watch as loop, watched_files

        from scenes.errors import is_interrupt

        from .common import EXIT_BAD_INPUT, EXIT_FAILED, _classify

        state = {"loaded": loaded, "read": set()}

        def once() -> str:
            from renderer.pipeline import forget_renderers

            forget_renderers()  # build the passes from the files as they are now
            # ... and the scene: an edited scene file (or a file it references) is another
            # scene, with its own reference; a broken one is one line, and the loop waits.
            state["loaded"].release_mitsuba()
            state["loaded"] = load()
            # every shader the run reads is watched from now on, in whatever folder it is
            with glsl.recording() as read:
                try:
                    # one timed frame after a warm-up: an edited shader compiles in the warm-up
                    cmp = run(None, method, loaded=state["loaded"], settings=parse_sets(sets),
                              spp=spp, footprint=footprint, repeats=1, warmup=1,
                              flip_floor_draws=0)
                finally:
                    state["read"] |= read
            # the names as they are now: the spec's name may have been edited
            now = f"{state['loaded'].name}.{cmp.record['method']}"
            if now != stem:
                check_outputs(out, [f"{now}.{kind}.png" for kind in IMAGE_KINDS],
                              scene_inputs(scene), "--out")
            cmp.record["images"] = write_together(out, lambda d: save_images(cmp, d, now))
            return _table(cmp.record)

        def judge(exc):  # a run that failed or met bad input: one line, and the loop goes on
            if is_interrupt(exc):  # Ctrl-C inside a library: the loop ends
                return None
            code, line = _classify(exc)
            return (code, line) if code in (EXIT_FAILED, EXIT_BAD_INPUT) and line else None

        def files():
            named = {f.resolve() for f in watched_files(state["loaded"], method)}
            return sorted(named | state["read"])

        code = loop(once, files, click.echo, runs=watch_runs, judge=judge,
                    emit_error=lambda line: click.echo(line, err=True))
        if code:
            raise click.exceptions.Exit(code)  # the last run's line is already out
        return
    named = method if method is not None else as_method  # "" is a (bad) name, not a missing one
    cmp = run(None, named, loaded=loaded, settings=parse_sets(sets), spp=spp,
              footprint=footprint, image=image)
    cmp.record["images"] = write_together(out, lambda d: save_images(cmp, d, stem))
    if as_json:
        emit_json(cmp.record)
    else:
        click.echo(_table(cmp.record))
        click.echo(f"  images: {out / cmp.record['images']['side_by_side']}")
