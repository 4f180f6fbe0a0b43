"""The shipped gate, as CI runs it: ``ssgi report`` of the whole library at its default settings,
then ``ssgi check`` with ``reports/thresholds.toml``. Every comparison is gated, the unmodified
renderer passes, and every comparison's bounds fail each broken output (black, 0.5x, 2x, shifted
by 4 pixels, the effect switched off), bound by bound where the metric can see that output."""
from __future__ import annotations

import pytest

from renderer import registry
from reports import nulls, thresholds
from reports.propose import propose
from tests.helpers import run_ssgi

from .gate_report import gate_report, library_pairs

SHIPPED = thresholds.load(thresholds.DEFAULT_FILE)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return gate_report(tmp_path_factory.mktemp("shipped-gate"))


def test_ssgi_check_passes_the_unmodified_renderer(report):
    path, rep = report
    r = run_ssgi("check", "--report", str(path))
    assert r.code == 0, r.stdout[-3000:] + r.stderr
    judged = sum(1 for o in thresholds.judge(SHIPPED, rep, black_must_fail=True))
    outcomes = thresholds.judge_nulls(SHIPPED, rep)
    blind = sum(o.blind for o in outcomes)
    suffix = f" ({blind} blind: no bound can fail them)" if blind else ""
    assert (f"check: {judged} passed, 0 failed; broken outputs caught {len(outcomes) - blind} of "
            f"{len(outcomes)}{suffix}") in r.stdout
    assert r.stderr == ""


#: Broken outputs that no metric the report measures can tell from the method's own output, at
#: the library's reference noise and the gate's margins (thresholds.separable: a bound halfway
#: keeps 5 % or 3 noise floors from each side), as measured by `make report`:
#: - glossy-ramp SSR (both tracers), shifted: RMSE moves by 0.004 where 0.023 is needed; only
#:   mean_bias fails a shifted output, by the edge rows the shift repeats, and mean_bias is
#:   blind to shifts (nulls.BLIND), so that is no catch.
#: - env-sky SSDO, half: its mean bias is -0.899, a half output's -0.950; no metric separates
#:   the two. Halfway to black's mean bias of 1 is exactly the half output's |mean bias|, so the
#:   bound, rounded down, failed it by its last digit; that was counted as a catch until a
#:   catch needed the bound's metric to separate the output (thresholds._separates).
#: Three more were blind while the visible part and the screen-bound layer were judged by RMSE
#: and relMSE only; their mean bias against those layers separates them: a half of
#: hard-depth-range's SSDO (it gathers 0.9 % of the one-bounce light: RMSE against the
#: screen-bound layer 0.00199, 0.00216 for a half output, 8.5 % where 2 x 5 % is needed) and
#: SSGI (6 %: 0.00426 and 0.00423), and a double of env-sky's SSDO (RMSE and relMSE against
#: those layers put black as close as the method, so no bound there could stand).
#: A 4-pixel shift of hard-depth-range's SSAO and GTAO was blind with independent samples in
#: the AO reference: its 49 pixels of one row under the floating panel hold most of the error,
#: and the shift's 18 % in RMSE (0.102 to 0.119) was within 2 x 3 floors of 0.0055 (256
#: independent samples); at 280 multijitter samples the floor is 0.0020 and the shift is caught.
BLIND = {("glossy-ramp", "ssr-linear", "shifted"), ("glossy-ramp", "ssr-hiz", "shifted"),
         ("env-sky", "ssdo", "half")}


def test_every_comparison_of_the_library_is_gated_and_every_bound_judged(report):
    _, rep = report
    pairs = {(b.scene, b.method) for b in SHIPPED}
    assert pairs == set(library_pairs())
    assert not [o for o in thresholds.judge(SHIPPED, rep) if o.missing]


def test_the_gate_is_blind_only_where_no_metric_can_see(report):
    _, rep = report
    blind = {(*o.pair, o.message.split(" a ")[1].split(" output")[0])
             for o in thresholds.judge_nulls(SHIPPED, rep) if o.blind}
    assert blind == BLIND


def test_no_shipped_bound_passes_an_all_black_output(report):
    """Black fails every bound, not only some bound of each comparison; where the truth itself
    is black (furnace SSDO) a black output is the method's own and right."""
    _, rep = report
    by_pair = {(c["scene"], c["method"]): c for c in rep["comparisons"]}
    passed, judged = [], 0
    for b in SHIPPED:
        black = by_pair[(b.scene, b.method)]["nulls"]["black"]
        if black.get("equals_output"):
            continue
        v = black[b.against][b.metric]
        judged += 1
        if not thresholds.null_fails(b, v):
            passed.append(f"{b.label} passes black ({v:.4g})")
    assert passed == [] and judged > 0.9 * len(SHIPPED)


def test_every_shipped_bound_keeps_its_margins_from_black(report):
    """Black fails every bound by at least the least room a bound keeps from the method (5 % or
    3 noise floors): by less, a reference re-rendered with other samples could let it pass.
    cornell's SSGI RMSE had been bounded at 0.1139 with black at 0.1205 (1.2 floors)."""
    import metrics

    _, rep = report
    by_pair = {(c["scene"], c["method"]): c for c in rep["comparisons"]}
    near = []
    for b in SHIPPED:
        rec = by_pair[(b.scene, b.method)]
        black = thresholds.black_error(rec, b.against, b.metric)
        if black is None:
            continue
        m = next(m for m in thresholds.metrics_of(rec, b.against) if m["name"] == b.metric)
        room = thresholds.least_room(metrics.error_form(b.metric, m["value"]),
                                     m["noise_floor"] or 0.0)
        if black - metrics.error_form(b.metric, b.max) < room:
            near.append(f"{b.label}: black {black:.4g} within {room:.3g} of it")
    assert near == []


def test_a_bound_an_all_black_output_passes_fails_the_check(report, tmp_path):
    """Each bound must fail black, not only some bound of its comparison: a user's file with
    a loose RMSE bound beside good ones had passed."""
    _, rep = report
    rec = next(c for c in rep["comparisons"] if (c["scene"], c["method"]) == ("cornell", "ssgi"))
    black = rec["nulls"]["black"]["reference"]["rmse"]
    own = next(m["value"] for m in rec["metrics"] if m["name"] == "rmse")
    loose = round(2 * black, 4)
    bounds = tmp_path / "b.toml"
    bounds.write_text(thresholds.DEFAULT_FILE.read_text() + '\n[[bound]]\nscene = "cornell"\n'
                      f'method = "ssgi"\nmetric = "rmse"\nmax = {loose}\nreason = "loose"\n')
    r = run_ssgi("check", "--report", str(report[0]), "--thresholds", str(bounds))
    assert r.code == 1, r.stdout[-2000:] + r.stderr
    failed = [ln for ln in r.stdout.splitlines() if ln.startswith("  FAIL")]
    assert failed == [f"  FAIL  cornell ssgi rmse <= {loose:g}: an all-black output passes it "
                      f"too (black {black:.4g}, the method {own:.4g}); a bound must fail black"]
    assert f"check: {len(SHIPPED)} passed, 1 failed" in r.stdout


def _bound_passes(b, rep) -> list[str]:
    """The broken outputs of ``b``'s comparison that ``b`` lets through, among those its metric
    can see (mean_bias is blind to a shift by construction) and that it puts farther from the
    truth than the method by more than the gate's margins (one closer to the truth than the
    method passes every bound the method passes, one within the margins no robust bound can
    separate: the comparison's other metrics must catch those, and
    test_every_comparison_fails_each_broken_output checks that they do)."""
    import metrics

    rec = next(c for c in rep["comparisons"] if (c["scene"], c["method"]) == (b.scene, b.method))
    want = nulls.required(b.metric)
    assert want is not None, f"{b.label}: gated metric not measured on broken outputs"
    m = next(m for m in thresholds.metrics_of(rec, b.against) if m["name"] == b.metric)
    mine = metrics.error_form(b.metric, m["value"])
    floor = m["noise_floor"] or 0.0
    passed = []
    for name, null in rec["nulls"].items():
        if name not in want or null.get("equals_output"):
            continue
        v = null[b.against][b.metric]
        e = metrics.error_form(b.metric, v)
        if e > mine and thresholds.separable(mine, e, floor) and not thresholds.null_fails(b, v):
            passed.append(f"{b.label} passes the {name} output ({v:.4g})")
    return passed


def test_every_shipped_bound_fails_every_broken_output_it_can_see(report):
    """A bound on a metric fails each broken output that metric puts farther from the truth
    than the method."""
    _, rep = report
    passes = [p for b in SHIPPED for p in _bound_passes(b, rep)]
    assert passes == []


def test_every_comparison_fails_each_broken_output(report):
    _, rep = report
    outcomes = thresholds.judge_nulls(SHIPPED, rep)
    assert [o.message for o in outcomes if not o.passed] == []
    # Each comparison has its four broken outputs, and an AO method its fifth (occlusion
    # switched off: 1; an SSDO or SSR switched off is black already), unless a null equals the
    # output itself (half of a black output is that output).
    # furnace SSDO is exactly black (a convex sphere has no bounce), as its reference is.
    same = {("furnace", "ssdo"): {"black", "half", "double", "shifted"}}
    for c in rep["comparisons"]:
        names = {n for n, v in c["nulls"].items() if not v.get("equals_output")}
        off = {"off"} if registry.get(c["method"]).off_value != 0 else set()
        expected = {"black", "half", "double", "shifted"} | off
        assert names == expected - same.get((c["scene"], c["method"]), set()), (c["scene"], c["method"])


def test_propose_never_writes_a_bound_a_broken_output_passes(report, tmp_path):
    src, rep = report
    path = tmp_path / "proposed.toml"
    r = run_ssgi("check", "--report", str(src), "--propose", str(path))
    assert r.code == 0, r.stderr
    assert r.stderr == ""  # every comparison got a bound: none to name
    n = len(rep["comparisons"])
    assert f"bounds for {n} of {n} comparisons -> {path}" in r.stdout
    assert path.read_text() == propose(rep, source=_source(rep))
    proposed = thresholds.load(path)
    assert [p for b in proposed for p in _bound_passes(b, rep)] == []
    assert all(o.passed for o in thresholds.judge(proposed, rep))
    assert all(o.passed for o in thresholds.judge_nulls(proposed, rep))


def test_propose_names_the_comparisons_it_left_without_a_bound(report, tmp_path):
    """It had said "proposed bounds for N comparisons" of them all, and `ssgi check` on its own
    file then failed the ones left without a bound as ungated (exit 1)."""
    import copy

    from reports import schema

    _, rep = report
    one = copy.deepcopy({**rep, "comparisons": [c for c in rep["comparisons"]
                                                if c["scene"] == "ao-corner"]})
    assert len(one["comparisons"]) >= 2
    worst = next(c for c in one["comparisons"] if c["method"] == "ssao")
    black = worst["nulls"]["black"]["reference"]
    for m in worst["metrics"]:  # the method as far from the truth as black, by every metric
        if m["name"] in black:
            m["value"] = black[m["name"]]
    src, path = schema.write(tmp_path / "one.json", one), tmp_path / "proposed.toml"
    r = run_ssgi("check", "--report", str(src), "--propose", str(path))
    assert r.code == 0, r.stderr
    n = len(one["comparisons"])
    assert f"bounds for {n - 1} of {n} comparisons -> {path}" in r.stdout
    assert r.stderr.splitlines() == [
        "check: --propose: 1 comparisons got no bound (ao-corner ssao: by every metric an "
        "all-black output would pass it, or it would reach the metric's vacuous range; the "
        f"file's comments give the numbers); `ssgi check --thresholds {path}` fails them as "
        "ungated unless --allow-ungated"]
    assert run_ssgi("check", "--report", str(src), "--thresholds", str(path)).code == 1
    ok = run_ssgi("check", "--report", str(src), "--thresholds", str(path), "--allow-ungated")
    assert ok.code == 0, ok.stderr


@pytest.mark.parametrize("metric, against, held", [
    ("rmse", "screen", "it records no metric there"),  # an AO method has no screen-bound layer
    ("psnr", "reference", "it records rmse, relmse, flip_hdr, ssim, mean_bias")])
def test_a_bound_on_a_metric_the_comparison_never_records_says_so(report, tmp_path, metric,
                                                                  against, held):
    """It said "the comparison has no rmse" and, for each broken output, "the report has no
    rmse of the black output ... (re-run ssgi report)" or "passes every bound": a re-run could
    never help, and no bound had been judged."""
    from reports import schema

    _, rep = report
    one = {**rep, "comparisons": [c for c in rep["comparisons"]
                                  if (c["scene"], c["method"]) == ("ao-corner", "ssao")]}
    src = schema.write(tmp_path / "one.json", one)
    limit = "min = 20.0" if metric == "psnr" else "max = 0.1"
    bounds = tmp_path / "b.toml"
    bounds.write_text(f'version = 1\n[[bound]]\nscene = "ao-corner"\nmethod = "ssao"\n'
                      f'metric = "{metric}"\nagainst = "{against}"\n{limit}\nreason = "r"\n')
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds))
    assert r.code == 1, r.stderr
    judged = [ln for ln in r.stdout.splitlines() if ln.startswith(("  FAIL", "  ok", "  blind"))]
    assert len(judged) == 1, r.stdout
    assert f"records no {metric} against the {against} ({held}); the bound cannot be judged" \
        in judged[0]


def test_a_bound_on_mean_bias_against_a_layer_without_light_says_why(report, tmp_path):
    """furnace SSDO: no light reaches its visible occluders, so that layer has no mean bias. A
    bound on it said "it records rmse, relmse" and not why."""
    from reports import schema

    _, rep = report
    one = {**rep, "comparisons": [c for c in rep["comparisons"]
                                  if (c["scene"], c["method"]) == ("furnace", "ssdo")]}
    assert [m["name"] for m in one["comparisons"][0]["visible"]["metrics"]] == ["rmse", "relmse"]
    src = schema.write(tmp_path / "one.json", one)
    bounds = tmp_path / "b.toml"
    for against in ("visible", "screen"):
        bounds.write_text('version = 1\n[[bound]]\nscene = "furnace"\nmethod = "ssdo"\n'
                          f'metric = "mean_bias"\nagainst = "{against}"\nmax = 0.1\n'
                          'reason = "r"\n')
        r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds))
        assert r.code == 1, r.stderr
        assert (f"records no mean_bias against the {against} (undefined: the mean of what it is "
                "measured against is 0 (mean bias is a ratio of means): no light); the bound "
                "cannot be judged") in r.stdout, r.stdout


def test_only_present_leaves_out_bounds_of_methods_the_report_does_not_hold(report, tmp_path):
    """One bounds file for two of a user's methods could not gate a report of one of them:
    the other's name was "unknown" (exit 2), --only-present or not."""
    from reports import schema

    _, rep = report
    one = {**rep, "comparisons": [c for c in rep["comparisons"]
                                  if (c["scene"], c["method"]) == ("ao-corner", "ssao")]}
    src = schema.write(tmp_path / "one.json", one)
    text = propose(one, source="test")
    rows = text[text.index("[[bound]]"):]
    both = tmp_path / "both.toml"
    both.write_text(text + "\n" + rows.replace('method = "ssao"', 'method = "other-ao"'))
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(both), "--only-present")
    assert r.code == 0, r.stdout[-2000:] + r.stderr
    n = rows.count("[[bound]]")
    assert (f"check: --only-present: {n} bounds name a scene or method neither the library nor "
            "the report holds (ao-corner other-ao): left out") in r.stdout
    assert f"check: {n} passed, 0 failed" in r.stdout
    # without the flag a name nothing holds is still refused: a misspelt method is caught
    strict = run_ssgi("check", "--report", str(src), "--thresholds", str(both))
    assert strict.code == 2 and "unknown method 'other-ao'" in strict.stderr, strict.stderr


def _source(rep) -> str:
    g = rep.get("generated", {})
    return f"{g.get('timestamp', '?')}, {g.get('machine', {}).get('gl_renderer', '?')}"


def test_a_partial_report_is_one_line_and_a_flag(report, tmp_path):
    """A report of one scene: without --only-present one line says how many bounds went
    unjudged and how to restrict the check (exit 1); with it, that scene alone is judged."""
    from reports import schema

    _, rep = report
    one = {**rep, "comparisons": [c for c in rep["comparisons"] if c["scene"] == "ao-corner"]}
    path = schema.write(tmp_path / "one.json", one)
    r = run_ssgi("check", "--report", str(path))
    assert r.code == 1
    missing = sum(1 for b in SHIPPED if b.scene != "ao-corner")
    scenes = len({b.scene for b in SHIPPED} - {"ao-corner"})
    assert r.stderr.splitlines() == [
        f"check: {missing} bounds have no comparison in the report ({scenes} scenes: "
        + ", ".join(sorted({b.scene for b in SHIPPED} - {"ao-corner"})[:6])
        + ", ...); to judge only the scenes the report holds, pass --only-present"]
    assert "not in the report" not in r.stdout
    r = run_ssgi("check", "--report", str(path), "--only-present")
    assert r.code == 0, r.stdout
    n = sum(1 for b in SHIPPED if b.scene == "ao-corner")
    assert f"check: {n} passed, 0 failed" in r.stdout


def test_every_budget_is_its_chain_and_lands_on_the_stored_layers(report):
    """On every built-in comparison of the product's own report: the chain has the terms its
    method's layers call for (methods without a radius no beyond-radius term, those without
    blame layers none of the screen-space terms), from the box-filtered reference; it lands on
    the reference's stored visible layer; and its algorithm term is the error the comparison
    measured on its own path: against the screen-bound (or visible) layer, by
    ``algorithm_metrics``, or, without a split, the comparison's RMSE against the reference.
    (The terms' sum is the total for any images, so it is not what is checked here.)"""
    from reports import budget

    _, rep = report
    checked = {"split": 0, "whole": 0}
    for c in rep["comparisons"]:
        b, who = c["budget"], (c["scene"], c["method"])
        assert b["against"] == "area", who
        assert c["reference"]["footprint"] == "centre"
        names = [t["name"] for t in b["terms"]]
        algorithm = b["terms"][-1]
        ms = registry.get(c["method"])
        if ms.blame is None and ms.chain is None:  # direct, AO: no split of the reference
            assert names == ["footprint", "algorithm"]
            assert "visible_residual" not in b, who
            rmse = next((m["value"] for m in c["metrics"] if m["name"] == "rmse"), None)
            if rmse is not None:  # a comparison with no light to judge has none
                assert algorithm["rmse"] == pytest.approx(rmse, rel=1e-9, abs=1e-12), who
                checked["whole"] += 1
            continue
        if ms.chain is not None:  # environment methods: occluders, no sender term
            assert names == ["footprint", "beyond_radius", "offscreen", "hidden", "algorithm"]
        elif ms.uses_radius:  # SSDO
            assert names == list(budget.TERMS)
        else:  # SSR, ray-traced SSGI: no radius
            assert names == ["footprint", "offscreen", "hidden", "sender", "algorithm"]
        assert b["visible_residual"] <= budget.VISIBLE_TOLERANCE, who
        assert b["screen_layer"] == (ms.screen or ms.visible), who
        # The environment methods' algorithm term ends at the chain's visible link, their
        # metrics at the stored layer: within the float32 rounding VISIBLE_TOLERANCE allows
        # (5e-9 apart at most in the library's report).
        rmse = next(m["value"] for m in b["algorithm_metrics"] if m["name"] == "rmse")
        assert algorithm["rmse"] == pytest.approx(rmse, rel=1e-6, abs=1e-12), who
        checked["split"] += 1
    assert checked["split"] and checked["whole"], checked


def _one_scene(rep, tmp_path, extra=()):
    """A report of ao-corner's comparisons (and ``extra`` records) with bounds proposed from
    it: (report path, bounds path)."""
    from reports import schema

    one = {**rep, "comparisons": [c for c in rep["comparisons"] if c["scene"] == "ao-corner"]}
    bounds = tmp_path / "b.toml"
    bounds.write_text(propose(one, source="test"))
    one["comparisons"] = one["comparisons"] + list(extra)
    return schema.write(tmp_path / "one.json", one), bounds


def test_a_failed_comparison_without_bounds_fails_with_allow_ungated_too(report, tmp_path):
    """--allow-ungated passes a comparison that no bound names; one that failed (a crash, a
    NaN) had passed with it, its JUnit case marked skipped."""
    crashed = {"scene": "ao-corner", "method": "ssgi-user", "error": "render crashed",
               "metrics": [], "timing": {"method_ms": 0.0}}
    import xml.etree.ElementTree as ET

    src, bounds = _one_scene(report[1], tmp_path, [crashed])
    junit = tmp_path / "junit.xml"
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds), "--allow-ungated",
                 "--junit", str(junit))
    assert r.code == 1, r.stdout[-2000:] + r.stderr
    assert r.stderr.splitlines() == [
        "check: 1 comparisons failed (ao-corner ssgi-user; the report's records say why)"]
    # the JUnit file says what the exit code does (its case had been "skipped")
    suite = ET.parse(junit).getroot()
    case = next(c for c in suite if c.get("name") == "ssgi-user")
    assert [e.tag for e in case] == ["failure"], ET.tostring(case)
    assert "the comparison failed (render crashed)" in case.find("failure").get("message")
    assert suite.get("failures") == "1" and suite.get("skipped") == "0"


def test_junit_holds_an_error_with_control_characters(report, tmp_path):
    """An exception's text (a shader log, a terminal colour) with control characters had made
    the JUnit file unreadable (ExpatError: not well-formed)."""
    import xml.etree.ElementTree as ET

    crashed = {"scene": "ao-corner", "method": "ssgi-user", "error": "log \x01\x1b[31m red",
               "metrics": [], "timing": {"method_ms": 0.0}}
    src, bounds = _one_scene(report[1], tmp_path, [crashed])
    junit = tmp_path / "junit.xml"
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds), "--junit", str(junit))
    assert r.code == 1
    case = next(c for c in ET.parse(junit).getroot() if c.get("name") == "ssgi-user")
    assert "the comparison failed (log \\x01\\x1b[31m red)" in case.find("failure").get("message")


def test_a_check_that_judges_nothing_writes_a_failed_junit_file(report, tmp_path):
    """It exited 1 before writing: the last run's file (green, perhaps) stayed for CI."""
    import xml.etree.ElementTree as ET

    src, _ = _one_scene(report[1], tmp_path, [])
    other = tmp_path / "other.toml"
    other.write_text('version = 1\n[[bound]]\nscene = "cornell"\nmethod = "ssao"\n'
                     'metric = "rmse"\nmax = 0.1\nreason = "r"\n')
    junit = tmp_path / "junit.xml"
    junit.write_text('<?xml version="1.0"?><testsuite name="ssgi-check" tests="1" '
                     'failures="0"><testcase classname="ao-corner" name="ssao"/></testsuite>')
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(other), "--only-present",
                 "--junit", str(junit))
    assert r.code == 1 and "no bound judges a comparison of the report" in r.stderr
    suite = ET.parse(junit).getroot()
    assert suite.get("failures") == "1"
    assert "no bound judges a comparison" in suite.find("testcase/failure").get("message")


def test_the_reports_regressions_against_its_baseline_fail_the_check(report, tmp_path):
    """A pipeline running `ssgi report --baseline ... || true` before the check had shown a
    green check and JUnit file beside a regressed report."""
    import xml.etree.ElementTree as ET

    from reports import schema

    src, bounds = _one_scene(report[1], tmp_path, [])
    assert run_ssgi("check", "--report", str(src), "--thresholds", str(bounds)).code == 0
    rep = schema.load(src)
    rep["baseline"] = {"path": "old/report.json", "compared": 1, "not_in_run": []}
    rep["regressions"] = [{"scene": "ao-corner", "method": "ssao", "metric": "rmse",
                           "against": "screen", "old": 0.01, "new": 0.02, "delta": 0.01,
                           "limit": 0.001, "regression": True, "old_value": 0.01,
                           "new_value": 0.02}]
    regressed = schema.write(tmp_path / "regressed.json", rep)
    junit = tmp_path / "junit.xml"
    r = run_ssgi("check", "--report", str(regressed), "--thresholds", str(bounds), "--junit",
                 str(junit))
    assert r.code == 1, r.stdout[-2000:]
    assert ("  FAIL  ao-corner ssao: regression against the report's baseline: rmse against the "
            "screen-bound layer 0.01 -> 0.02") in r.stdout
    assert "the report holds 1 regressions against its baseline (old/report.json)" in r.stderr
    case = next(c for c in ET.parse(junit).getroot() if c.get("name") == "ssao")
    assert "regression against the report's baseline" in case.find("failure").get("message")
    # a baseline that compared nothing fails the check too; a null baseline is no crash
    rep.update(regressions=[], baseline={"path": "old/report.json", "compared": 0})
    nothing = schema.write(tmp_path / "nothing.json", rep)
    r = run_ssgi("check", "--report", str(nothing), "--thresholds", str(bounds), "--junit",
                 str(junit))
    assert r.code == 1 and "the report's baseline (old/report.json) compared nothing" in r.stderr
    case = next(c for c in ET.parse(junit).getroot() if c.get("classname") == "ssgi-report")
    assert "compared nothing" in case.find("failure").get("message")
    rep.update(baseline=None, regressions=[{**rep_regression, "against": None}
                                           for rep_regression in [_REGRESSION]])
    r = run_ssgi("check", "--report", str(schema.write(tmp_path / "null.json", rep)),
                 "--thresholds", str(bounds))
    assert r.code == 1 and "Traceback" not in r.stderr, r.stderr
    assert "regression against the report's baseline: rmse 0.01 -> 0.02" in r.stdout


_REGRESSION = {"scene": "ao-corner", "method": "ssao", "metric": "rmse", "old": 0.01,
               "new": 0.02, "delta": 0.01, "limit": 0.001, "regression": True,
               "old_value": 0.01, "new_value": 0.02}


def test_a_comparison_not_judged_fails_through_its_bounds_and_says_no_flag_helps(report,
                                                                               tmp_path):
    """One with bounds fails whatever the flags (its bounds cannot be judged); the hint to pass
    --allow-ungated is for one that no bound names, which the flag then passes."""
    import copy

    _, rep = report
    dark = copy.deepcopy(next(c for c in rep["comparisons"]
                              if (c["scene"], c["method"]) == ("ao-corner", "ssao")))
    dark.update(method="gtao-user", not_judged="no light reaches the camera", metrics=[])
    src, bounds = _one_scene(rep, tmp_path, [dark])
    r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds))
    assert r.code == 1
    assert r.stderr.splitlines() == [
        "check: 1 comparisons were not judged: ao-corner gtao-user (no light reaches the "
        "camera); pass --allow-ungated to accept those no bound names"]
    assert run_ssgi("check", "--report", str(src), "--thresholds", str(bounds),
                    "--allow-ungated").code == 0
    # the same comparison with bounds of its own: failed by them, and no flag is offered
    text = bounds.read_text()
    rows = text[text.index("[[bound]]"):]
    ssao = next(r for r in rows.split("[[bound]]") if 'method = "ssao"' in r)
    bounds.write_text(text + "\n[[bound]]" + ssao.replace('method = "ssao"',
                                                          'method = "gtao-user"'))
    for flags in ((), ("--allow-ungated",)):
        r = run_ssgi("check", "--report", str(src), "--thresholds", str(bounds), *flags)
        assert r.code == 1, flags
        assert "gtao-user" in r.stdout and "the comparison was not judged" in r.stdout
        assert r.stderr.splitlines() == [
            "check: 1 comparisons were not judged: ao-corner gtao-user (no light reaches the "
            "camera)"]
