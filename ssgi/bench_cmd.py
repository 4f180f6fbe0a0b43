"""``ssgi bench``: per-pass times, SSR fetch counts, SSDO/SSAO cost, Mitsuba throughput, the
equal-error ratios and HDR-FLIP's cost, with the machine they were measured on; ``--compare``
weighs every timing against an earlier run's (:mod:`reports.bench_compare`)."""
from __future__ import annotations

import json
from pathlib import Path

import click

from reports import bench as _b
from reports.bench_rule import ALPHA, MIN_CHANGE
from scenes.mitsuba_variant import SUPPORTED_VARIANTS

from .common import NamedPath, emit_json


def _f(v, fmt="{:.3g}") -> str:
    return "-" if v is None else fmt.format(v)


def _film(label) -> str:
    """A bench size label (1024, or "1920x1080" when not square) as width x height."""
    return str(label) if "x" in str(label) else f"{label}x{label}"


def _table(r: dict) -> str:
    m = r["machine"]
    lines = [f"machine: {m['cpu']} ({m['cores']} cores), GL {m.get('gl_renderer')}, "
             f"Mitsuba {m.get('mitsuba_variant')}"]
    for size, methods in r["pass_times"].items():
        film = _film(size)
        gpu = any(v.get("gpu_ms") is not None for row in methods.values()
                  for v in row["passes"].values())
        lines.append(f"per-pass median ms at {film}" + (" (wall; GL timer in brackets)" if gpu
                                                        else "") + ":")
        for method, row in methods.items():
            passes = ", ".join(f"{k} {v['wall_ms']:.2f}" + (f" [{v['gpu_ms']:.2f}]" if gpu and
                                                            v.get("gpu_ms") is not None else "")
                               for k, v in row["passes"].items())
            rays = ("" if row.get("fetches_per_ray") is None else
                    f"; {row['fetches_per_ray']:.1f} fetches per ray over {row['rays']} rays")
            lines.append(f"  {method:<13} {row['scene']:<13} total {row['total_ms']:8.2f}  "
                         f"({passes}{rays})")
    f = r["ssr_fetches"]
    for size, row in f["per_size"].items():
        lines.append(f"SSR fetches/ray at {size}: march {row['linear']:.1f}, walk {row['hiz']:.1f} "
                     f"(walk/march {row['hiz'] / row['linear']:.3f}, agree {row['agree']:.4f})")
    grown = f.get("sizes") or r["sizes"]  # earlier benches measured the fetches at "sizes"
    lines.append(f"SSR growth {grown[0]}->{grown[-1]}: march x{f['march_growth']:.2f}, "
                 f"walk x{f['walk_growth']:.3f}")
    q = f.get("quads")
    if q:
        lines.append("SSR walk over children bounds (pyramid quads), fetches/ray: " + ", ".join(
            f"{size} {row['hiz']:.1f}" for size, row in q["per_size"].items())
            + f"; growth x{q['walk_growth']:.3f}")
    w = r["ssr_wall"]
    lines.append(f"SSR wall at {_film(w['size'])}: walk {_f(w['walk_ms'])} ms, stride-1 march "
                 f"{_f(w['march_stride1_ms'])} ms, walk faster x{_f(w['speedup'])}; "
                 f"walk over children bounds {_f(w.get('walk_quads_ms'))} ms")
    a = r["ssdo_over_ssao"]
    lines.append(f"SSDO / SSAO pass time at {a['settings']}, {_film(a['size'])}, "
                 f"{a['rounds']} paired rounds: {_f(a['ratio'])} (rounds {_f(a['ratios']['min'])} to "
                 f"{_f(a['ratios']['max'])}); fastest over fastest {_f(a['minima'])}")
    for v, t in r["mitsuba_throughput"].items():
        why = "" if not t.get("error") else f" ({' '.join(t['error'])})"
        lines.append(f"Mitsuba {v}: {_f(t.get('samples_per_second'), '{:.4g}')} samples/s{why}")
    for a, b in (("llvm", "scalar"), ("cuda", "llvm")):
        if r.get(f"{a}_over_{b}") is not None:
            lines.append(f"{a} / {b}: x{_f(r[f'{a}_over_{b}'])}")
    for e in r["equal_error"]:
        lines.append(f"equal error {e['method']:<10} {e['scene']:<13} RMSE {e['rmse']:.4g}: method "
                     f"{e['method_seconds'] * 1e3:.2f} ms, Mitsuba {_f(e['mitsuba_seconds'])} s, "
                     f"x{_f(e['speedup'])}")
    for size, row in (r.get("flip") or {}).get("sizes", {}).items():
        sec = row["seconds"]
        lines.append(f"HDR-FLIP ({r['flip']['implementation']}) at {size}x{size}: "
                     f"{sec['median']:.3f} s ± {sec['spread']:.3f} per image")
    lines.append(f"bench took {r['seconds']:.0f} s")
    return "\n".join(lines)


COMPARE_HELP = (
    "Compare every timing with this earlier bench JSON. Each timing holds its repeats' samples; "
    "a timing changed when a t-test on the logs of its samples finds the runs apart, all "
    "timings together wrong at most "
    f"{ALPHA:.0%} of the time, and by {MIN_CHANGE:.0%} or more, slower or "
    "faster. Exit 1 when one is slower on the same machine (CPU, cores, GL renderer); on another "
    "machine the differences are stated and nothing fails. The SSDO/SSAO ratio is shown and "
    "never fails it (it rises when SSAO gets faster). Exit 2 when the file is not a bench result "
    "with repeats, or of another kind (--quick or not) than this run.")


def _sizes(sizes) -> str:
    return " and ".join(str(s) for s in sizes)


SIZE_HELP = (
    "A film size for the per-pass times, the SSR wall and the SSDO/SSAO ratio (the last "
    f"given), e.g. 1920x1080, each side {_b.MIN_SIDE}..{_b.MAX_SIDE}; repeat for more. Default: "
    f"{_sizes(_b.SIZES)} square ({_sizes(_b.QUICK_SIZES)} with --quick). The SSR fetch counts "
    "keep those default sizes.")
VARIANT_HELP = (
    "A Mitsuba variant whose path-tracing throughput is measured (repeat for more): "
    f"{', '.join(SUPPORTED_VARIANTS)}. Default: {_sizes(_b.THROUGHPUT_VARIANTS)}. A variant "
    "this machine cannot run is recorded with its error.")


@click.command("bench")
@click.option("--quick", is_flag=True, help="Small sizes (a smoke run of every measurement).")
@click.option("--repeats", type=click.IntRange(1, 100), default=5,
              help="Repeats per timing (median and noise; --compare needs >= 2, and more "
                   "repeats see smaller changes).")
@click.option("--out", type=NamedPath(path_type=Path), default=Path("reports/out/bench.json"),
              help="Where the JSON goes.")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON instead of the table.")
@click.option("--compare", "old_path", type=NamedPath(path_type=Path), default=None,
              metavar="OLD.json", help=COMPARE_HELP)
@click.option("--new", "new_path", type=NamedPath(path_type=Path), default=None,
              metavar="NEW.json", help="With --compare: compare this earlier bench JSON instead "
                                       "of running the bench now.")
@click.option("--size", "sizes", multiple=True, metavar="N|WxH", help=SIZE_HELP)
@click.option("--variant", "variants", multiple=True, metavar="NAME", help=VARIANT_HELP)
@click.option("--all", "all_rows", is_flag=True,
              help="With --compare: list every timing, not only the changed ones.")
def bench(quick, repeats, out, as_json, old_path, new_path, all_rows, sizes, variants):
    """Run every benchmark once; print a short table and write the JSON (with --compare, the
    timings that changed beyond the run-to-run spread)."""
    from reports import bench_compare as bc
    from reports import schema
    from scenes.errors import InputError

    from .common import Failed, check_output_file

    if new_path is not None and old_path is None:
        raise InputError("--new NEW.json names the run to compare; it needs --compare OLD.json")
    if all_rows and old_path is None:  # a flag that changes nothing is a mistake to say
        raise InputError("--all lists every timing of a comparison; it needs --compare OLD.json")
    given = click.get_current_context().get_parameter_source("out")
    if new_path is not None and given is click.core.ParameterSource.COMMANDLINE:
        raise InputError(f"--out {out}: with --new no bench runs, so there is nothing to write "
                         "there; leave --out out")
    if new_path is not None and (sizes or variants):
        raise InputError("--size and --variant choose what a bench measures; with --new no "
                         "bench runs, so leave them out")
    films = [_b.parse_size(s) for s in sizes] or None
    unknown = [v for v in variants if v not in SUPPORTED_VARIANTS]
    if unknown:
        raise InputError(f"--variant must be one of {', '.join(SUPPORTED_VARIANTS)}; "
                         f"got {unknown[0]!r}")
    for option, written, values in (("--size", sizes, films or []),
                                    ("--variant", variants, variants)):
        twice = next((w for i, (w, v) in enumerate(zip(written, values)) if v in values[:i]), None)
        if twice is not None:
            raise InputError(f"{option} names each measurement once; got {twice!r} twice "
                             f"(as {' '.join(written)})")
    if old_path is not None and new_path is None and repeats < 2:
        raise InputError(f"--compare weighs each timing against its repeats' spread, so it needs "
                         f"--repeats >= 2; got --repeats {repeats}")
    old = None if old_path is None else bc.load(old_path)  # bad input fails before the run
    if new_path is not None:
        result = bc.load(new_path, "--new")
        if bool(old.get("quick")) != bool(result.get("quick")):
            kinds = ["--quick" if r.get("quick") else "full" for r in (old, result)]
            raise InputError(f"--compare {old_path} is a {kinds[0]} bench and --new {new_path} "
                             f"a {kinds[1]} one: compare runs of the same kind")
    else:
        sizes = ([_b.size_label(f) for f in films] if films
                 else list(_b.QUICK_SIZES if quick else _b.SIZES))
        keys = {str(x) for x in sizes}
        if old is not None and (bool(old.get("quick")) != quick
                                or not {str(x) for x in old.get("sizes") or sizes} & keys):
            # found now, not after the whole bench has run
            raise InputError(f"--compare {old_path}: a {'--quick' if old.get('quick') else 'full'}"
                             f" bench at sizes {old.get('sizes')}, and this run is a "
                             f"{'--quick' if quick else 'full'} one at {sizes}: compare runs "
                             "of the same kind")
        # Never over the run it is compared with: --out must not be OLD.json.
        check_output_file(out, "--out", inputs=[] if old_path is None else [old_path])
        result = _b.run(quick=quick, repeats=repeats, sizes=films, variants=variants or None)
        schema.write_text(out, json.dumps(result, indent=2, allow_nan=False) + "\n")
    changes = None if old is None else bc.compare(old, result)
    if as_json:
        if changes is not None:
            result = {**result, "compare": {
                "old": str(old_path), "same_machine": bc.same_machine(old, result),
                "machine_differences": [list(d) for d in bc.machine_differences(old, result)],
                "rule": bc.RULE,
                "timings": [{"timing": c.key, "unit": c.unit, "old_median": c.old["median"],
                             "old_spread": c.old["spread"], "new_median": c.new["median"],
                             "new_spread": c.new["spread"], "ratio": c.ratio,
                             "log_ratio_stderr": c.uncertainty,
                             "log_ratio_needed": c.threshold, "verdict": c.verdict}
                            for c in changes],
                "not_compared": [{"timing": k, "why": why}
                                 for k, why in bc.unmatched(old, result).rows()]}}
        emit_json(result)
    else:
        if new_path is None:
            click.echo(_table(result))
            click.echo(f"-> {out}")
        if changes is not None:
            click.echo(f"compared with {old_path}:")
            click.echo(bc.table(old, result, changes, all_rows=all_rows))
    if changes is not None and bc.regressed(old, result, changes):
        slower = len(bc.slower(changes))
        raise Failed(f"bench --compare: {slower} timing{'s' if slower != 1 else ''} slower than "
                     f"{old_path} beyond the run-to-run noise")
