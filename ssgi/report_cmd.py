"""``ssgi report``: the full quality report."""
from __future__ import annotations

from pathlib import Path

import click

from groundtruth.tasks.cli import cluster_options

from reports.repeats import REPORT_REPEATS

from .common import (Failed, NamedPath, first_of, is_terminal, method_help, parse_res,
                     parse_sets, resolution_option)


@click.command("report")
@click.argument("scene", nargs=-1)
@click.option("--out", type=NamedPath(path_type=Path), default=Path("reports/out"),
              help="Output folder (report.json, index.html, summary.md, images/).")
@click.option("--baseline", type=NamedPath(path_type=Path), default=None,
              help="A previous report.json: show deltas, fail on significant regressions.")
@resolution_option
@click.option("--spp", type=int, default=None, help="Reference samples per pixel.")
@click.option("--scene-set", "scene_sets", multiple=True, metavar="KEY=VALUE",
              help="Override a scene <default> parameter of every SCENE (each must declare "
                   "it; repeatable).")
@click.option("--method", "methods", multiple=True, metavar="METHOD",
              help="Only these methods (repeatable), on the scenes they apply to: "
                   + method_help())
@click.option("--repeats", type=click.IntRange(1, 100), default=REPORT_REPEATS, show_default=True,
              help="Timed renders per comparison, after a warm-up where one is due; the "
                   "report's timings vary more between runs than within one, so more repeats "
                   "buy little (`ssgi bench` measures timings).")
@cluster_options
def report(scene, out, baseline, res, spp, scene_sets, methods, repeats, scheduler, workers):
    """Every applicable scene x method (all built-in scenes by default); with --method, those
    methods only (a user method runs on every scene whose materials it needs)."""
    from reports.baseline import not_comparable
    from reports.report import build, failed
    from reports.views import problems, unjudged
    from groundtruth.tasks import open_executor
    from groundtruth.tasks.progress import monitor_for_terminal
    from scenes.errors import InputError

    if spp is not None and spp <= 0:
        raise InputError(f"--spp must be positive; got {spp}")
    scene_params = parse_sets(scene_sets, "--scene-set")
    progress = None
    if is_terminal() and scheduler is None and workers is None:
        def progress(i, n, what):
            click.echo(f"\r[{i}/{n}] {what:<40}", err=True, nl=(i == n))
    with open_executor(scheduler, workers) as executor:
        monitor = monitor_for_terminal(lambda job: f"{job[0].name} {job[1]}")
        rep = build(list(scene), out, baseline=baseline, resolution=parse_res(res), spp=spp,
                    progress=progress, executor=executor, monitor=monitor,
                    methods=list(methods) or None, repeats=repeats,
                    scene_params=scene_params or None)
    n_bad = len(problems(rep))
    click.echo(f"report: {len(rep['comparisons'])} comparisons, {n_bad} problems -> "
               f"{(out / 'index.html').resolve()}")
    skipped = not_comparable(rep)
    if skipped:
        more = "; ..." if len(skipped) > 3 else ""
        click.echo(f"report: {len(skipped)} comparisons not compared with the baseline, or not "
                   f"on every metric: {'; '.join(skipped[:3])}{more}")
    absent = (rep.get("baseline") or {}).get("not_in_run") or []
    if absent:
        click.echo(f"report: the baseline holds {len(absent)} comparisons this run did not make: "
                   + first_of(absent))
    dark = [f"{c['scene']} {c['method']}" for c in unjudged(rep)]
    if dark:
        click.echo(f"report: {len(dark)} comparisons not judged (no light to compare): "
                   + first_of(dark))
    if failed(rep):
        raise Failed(f"{n_bad} problem(s) (regressions, failed comparisons, or a baseline that "
                     f"compared nothing); see {out / 'summary.md'}")
