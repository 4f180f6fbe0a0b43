"""``ssgi render``: one rasterizer render to a multi-layer EXR and a PNG preview."""
from __future__ import annotations

import json
from pathlib import Path

import click

from .common import (NamedPath, check_outputs, emit_json, method_help, parse_res, parse_sets,
                     resolution_option, scene_inputs)


@click.command("render")
@click.argument("scene")
@click.option("--method", default="all", show_default=True, help=method_help(" | all"))
@resolution_option
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="A method setting (see the renderer's SETTINGS), e.g. radius=0.5.")
@click.option("--scene-set", "scene_sets", multiple=True, metavar="KEY=VALUE",
              help="A scene <default> parameter, e.g. d=1.0.")
@click.option("--out", "out_dir", default=".", show_default=True,
              type=NamedPath(file_okay=False, path_type=Path), help="Output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print timings and files as JSON.")
def render(scene, method, res, sets, scene_sets, out_dir, as_json) -> None:
    """Render SCENE (a built-in name or a Mitsuba XML path) with the rasterizer."""
    import scenes
    from renderer import registry
    from renderer.output import write_exr, write_png
    from renderer.pipeline import render as do_render
    from reports.report import check_output_dir

    check_output_dir(out_dir)  # an unwritable --out is bad input, found before any work
    method = registry.resolve_name(method)
    resolution = parse_res(res)
    overrides = parse_sets(sets)
    loaded = scenes.load(scene, resolution=resolution, parameters=parse_sets(scene_sets,
                                                                            "--scene-set"))
    stem = f"{loaded.name}.{method}"
    check_outputs(out_dir, [f"{stem}.exr", f"{stem}.png"], scene_inputs(scene), "--out")
    result = do_render(loaded.data, method, overrides)
    out_dir.mkdir(parents=True, exist_ok=True)
    # What `ssgi compare --image` checks the file against (reports/external.py): an image of
    # another scene, method or radius had been scored as given.
    like = None if method == registry.ALL else registry.get(method).like
    exr = write_exr(out_dir / f"{stem}.exr", result.outputs,
                    {"scene": loaded.name, "method": method, "scene_hash": loaded.content_hash,
                     "passes": " ".join(result.passes),
                     "settings": json.dumps(result.settings, sort_keys=True),
                     **({} if like is None else {"like": like})})
    # The method's own output, the one `ssgi compare` judges: the composite of an AO method
    # on a scene without ambient light is its direct light, so SSAO's and a user AO's previews
    # had been the same picture. `all` previews the composite of every method.
    shown = "composite" if method == registry.ALL else registry.get(method).output
    png = write_png(out_dir / f"{stem}.png", result.outputs[shown])
    if as_json:
        emit_json({"scene": loaded.name, "method": method, "exr": str(exr), "png": str(png),
                   "passes": result.passes, "timings": result.timings,
                   "settings": result.settings, "gl_info": result.gl_info,
                   **result.extras})
        return
    click.echo(f"{exr}\n{png}")
    env = result.extras.get("environment")
    if env:
        click.echo(f"  environment: {env['lights']} shadowed regions hold all of its energy; "
                   f"their cosine is off by up to {env['cosine_error']:.1%} of the peak "
                   "irradiance where a surface is partly shadowed")
    for name, t in result.timings.items():
        gpu = f"  gpu {t['gpu_ms']:.2f} ms" if t["gpu_ms"] is not None else ""
        click.echo(f"  {name:10s} {t['wall_ms']:8.2f} ms{gpu}")
