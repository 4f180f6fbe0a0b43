"""``ssgi scenes``: the built-in scene library, or what the translator makes of given scenes."""
from __future__ import annotations

import click

from .common import emit_json, parse_sets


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


@click.command("scenes")
@click.argument("scene", nargs=-1)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a scene <default> parameter (with SCENE arguments).")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
def scenes(scene: tuple[str, ...], sets: tuple[str, ...], as_json: bool) -> None:
    """List the built-in scenes; with SCENE arguments (names or XML paths), load each with
    Mitsuba and show what the renderer will draw."""
    import scenes as lib

    if scene:
        params = parse_sets(sets)
        summaries = [_summary(lib.load(s, parameters=params)) for s in scene]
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
    Console(width=160).print(table)
