"""``ssgi check``: judge a report against the thresholds file (the CI gate)."""
from __future__ import annotations

from pathlib import Path

import click

from .common import Failed, NamedPath, first_of


@click.command("check")
@click.option("--thresholds", type=NamedPath(path_type=Path), default=None,
              help="Bounds file (default: the project's reports/thresholds.toml).")
@click.option("--report", "report_path", type=NamedPath(path_type=Path),
              default=Path("reports/out/report.json"), help="The report to judge.")
@click.option("--junit", type=NamedPath(path_type=Path), default=None,
              help="Also write JUnit XML (one test case per scene x method).")
@click.option("--propose", type=NamedPath(path_type=Path), default=None,
              help="Instead of checking, write bounds measured from the report (to review); "
                   "the options of a check (--thresholds, --junit, --only-present, "
                   "--allow-ungated) do not apply.")
@click.option("--only-present", is_flag=True,
              help="Judge only the bounds of the scene x method pairs the report holds (a "
                   "report of some scenes or methods; a pair it lacks is then not seen).")
@click.option("--allow-ungated", is_flag=True,
              help="Pass comparisons no bound names (by default each one fails the check); a "
                   "failed comparison fails all the same.")
def check(thresholds, report_path, junit, propose, only_present, allow_ungated):
    """Exit 0 when every bound holds and the bounds fail every broken output the report
    measured (black, 0.5x, 2x, shifted, effect off) that some metric can tell from the method;
    1 when a bound fails (an all-black output passing it counts), a bound has no comparison in
    the report, a comparison failed, has no bound or was not judged, such a broken output
    passes, or the report regressed against its baseline or compared nothing with it; 2 on bad
    input."""
    from reports import junit as junit_view
    from reports import schema
    from reports import thresholds as th
    from reports.baseline import compared_nothing
    from reports.views import LAYER_NAMES
    from scenes.errors import InputError

    from .common import check_output_file

    # Outputs are checked before anything is read or judged: of the right kind, never an input.
    if propose is not None:
        # each of these shapes a check, and --propose makes none: passed with it, each had
        # been ignored without a word (a --thresholds file that did not exist included)
        given = [flag for flag, on in (("--thresholds", thresholds is not None),
                                       ("--junit", junit is not None),
                                       ("--only-present", only_present),
                                       ("--allow-ungated", allow_ungated)) if on]
        if given:
            raise InputError("--propose writes bounds instead of checking; "
                             f"{', '.join(given)} {'does' if len(given) == 1 else 'do'} not "
                             "apply")
    if propose is not None:
        check_output_file(propose, "--propose", inputs=[report_path])
        rep = schema.load(report_path)
        _propose(rep, propose)
        return
    if junit is not None:
        check_output_file(junit, "--junit", inputs=[report_path, thresholds or th.DEFAULT_FILE])
    # The thresholds file is judged first (its errors do not depend on the report); the report
    # names the user's own scenes and methods a bound may refer to.
    try:
        rep, unreadable = schema.load(report_path), None
    except schema.ReportError as exc:
        rep, unreadable = None, exc
    # (an absent report names no scene: the file's names are checked against the library's;
    # a broken one might have named them, so they are not, and the report's error follows)
    # With --only-present a name the report lacks is no error: one bounds file may gate
    # several of a user's methods or scenes, and a report of one of them then named the others
    # "unknown" (exit 2). Those bounds are left out with the rest the report does not hold.
    bounds = th.load(thresholds or th.DEFAULT_FILE, rep,
                     check_names=not only_present and (
                         unreadable is None or not Path(report_path).exists()))
    if unreadable is not None:
        raise unreadable
    comparisons = rep["comparisons"]
    if only_present:
        strangers = th.unknown(bounds, rep)
        if strangers:
            names = sorted({f"{b.scene} {b.method}" for b in strangers})
            click.echo(f"check: --only-present: {len(strangers)} bounds name a scene or method "
                       "neither the library nor the report holds "
                       f"({first_of(names)}): left out")
        bounds = [b for b in bounds if any(th.matches(b, c) for c in comparisons)]
        if not bounds:
            present = th.present_scenes(rep)
            # --allow-ungated passes comparisons beside judged ones; a check that judges
            # nothing at all would pass whatever the report held
            message = (f"check: no bound judges a comparison of the report (scenes: "
                       f"{', '.join(sorted(present)) or 'none'})"
                       + ("; --allow-ungated passes comparisons without bounds beside judged "
                          "ones, not a check that judges none" if allow_ungated else ""))
            if junit is not None:  # else the last run's file (green, perhaps) stayed for CI
                schema.write_text(junit, junit_view.failed_run(message))
            raise Failed(message)
    outcomes = th.judge(bounds, rep, black_must_fail=True)
    # The report's own regressions against its baseline fail it as its crashed comparisons do:
    # a pipeline that ran `ssgi report --baseline ... || true` before the check had shown a
    # green JUnit file beside a regressed report.
    regressed = [th.Outcome(None, False, r.get("new_value"),
                            f"{r['scene']} {r['method']}: regression against the report's "
                            f"baseline: {r['metric']}"
                            + ("" if (r.get("against") or "reference") == "reference"
                               else f" against the {LAYER_NAMES[r['against']]}")
                            + f" {r.get('old_value')!r} -> {r.get('new_value')!r}",
                            pair=(r["scene"], r["method"]))
                 for r in rep.get("regressions") or []]
    for o in regressed:
        click.echo("  FAIL  " + o.message)
    base = rep.get("baseline") or {}
    nothing = compared_nothing(rep)  # a check of nothing had passed as one of no regression
    if nothing:
        click.echo(f"  FAIL  the report's baseline ({base.get('path', '?')}) compared nothing")
    missing = [o for o in outcomes if o.missing]
    judged = [o for o in outcomes if not o.missing]
    for o in judged:
        click.echo(("  ok    " if o.passed else "  FAIL  ") + o.message)
    null_outcomes = th.judge_nulls(bounds, rep)
    for o in null_outcomes:
        if not o.passed or o.blind:
            click.echo(("  blind " if o.passed else "  FAIL  ") + o.message)

    def bounded(c) -> bool:
        return any(th.matches(b, c) for b in bounds)

    # A comparison that failed (a crash, NaN) fails the check with or without bounds: its
    # bounds fail it in judge(), and --allow-ungated passes missing bounds, not a failed run.
    crashed = sorted(f"{c['scene']} {c['method']}" for c in comparisons
                     if c.get("error") and not bounded(c))
    ungated = sorted(f"{c['scene']} {c['method']}" for c in comparisons
                     if not c.get("not_judged") and not c.get("error") and not bounded(c))
    # One not judged fails through its bounds where it has any (judge()); --allow-ungated
    # passes only one that no bound names.
    unjudged = [c for c in comparisons if c.get("not_judged")]
    unbounded = [c for c in unjudged if not bounded(c)]
    if junit is not None:
        # the cases fail as the exit code does: a skipped case had hidden a crash (exit 1)
        unseen = [th.Outcome(None, False, None, f"{c['scene']} {c['method']}: " + (
                      f"the comparison failed ({c['error']})" if c.get("error") else
                      f"the comparison was not judged ({c['not_judged']}) and no bound names it"
                      if c.get("not_judged") else "no bound names this comparison"),
                      pair=(c["scene"], c["method"]))
                  for c in comparisons if not bounded(c)
                  and (c.get("error") or not allow_ungated)]
        nothing_case = [th.Outcome(None, False, None, f"the report's baseline "
                                   f"({base.get('path', '?')}) compared nothing",
                                   pair=("ssgi-report", "baseline"))] if nothing else []
        schema.write_text(junit, junit_view.render(rep, outcomes + regressed + nothing_case
                                                   + unseen + [o for o in null_outcomes
                                                               if not o.passed or o.blind]))
    bad = [o for o in judged if not o.passed]
    weak = [o for o in null_outcomes if not o.passed]
    blind = sum(o.blind for o in null_outcomes)
    caught = len(null_outcomes) - len(weak) - blind
    click.echo(f"check: {len(judged) - len(bad)} passed, {len(bad)} failed; "
               f"broken outputs caught {caught} of {len(null_outcomes)}"
               + (f" ({blind} blind: no bound can fail them)" if blind else ""))
    problems = []  # one stderr line for all of them
    if missing:
        scenes = sorted({o.bound.scene for o in missing})
        other = sum(o.other_scene for o in missing)
        problems.append(
            f"{len(missing)} bounds have no comparison in the report ({len(scenes)} scenes: "
            f"{first_of(scenes)}"
            + (f"; {other} of them name a scene the report holds with other content (a file "
               "of the same name is not that scene)" if other else "")
            + "); to judge only the scenes the report holds, pass --only-present")
    if regressed:
        problems.append(f"the report holds {len(regressed)} regressions against its baseline "
                        f"({base.get('path', '?')})")
    if nothing:
        problems.append(f"the report's baseline ({base.get('path', '?')}) compared nothing: no "
                        "comparison could be weighed against it")
    if crashed:
        problems.append(f"{len(crashed)} comparisons failed ({first_of(crashed)}; "
                        "the report's records say why)")
    if ungated:
        problems.append(f"{len(ungated)} comparisons have no bound ({first_of(ungated)}); "
                        "propose some with --propose"
                        + ("" if allow_ungated else ", or pass --allow-ungated"))
    if unjudged:
        shown = sorted(f"{c['scene']} {c['method']} ({c['not_judged']})" for c in unjudged)
        problems.append(f"{len(unjudged)} comparisons were not judged: {first_of(shown, 3)}"
                        + ("; pass --allow-ungated to accept those no bound names"
                           if unbounded and not allow_ungated else ""))
    if problems:
        click.echo("check: " + "; ".join(problems), err=True)
    if bad or weak or missing or crashed or regressed or nothing or (
            (ungated or unbounded) and not allow_ungated):
        raise Failed("")


def _propose(rep: dict, path: Path) -> None:
    """Bounds measured from ``rep`` (:func:`reports.propose.propose`), each tied by its
    ``scene_hash`` to the content of every scene that is not a built-in one, so that ``ssgi
    check`` judges exactly that scene with them."""
    import re
    import tomllib

    import tomli_w

    from reports import schema
    from reports import thresholds as th
    from reports.propose import propose as propose_bounds
    from scenes.errors import InputError

    m = rep.get("generated", {}).get("machine", {})
    m = m if isinstance(m, dict) else {}
    source = f"{rep.get('generated', {}).get('timestamp', '?')}, {m.get('gl_renderer', '?')}"
    # A comparison that was not judged has no score to bound.
    judged = {**rep, "comparisons": [c for c in rep["comparisons"] if not c.get("not_judged")]}
    text = propose_bounds(judged, source=source)
    data = tomllib.loads(text)
    failed = sorted(f"{c['scene']} {c['method']}" for c in rep["comparisons"] if c.get("error"))
    unjudged = len(rep["comparisons"]) - len(judged["comparisons"])
    if not data.get("bound"):
        # ssgi check refuses a bounds file without one: written, it would fail the next step
        raise InputError(f"--propose: no bound can be proposed from {len(rep['comparisons'])} "
                         f"comparisons ({len(failed)} failed, {unjudged} not judged, the rest "
                         f"with no bound that fails their broken outputs); nothing written to "
                         f"{path}")
    hashes = {(c["scene"], c["method"]): c["scene_hash"] for c in rep["comparisons"]
              if c.get("scene_hash") and not th.is_builtin(c)}
    if hashes:
        for b in data.get("bound", []):
            h = hashes.get((b["scene"], b["method"]))
            if h is not None:
                b["scene_hash"] = h
        start = re.search(r"^version = ", text, re.M).start()
        text = text[:start] + tomli_w.dumps(data)
    schema.write_text(path, text)
    gated = {(b["scene"], b["method"]) for b in data["bound"]}
    click.echo(f"check: proposed {len(data['bound'])} bounds for {len(gated)} of "
               f"{len(rep['comparisons'])} comparisons -> {path}")
    # It had said "for N comparisons" of them all, and `ssgi check` then failed the ones left
    # without a bound as ungated: say which, and why
    left = sorted(f"{c['scene']} {c['method']}" for c in judged["comparisons"]
                  if not c.get("error") and (c["scene"], c["method"]) not in gated)
    notes = []
    if left:
        notes.append(f"{len(left)} comparisons got no bound ({first_of(left)}: by every "
                     "metric an all-black output would pass it, or it would reach the metric's "
                     "vacuous range; the file's comments give the numbers)")
    if failed:
        notes.append(f"{len(failed)} failed ({first_of(failed, 3)})")
    if unjudged:
        notes.append(f"{unjudged} were not judged")
    if notes:
        # a failed comparison fails the check whatever the flags; the others unless allowed
        how = ("" if not (left or unjudged) else " as ungated unless --allow-ungated"
               if not failed else " (the failed ones whatever the flags, the others unless "
                                  "--allow-ungated)")
        click.echo("check: --propose: " + "; ".join(notes) + f"; `ssgi check --thresholds "
                   f"{path}` fails them{how}", err=True)
