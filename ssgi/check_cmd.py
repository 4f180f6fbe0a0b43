"""``ssgi check``: judge a report against the thresholds file (the CI gate)."""
from __future__ import annotations

from pathlib import Path

import click

from .common import Failed


@click.command("check")
@click.option("--thresholds", type=click.Path(path_type=Path), default=None,
              help="Bounds file (default: the project's reports/thresholds.toml).")
@click.option("--report", "report_path", type=click.Path(path_type=Path),
              default=Path("reports/out/report.json"), help="The report to judge.")
@click.option("--junit", type=click.Path(path_type=Path), default=None,
              help="Also write JUnit XML (one test case per scene x method).")
@click.option("--propose", type=click.Path(path_type=Path), default=None,
              help="Instead of checking, write bounds measured from the report (to review).")
@click.option("--only-present", is_flag=True,
              help="Judge only the bounds of scenes the report holds (a report of some scenes).")
@click.option("--allow-ungated", is_flag=True,
              help="Pass comparisons no bound names (by default each one fails the check).")
def check(thresholds, report_path, junit, propose, only_present, allow_ungated):
    """Exit 0 when every bound holds and the bounds fail every broken output the report
    measured (black, 0.5x, 2x, shifted, effect off) that some metric can tell from the method;
    1 when a bound fails, a bound has no comparison in the report, a comparison has no bound,
    or such a broken output passes; 2 on bad input."""
    from reports import junit as junit_view
    from reports import schema
    from reports import thresholds as th
    from reports.report import check_output_dir

    if propose is not None:
        from reports.propose import propose as propose_bounds

        check_output_dir(propose.parent)
        rep = schema.load(report_path)
        m = rep.get("generated", {}).get("machine", {})
        source = f"{rep.get('generated', {}).get('timestamp', '?')}, {m.get('gl_renderer', '?')}"
        schema.write_text(propose, propose_bounds(rep, source=source))
        click.echo(f"check: proposed bounds for {len(rep['comparisons'])} comparisons -> {propose}")
        return
    if junit is not None:
        check_output_dir(junit.parent)
    # The thresholds file is judged first (its errors do not depend on the report); the report
    # names the user's own scenes and methods a bound may refer to.
    rep = schema.load(report_path) if Path(report_path).is_file() else None
    bounds = th.load(thresholds or th.DEFAULT_FILE, rep)
    if rep is None:
        rep = schema.load(report_path)
    if only_present:
        present = th.present_scenes(rep)
        bounds = [b for b in bounds if b.scene in present]
        if not bounds:
            raise Failed(f"check: no bound names a scene of the report ({', '.join(sorted(present))})")
    outcomes = th.judge(bounds, rep)
    missing = [o for o in outcomes if o.missing]
    judged = [o for o in outcomes if not o.missing]
    for o in judged:
        click.echo(("  ok    " if o.passed else "  FAIL  ") + o.message)
    null_outcomes = th.judge_nulls(bounds, rep)
    for o in null_outcomes:
        if not o.passed or o.blind:
            click.echo(("  blind " if o.passed else "  FAIL  ") + o.message)
    if junit is not None:
        schema.write_text(junit, junit_view.render(rep, outcomes + [o for o in null_outcomes
                                                                    if not o.passed or o.blind]))
    bad = [o for o in judged if not o.passed]
    weak = [o for o in null_outcomes if not o.passed]
    blind = sum(o.blind for o in null_outcomes)
    caught = len(null_outcomes) - len(weak) - blind
    click.echo(f"check: {len(judged) - len(bad)} passed, {len(bad)} failed; "
               f"broken outputs caught {caught} of {len(null_outcomes)}"
               + (f" ({blind} no metric can tell from the method)" if blind else ""))
    if missing:
        scenes = sorted({o.bound.scene for o in missing})
        click.echo(f"check: {len(missing)} bounds have no comparison in the report "
                   f"({len(scenes)} scenes: {', '.join(scenes[:6])}{', ...' if len(scenes) > 6 else ''}); "
                   "to judge only the scenes the report holds, pass --only-present", err=True)
    gated = {(b.scene, b.method) for b in bounds}
    ungated = sorted(f"{c['scene']} {c['method']}" for c in rep["comparisons"]
                     if (c["scene"], c["method"]) not in gated)
    if ungated:
        click.echo(f"check: {len(ungated)} comparisons have no bound ({', '.join(ungated[:6])}"
                   f"{', ...' if len(ungated) > 6 else ''}); propose some with --propose"
                   + ("" if allow_ungated else ", or pass --allow-ungated"), err=True)
    if bad or weak or missing or (ungated and not allow_ungated):
        raise Failed("")
