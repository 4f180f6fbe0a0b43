"""``ssgi scenes``: the built-in scene library."""
from __future__ import annotations

import click

from .common import emit_json


@click.command("scenes")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
def scenes(as_json: bool) -> None:
    """List the built-in scenes, what they show and which methods apply."""
    from scenes import SCENES

    if as_json:
        emit_json({"scenes": [s.to_dict() for s in SCENES]})
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(show_lines=False, box=None, pad_edge=False)
    for col in ("scene", "resolution", "methods", "series", "shows"):
        table.add_column(col)
    for s in SCENES:
        series = ", ".join(f"{k}={'/'.join(f'{v:g}' for v in vals)}" for k, vals in s.series.items())
        table.add_row(s.name, f"{s.resolution[0]}x{s.resolution[1]}", " ".join(s.methods),
                      series or "-", s.description)
    Console(width=160).print(table)
