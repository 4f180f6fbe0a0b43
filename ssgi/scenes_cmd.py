"""``ssgi scenes``: the built-in scene library, or what the translator makes of given scenes."""
from __future__ import annotations

import io
import sys

import click

from .common import emit_json, parse_res, parse_sets, resolution_option


def _summary(loaded) -> dict:
    d = loaded.data
    lo, hi = d.bbox()
    return {"name": loaded.name, "path": str(loaded.source.path),
            "content_hash": loaded.content_hash, "resolution": list(loaded.resolution),
            "parameters": loaded.parameters, "triangles": d.triangle_count,
            "meshes": [{"name": m.name, "plugin": m.source_plugin, "triangles": m.triangle_count,
                        "material": d.materials[m.material].name} for m in d.meshes],
            "materials": [{"name": m.name, "kind": m.kind, "two_sided": m.two_sided,
                           "normal_map": m.normal_map is not None} for m in d.materials],
            "emitters": [e.kind for e in d.emitters],
            "camera": {"x_fov": d.camera.x_fov, "near": d.camera.near, "far": d.camera.far},
            "bbox": [lo.tolist(), hi.tolist()]}


def _camera(loaded) -> dict:
    from scenes.camera_export import describe

    return {"scene": loaded.name, "path": str(loaded.source.path),
            "content_hash": loaded.content_hash, "parameters": loaded.parameters,
            **describe(loaded.data.camera)}


@click.command("scenes")
@click.argument("scene", nargs=-1)
@click.option("--set", "--scene-set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a scene <default> parameter (with SCENE arguments).")
@resolution_option
@click.option("--camera", "camera", is_flag=True,
              help="With exactly one SCENE: print as JSON the film size, camera and its "
                   "view/projection matrices in OpenGL and Direct3D conventions, to render the "
                   "same view in another engine (zero or several SCENEs is an error).")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
def scenes(scene: tuple[str, ...], sets: tuple[str, ...], res: str | None, camera: bool,
           as_json: bool) -> None:
    """List the built-in scenes; with SCENE arguments (names or XML paths), load each with
    Mitsuba and show what the renderer will draw.

    \b
    ssgi scenes cornell --camera [--res WxH] [--set K=V]
    prints one JSON object for one scene: what your own engine needs to render the image
    you then hand to `ssgi compare`.
    """
    import scenes as lib
    from scenes.errors import InputError

    if camera and len(scene) != 1:
        raise InputError(f"--camera describes exactly one SCENE; got {len(scene)}"
                         + (f" ({', '.join(scene)})" if scene else ""))
    if res is not None and not scene:
        raise InputError("--res applies to SCENE arguments; got none")
    if sets and not scene:
        raise InputError(f"--set applies to SCENE arguments; got none (--set {sets[0]})")
    if scene:
        params = parse_sets(sets)
        resolution = parse_res(res)
        loaded = [lib.load(s, resolution=resolution, parameters=params) for s in scene]
        if camera:
            emit_json(_camera(loaded[0]))
            return
        summaries = [_summary(one) for one in loaded]
        if as_json:
            emit_json({"scenes": summaries})
            return
        for s in summaries:
            click.echo(f"{s['name']}: {s['triangles']} triangles, {len(s['meshes'])} meshes, "
                       f"materials {', '.join(m['kind'] for m in s['materials'])}, "
                       f"emitters {', '.join(s['emitters']) or 'none'}, "
                       f"{s['resolution'][0]}x{s['resolution'][1]}, hash {s['content_hash'][:12]}")
        return
    if as_json:
        emit_json({"scenes": [s.to_dict() for s in lib.SCENES]})
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(box=None, pad_edge=False)
    for col in ("scene", "resolution", "methods", "series", "shows"):
        table.add_column(col)
    for s in lib.SCENES:
        series = ", ".join(f"{k}={'/'.join(f'{v:g}' for v in vals)}" for k, vals in s.series.items())
        table.add_row(s.name, f"{s.resolution[0]}x{s.resolution[1]}", " ".join(s.methods),
                      series or "-", s.description)
    # Rendered to text first: rich's own console answers a closed stdout with exit 1 (its
    # on_broken_pipe), where every other output of ssgi exits 141 (ssgi.common.EXIT_PIPE).
    buffer = io.StringIO()
    tty = getattr(sys.stdout, "isatty", lambda: False)()  # None when the shell closed it
    Console(file=buffer, width=160, force_terminal=True if tty else None).print(table)
    click.echo(buffer.getvalue(), nl=False)
