"""``ssgi bench``: per-pass times, SSR fetch counts, SSDO/SSAO cost, Mitsuba throughput and the
equal-error ratios, with the machine they were measured on."""
from __future__ import annotations

import json
from pathlib import Path

import click

from .common import emit_json


def _f(v, fmt="{:.3g}") -> str:
    return "-" if v is None else fmt.format(v)


def _table(r: dict) -> str:
    m = r["machine"]
    lines = [f"machine: {m['cpu']} ({m['cores']} cores), GL {m.get('gl_renderer')}, "
             f"Mitsuba {m.get('mitsuba_variant')}"]
    for size, methods in r["pass_times"].items():
        lines.append(f"per-pass median ms at {size}x{size}:")
        for method, row in methods.items():
            passes = ", ".join(f"{k} {v['wall_ms']:.2f}" for k, v in row["passes"].items())
            rays = ("" if row.get("fetches_per_ray") is None else
                    f"; {row['fetches_per_ray']:.1f} fetches per ray over {row['rays']} rays")
            lines.append(f"  {method:<11} {row['scene']:<13} total {row['total_ms']:8.2f}  "
                         f"({passes}{rays})")
    f = r["ssr_fetches"]
    for size, row in f["per_size"].items():
        lines.append(f"SSR fetches/ray at {size}: march {row['linear']:.1f}, walk {row['hiz']:.1f} "
                     f"(walk/march {row['hiz'] / row['linear']:.3f}, agree {row['agree']:.4f})")
    lines.append(f"SSR growth {r['sizes'][0]}->{r['sizes'][-1]}: march x{f['march_growth']:.2f}, "
                 f"walk x{f['walk_growth']:.3f}")
    w = r["ssr_wall"]
    lines.append(f"SSR wall at {w['size']}: walk {_f(w['walk_ms'])} ms, stride-1 march "
                 f"{_f(w['march_stride1_ms'])} ms, walk faster x{_f(w['speedup'])}")
    lines.append(f"SSDO / SSAO time at {r['ssdo_over_ssao']['settings']}: {_f(r['ssdo_over_ssao']['ratio'])}")
    for v, t in r["mitsuba_throughput"].items():
        lines.append(f"Mitsuba {v}: {_f(t.get('samples_per_second'), '{:.4g}')} samples/s")
    lines.append(f"llvm / scalar: x{_f(r['llvm_over_scalar'])}")
    for e in r["equal_error"]:
        lines.append(f"equal error {e['method']:<10} {e['scene']:<13} RMSE {e['rmse']:.4g}: method "
                     f"{e['method_seconds'] * 1e3:.2f} ms, Mitsuba {_f(e['mitsuba_seconds'])} s, "
                     f"x{_f(e['speedup'])}")
    lines.append(f"bench took {r['seconds']:.0f} s")
    return "\n".join(lines)


@click.command("bench")
@click.option("--quick", is_flag=True, help="Small sizes (a smoke run of every measurement).")
@click.option("--repeats", type=click.IntRange(1, 100), default=5)
@click.option("--out", type=click.Path(path_type=Path), default=Path("reports/out/bench.json"),
              help="Where the JSON goes.")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON instead of the table.")
def bench(quick, repeats, out, as_json):
    """Run every benchmark once; print a short table and write the JSON."""
    from reports import bench as b
    from reports import schema
    from reports.report import check_output_dir

    check_output_dir(out.parent)
    result = b.run(quick=quick, repeats=repeats)
    schema.write_text(out, json.dumps(result, indent=2, allow_nan=False) + "\n")
    if as_json:
        emit_json(result)
    else:
        click.echo(_table(result))
        click.echo(f"-> {out}")
