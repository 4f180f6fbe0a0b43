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
def check(thresholds, report_path, junit, propose):
    """Exit 0 when every bound holds, 1 when one fails, 2 on bad input."""
    from reports import junit as junit_view
    from reports import schema
    from reports import thresholds as th

    if propose is not None:
        from reports.report import check_output_dir

        check_output_dir(propose.parent)
        rep = schema.load(report_path)
        m = rep.get("generated", {}).get("machine", {})
        source = f"{rep.get('generated', {}).get('timestamp', '?')}, {m.get('gl_renderer', '?')}"
        schema.write_text(propose, th.propose(rep, source=source))
        click.echo(f"check: proposed bounds for {len(rep['comparisons'])} comparisons -> {propose}")
        return
    from reports.report import check_output_dir

    if junit is not None:
        check_output_dir(junit.parent)
    bounds = th.load(thresholds or th.DEFAULT_FILE)
    rep = schema.load(report_path)
    outcomes = th.judge(bounds, rep)
    for o in outcomes:
        click.echo(("  ok    " if o.passed else "  FAIL  ") + o.message)
    if junit is not None:
        schema.write_text(junit, junit_view.render(rep, outcomes))
    bad = [o for o in outcomes if not o.passed]
    click.echo(f"check: {len(outcomes) - len(bad)} passed, {len(bad)} failed")
    if bad:
        raise Failed("")
