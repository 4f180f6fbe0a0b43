"""``ssgi sweep SCENE --method M --param NAME=V1,V2,...``: settings against time and error."""
from __future__ import annotations

from pathlib import Path

import click

from groundtruth.tasks.cli import cluster_options
from scenes.errors import InputError

from .common import (NamedPath, check_output_file, emit_json, is_terminal, method_help,
                     parse_res, parse_sets, resolution_option, scene_inputs)


def _table(result: dict) -> str:
    names = list(result["grid"])
    head = "  ".join(f"{n:>10}" for n in names)
    lines = [f"{result['scene']} · {result['method']} at {result['resolution'][0]}x{result['resolution'][1]}",
             f"  {head}  {'ms':>9}  {'RMSE*':>10}  {'relMSE':>9}  {'algorithm':>10}  {'(floor)':>9}  "
             f"{'Mitsuba s':>10}  {'speed-up':>9}  pareto"]
    for p in result["points"]:
        vals = "  ".join(f"{p['setting'][n]:>10}" for n in names)
        tm = p.get("mitsuba_seconds")
        sp = p.get("speedup")
        af = p.get("algorithm_floor")
        lines.append(f"  {vals}  {p['seconds'] * 1e3:9.2f}  {p['rmse']:10.4g}  {p['relmse']:9.4g}  "
                     f"{p['algorithm_rmse']:10.4g}  {'-' if af is None else f'{af:9.3g}':>9}  "
                     f"{'-' if tm is None else f'{tm:10.3g}':>10}  {'-' if sp is None else f'{sp:9.3g}':>9}  "
                     f"{'*' if p['pareto'] else ''}"
                     + (f"  (the same image as {_setting(p['same_output_as'])})"
                        if "same_output_as" in p else ""))
    if result.get("identical_outputs"):
        lines.append(f"  every point rendered the same image: the values swept do not change "
                     f"{result['method']}'s output on this scene, so no setting is best")
    else:
        lines.append(f"  error floor (best setting): RMSE* {result['error_floor']:.4g} at "
                     f"{_setting(result['error_floor_setting'])}")
    lines.append("  RMSE*: against the truth, the reference's own noise removed in quadrature "
                 "(ssgi compare's RMSE is rmse_raw in the JSON)")
    lines.append("  algorithm: the RMSE against the layer the method can reach (the reference, "
                 "for a method without one), beside that layer's noise floor")
    return "\n".join(lines)


def _setting(setting: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in setting.items())


@click.command("sweep")
@click.argument("scene")
@click.option("--method", required=True, help=method_help())
@click.option("--param", "params", multiple=True, metavar="NAME=V1,V2,...",
              help="A method setting (NAME or PASS.NAME) or a scene's <default> (NAME, or "
                   "scene.NAME where NAME is also a setting) and its values; several give a "
                   "grid.")
@click.option("--scene-set", "scene_sets", multiple=True, metavar="KEY=VALUE",
              help="A scene <default> for every point (a glass scene's glass=plastic, README "
                   "\"Materials\"); --param NAME=... sweeps one.")
@resolution_option
@click.option("--spp", type=int, default=None, help="Reference samples per pixel.")
@click.option("--repeats", type=click.IntRange(1, 100), default=5, help="Timed repeats per point.")
@click.option("--no-mitsuba", is_flag=True, help="Skip the equal-error Mitsuba fit.")
@click.option("--out", type=NamedPath(path_type=Path), default=None,
              help="Also write the JSON here.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@cluster_options
def sweep(scene, method, params, scene_sets, res, spp, repeats, no_mitsuba, out, as_json,
          scheduler, workers):
    """For each setting: time (median of repeats) and error against the method's ground truth,
    the Pareto front, and the time Mitsuba needs for the same error."""
    from reports import schema
    from reports.sweep import parse_params, run
    from groundtruth.tasks import open_executor
    from groundtruth.tasks.progress import monitor_for_terminal

    if spp is not None and spp <= 0:  # as compare and report say it, naming the option
        raise InputError(f"--spp must be positive; got {spp}")
    if out is not None:  # before the sweep, not after it; never over the scene it reads
        check_output_file(out, "--out", inputs=scene_inputs(scene))
    grid = parse_params(params)
    base = parse_sets(scene_sets, "--scene-set")
    progress = None
    if is_terminal() and scheduler is None and workers is None:
        def progress(i, n, what):
            click.echo(f"\r[{i + 1}/{n}] {what:<40}", err=True, nl=False)
    with open_executor(scheduler, workers) as executor:
        monitor = monitor_for_terminal(
            lambda job: " ".join(f"{k}={v}" for k, v in job[0].items()))
        result = run(scene, method, grid, resolution=parse_res(res), spp=spp, repeats=repeats,
                     with_mitsuba=not no_mitsuba, progress=progress, executor=executor,
                     monitor=monitor, scene_params=base or None)
    if progress:
        click.echo("", err=True)
    if out is not None:
        schema.write_text(out, __import__("json").dumps(result, indent=2, allow_nan=False) + "\n")
    if as_json:
        emit_json(result)
    else:
        click.echo(_table(result))
