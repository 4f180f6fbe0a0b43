"""The report end to end through the real CLI: real Mitsuba references, the real renderer,
JSON / HTML / Markdown / JUnit views, a real headless Chromium, baselines."""
from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest

from reports import schema
from tests.helpers import run_ssgi

SCENES = ("cornell", "mirror-floor")
RES = "40"
SPP = "64"  # small references keep the test fast; the noise floors in the report say so
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def cache_env(tmp_path_factory):
    return {"SSGI_CACHE_DIR": str(tmp_path_factory.mktemp("cache"))}


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory, cache_env):
    out = tmp_path_factory.mktemp("report")
    r = run_ssgi("report", *SCENES, "--res", RES, "--spp", SPP, "--out", str(out), env=cache_env)
    assert r.code == 0, r.stderr
    assert "index.html" in r.stdout
    return out


def test_report_json_has_every_applicable_method(report_dir):
    rep = schema.load(report_dir / "report.json")
    got = {(c["scene"], c["method"]) for c in rep["comparisons"]}
    want = {("cornell", m) for m in ("direct", "ssao", "gtao", "ssdo", "ssgi")} | \
           {("mirror-floor", m) for m in ("direct", "ssr-linear", "ssr-hiz")}
    assert got == want
    for c in rep["comparisons"]:
        assert not c.get("error"), c
        names = [m["name"] for m in c["metrics"]]
        assert "rmse" in names and "flip_hdr" in names
        # Every metric carries its noise floor, except HDR-FLIP, whose Monte Carlo floor the
        # report skips for time (reports.report.REPORT_FLIP_FLOOR_DRAWS = 0).
        assert all(m["noise_floor"] is not None for m in c["metrics"] if m["name"] != "flip_hdr")
        assert c["timing"]["method_ms"] > 0
        for f in c["images"].values():
            assert (report_dir / "images" / f).is_file()
    # Where the time went, by phase (reports/phases.py): every phase present, none negative,
    # together no more than the whole.
    from reports.phases import PHASES

    ph = rep["generated"]["phases"]
    assert set(ph) == set(PHASES) | {"other", "total"}
    assert all(ph[k] >= 0 for k in PHASES) and ph["gl"] > 0 and ph["references"] > 0
    assert sum(ph[k] for k in PHASES) <= ph["total"] + 1e-3
    ssdo = schema.find(rep, "cornell", "ssdo")
    b = ssdo["blame"]
    assert b["visible"] + b["offscreen"] + b["hidden"] == pytest.approx(1.0, abs=0.02)
    # what SSDO can reach is the visible senders within r, a small part of all visible ones
    # (the page had called the visible share "the energy the method could see")
    assert 0 < b["reach_share"] < 0.5 * b["visible"]
    assert schema.find(rep, "mirror-floor", "ssr-hiz")["blame"]["reach_share"] is None
    page = (report_dir / "index.html").read_text()
    assert "What the method can reach, senders on screen within the radius:" in page
    assert "could see" not in page


def test_report_is_byte_stable_apart_from_timings(report_dir, cache_env, tmp_path):
    """Run again with --repeats 2: the same report apart from its timings, which say how many
    runs each pass was timed over (reports/repeats.py: one by default)."""
    again = tmp_path / "again"
    r = run_ssgi("report", *SCENES, "--res", RES, "--spp", SPP, "--out", str(again),
                 "--repeats", "2", env=cache_env)
    assert r.code == 0, r.stderr
    first, second = (schema.load(d / "report.json") for d in (report_dir, again))
    assert schema.dumps(schema.stable_view(first)) == schema.dumps(schema.stable_view(second))
    assert (first["generated"]["repeats"], second["generated"]["repeats"]) == (1, 2)
    for rep, n in ((first, 1), (second, 2)):
        for c in rep["comparisons"]:
            assert {p["repeats"] for p in c["timing"]["passes"].values()} == {n}, c["method"]


def test_markdown_summary_is_a_well_formed_table(report_dir):
    md = (report_dir / "summary.md").read_text()
    rows = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert len(rows) == 2 + 8  # header, rule, one row per comparison
    widths = {ln.count("|") for ln in rows}
    assert len(widths) == 1, widths
    assert "Update the baseline" in md


def _update_params(command: str) -> dict:
    """The parameters ``ssgi report`` takes from the report's update command, parsed by the
    CLI itself."""
    import shlex

    from ssgi import cli

    words = shlex.split(command.split(" && ")[0])
    assert words[:2] == ["ssgi", "report"], command
    return cli.get_command(None, "report").make_context("report", words[2:]).params


def test_the_update_command_makes_the_same_report(report_dir):
    # A baseline made by the printed command must hold the comparisons this run made, at its
    # resolution and samples (it had dropped --res and --spp: a 40x40 run was told to update
    # its baseline with a 128x128 report).
    md = (report_dir / "summary.md").read_text()
    command = md.split("Update the baseline: `")[1].split("`")[0]
    params = _update_params(command)
    from ssgi.common import parse_res

    assert params["scene"] == SCENES and params["spp"] == int(SPP)
    assert parse_res(params["res"]) == parse_res(RES)
    assert params["out"] == report_dir and params["methods"] == ()


def test_a_report_of_one_method_is_told_to_update_with_that_method(cache_env, tmp_path):
    out = tmp_path / "one"
    r = run_ssgi("report", "cornell", "--method", "ssao", "--res", RES, "--spp", SPP, "--out",
                 str(out), env=cache_env)
    assert r.code == 0, r.stderr
    md = (out / "summary.md").read_text()
    params = _update_params(md.split("Update the baseline: `")[1].split("`")[0])
    assert params["scene"] == ("cornell",) and params["methods"] == ("ssao",)


def test_the_update_command_keeps_the_methods(tmp_path):
    from reports.report import update_command

    folder = tmp_path / "my ao"  # a user method's folder, with a space to quote
    command = update_command(["cornell"], tmp_path / "out", None,
                             methods=["ssao", str(folder)], resolution=(64, 48), spp=32)
    params = _update_params(command)
    assert params["scene"] == ("cornell",) and params["methods"] == ("ssao", str(folder))
    assert params["res"] == "64x48" and params["spp"] == 32
    assert command.endswith("reports/baseline.json")


def test_junit_lists_one_case_per_scene_and_method(report_dir, tmp_path):
    t = tmp_path / "t.toml"
    t.write_text('version = 1\n[[bound]]\nscene = "cornell"\nmethod = "ssao"\nmetric = "rmse"\n'
                 'max = 1e-9\nreason = "impossible on purpose: this bound must fail"\n')
    junit = tmp_path / "junit.xml"
    for flags in ((), ("--allow-ungated",)):
        r = run_ssgi("check", "--thresholds", str(t), "--report", str(report_dir / "report.json"),
                     "--junit", str(junit), *flags)
        assert r.code == 1
        suite = ET.parse(junit).getroot()
        cases = suite.findall("testcase")
        assert len(cases) == 8
        failed = [(c.get("classname"), c.get("name")) for c in cases
                  if c.find("failure") is not None]
        skipped = [c for c in cases if c.find("skipped") is not None]
        if flags:  # the other seven pass as ungated: skipped
            assert failed == [("cornell", "ssao")] and len(skipped) == 7
        else:  # ... and fail the check without the flag, so their cases fail too
            assert len(failed) == 8 and not skipped
            assert all("no bound names this comparison" in c.find("failure").get("message")
                       for c in cases if c.get("name") != "ssao")


def test_baseline_regressions_fail_the_report(report_dir, cache_env, tmp_path):
    """A baseline whose SSAO relMSE was a quarter of today's makes today's a significant
    regression (the growth exceeds three relMSE noise floors at these spp); a baseline equal
    to today's does not."""
    rep = json.loads((report_dir / "report.json").read_text())
    better = json.loads(json.dumps(rep))
    for c in better["comparisons"]:
        if c["method"] == "ssao":
            for m in c["metrics"]:
                if m["name"] == "relmse":
                    assert 3 * m["noise_floor"] < 0.75 * m["value"]  # else it proves nothing
                    m["value"] = m["value"] / 4
    (tmp_path / "better.json").write_text(json.dumps(better))
    (tmp_path / "same.json").write_text(json.dumps(rep))
    out = tmp_path / "vs"
    r = run_ssgi("report", "cornell", "--res", RES, "--spp", SPP, "--out", str(out),
                 "--baseline", str(tmp_path / "better.json"), env=cache_env)
    assert r.code == 1
    regs = schema.load(out / "report.json")["regressions"]
    assert [(x["scene"], x["method"], x["metric"]) for x in regs] == [("cornell", "ssao", "relmse")]
    assert "regression: cornell ssao relmse" in (out / "index.html").read_text()
    r = run_ssgi("report", "cornell", "--res", RES, "--spp", SPP, "--out", str(out),
                 "--baseline", str(tmp_path / "same.json"), env=cache_env)
    assert r.code == 0, r.stderr


def _report_against(baseline: dict, tmp_path, cache_env):
    """(result, folder) of cornell's report against ``baseline``, written to a file."""
    (tmp_path / "base.json").write_text(json.dumps(baseline))
    out = tmp_path / "vs"
    r = run_ssgi("report", "cornell", "--res", RES, "--spp", SPP, "--out", str(out),
                 "--baseline", str(tmp_path / "base.json"), env=cache_env)
    return r, out


def _with_ssao(rep: dict, **changes) -> dict:
    """A copy of ``rep`` whose cornell SSAO has its SSIM raised by ``ssim_up`` and its
    reference's ``spp`` set, where given."""
    out = json.loads(json.dumps(rep))
    c = next(c for c in out["comparisons"] if (c["scene"], c["method"]) == ("cornell", "ssao"))
    for m in c["metrics"]:
        if m["name"] == "ssim" and "ssim_up" in changes:
            m["value"] = min(1.0, m["value"] + changes["ssim_up"])
    if "spp" in changes:
        c["reference"]["spp"] = changes["spp"]
    return out


def test_a_regression_is_told_in_the_metrics_own_values(report_dir, cache_env, tmp_path):
    # SSIM's regression had been printed as 0.0987 -> 0.1628 (its error form, 1 - SSIM) under
    # the name "ssim", beside a table giving SSIM 0.90 -> 0.84
    rep = json.loads((report_dir / "report.json").read_text())
    now = next(m["value"] for m in schema.find(rep, "cornell", "ssao")["metrics"]
               if m["name"] == "ssim")
    assert now < 0.9  # room for a baseline 0.05 better
    r, out = _report_against(_with_ssao(rep, ssim_up=0.05), tmp_path, cache_env)
    assert r.code == 1
    (reg,) = schema.load(out / "report.json")["regressions"]
    assert (reg["metric"], reg["old_value"], reg["new_value"]) == ("ssim", now + 0.05, now)
    text = (f"regression: cornell ssao ssim {now + 0.05:.4g} -&gt; {now:.4g} (error 1 - ssim "
            f"{1 - now - 0.05:.4g} -&gt; {1 - now:.4g}")
    assert text in (out / "index.html").read_text()
    assert text.replace("-&gt;", "->") in (out / "summary.md").read_text()


def test_metrics_without_a_floor_are_not_compared_across_reference_draws(report_dir, cache_env,
                                                                         tmp_path):
    # Another sample count moves SSIM and HDR-FLIP by the reference's noise, which they have no
    # floor to weigh: ao-corner's SSAO at 8 spp against a 16-spp baseline had "regressed" in
    # both, the method unchanged. The metrics with floors are still compared.
    rep = json.loads((report_dir / "report.json").read_text())
    spp = schema.find(rep, "cornell", "ssao")["reference"]["spp"]
    r, out = _report_against(_with_ssao(rep, ssim_up=0.05, spp=spp * 2), tmp_path, cache_env)
    assert r.code == 0, r.stderr
    said = ("cornell ssao: flip_hdr, ssim not compared (another reference sample count or "
            "seed, and no noise floor to tell its noise from a change)")
    assert said in r.stdout
    # and in the pages, beside their "no regressions"
    assert f"Not compared with the baseline (1):\n\n- {said}" in (out / "summary.md").read_text()
    assert f"<li>{said}</li>" in (out / "index.html").read_text()
    ssao = schema.find(schema.load(out / "report.json"), "cornell", "ssao")
    assert {"rmse", "relmse"} <= set(ssao["baseline_delta"]) and "ssim" not in ssao["baseline_delta"]


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is installed by `make test`")
def test_html_opens_in_headless_chromium(report_dir):
    html = report_dir / "index.html"
    dom = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                          "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                          "--dump-dom", html.as_uri()], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert 'data-images-broken="0"' in dom.stdout
    loaded = int(dom.stdout.split('data-images-loaded="')[1].split('"')[0])
    assert loaded >= 6 * 4
    console_errors = [ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln and "ERROR" in ln]
    assert not console_errors, console_errors
    shot = report_dir / "screenshot.png"
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--screenshot={shot}", "--window-size=1280,2400", html.as_uri()],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 20_000
    shutil.copy(shot, "/tmp/ssgi-report-screenshot.png")


def test_what_the_baseline_cannot_compare_is_stated(report_dir, cache_env, tmp_path):
    """A comparison the baseline lacks, a metric in one of the two only, and the baseline's
    comparisons this run does not make: each had been skipped without a word, the first passing
    as "no regression" (a CLI exploration)."""
    rep = json.loads((report_dir / "report.json").read_text())
    base = json.loads(json.dumps(rep))
    base["comparisons"] = [c for c in base["comparisons"]
                           if (c["scene"], c["method"]) != ("cornell", "direct")]
    ssao = next(c for c in base["comparisons"] if (c["scene"], c["method"]) == ("cornell", "ssao"))
    ssao["metrics"] = [m for m in ssao["metrics"] if m["name"] != "rmse"]
    r, out = _report_against(base, tmp_path, cache_env)
    assert r.code == 0, r.stderr
    assert ("comparisons not compared with the baseline, or not on every metric: cornell "
            "direct: not in the baseline; cornell ssao: rmse in one of the two only") in r.stdout
    others = sorted(f"{c['scene']} {c['method']}" for c in rep["comparisons"]
                    if c["scene"] != "cornell")
    assert others and f"the baseline holds {len(others)} comparisons this run did not make" \
        in r.stdout
    made = schema.load(out / "report.json")
    assert made["baseline"]["not_in_run"] == others
    direct = next(c for c in made["comparisons"] if c["method"] == "direct")
    assert direct["baseline_not_comparable"] == "not in the baseline"
    # in the summary a CI job shows, and on the page, not only on stdout
    md = (out / "summary.md").read_text()
    assert f"In the baseline, not made by this run ({len(others)}):\n\n- {others[0]}" in md
    assert f"In the baseline, not made by this run ({len(others)}):" in \
        (out / "index.html").read_text()


def test_a_baseline_that_compares_nothing_fails_the_report(report_dir, cache_env, tmp_path):
    """Every comparison of another estimator (another cache format): nothing was weighed, and
    the report had said "No regressions." with exit 0."""
    rep = json.loads((report_dir / "report.json").read_text())
    base = json.loads(json.dumps(rep))
    for c in base["comparisons"]:
        c["reference"]["estimator"]["cache_format"] = 3
    r, out = _report_against(base, tmp_path, cache_env)
    assert r.code == 1, r.stderr
    made = schema.load(out / "report.json")
    assert made["baseline"]["compared"] == 0 and made["regressions"] == []
    md = (out / "summary.md").read_text()
    assert "No regressions" not in md
    assert "no comparison could be weighed against it" in md
    assert "a baseline that compared nothing" in r.stderr
    base["comparisons"][0]["reference"]["estimator"]["cache_format"] = \
        rep["comparisons"][0]["reference"]["estimator"]["cache_format"]
    r, out = _report_against(base, tmp_path, cache_env)  # one that it can weigh: a check
    assert r.code == 0, r.stderr
    assert schema.load(out / "report.json")["baseline"]["compared"] == 1


def test_knob_values_that_render_one_image_are_one_point(report_dir):
    """ssr-hiz traces one ray per mirror pixel whatever ``rays`` is: on mirror-floor its three
    knob points were one error at one cost, listed on the Pareto front as separate points."""
    rep = schema.load(report_dir / "report.json")
    points = schema.find(rep, "mirror-floor", "ssr-hiz")["timing"]["quality_points"]
    by = {p["setting"]["rays"]: p for p in points}
    assert by[4].get("from") == "comparison" and "same_output_as" not in by[4]
    assert by[1]["same_output_as"] == by[16]["same_output_as"] == {"rays": 4}
    # on cornell, SSAO's samples move the image: no point is another's
    assert not any("same_output_as" in p
                   for p in schema.find(rep, "cornell", "ssao")["timing"]["quality_points"])
    import re

    page = (report_dir / "index.html").read_text()
    [front] = re.findall(r"Pareto front \(indirect1\.glossy\): ([^<]*)<", page)
    # one image, one point: the cheapest of ssr-hiz's three (which one is timing's choice), and
    # ssr-linear's stride 1 is its comparison's own point
    assert front.count("ssr-hiz") <= 1 and "ssr-linear stride=1 " not in front, front


def test_of_the_points_of_one_image_the_cheapest_stays_on_the_front():
    from reports.views import _one_point_per_image

    own, dear, cheap, other = ({"label": n, "seconds": t} for n, t in
                               (("own", 2.0), ("dear", 3.0), ("cheap", 1.0), ("other", 5.0)))
    points = [own, dear, cheap, other]
    _one_point_per_image(points, {id(own): ("m", None), id(dear): ("m", None),
                                  id(cheap): ("m", None), id(other): ("m", (("rays", 16),))})
    assert [p["repeat"] for p in points] == [True, True, False, False]


def test_knob_points_carry_the_error_against_the_layer_the_method_can_reach(report_dir):
    """Against the whole reference a setting can look better by cancelling light the method
    cannot reach; each point also holds its RMSE against the budget's screen-bound layer."""
    rep = schema.load(report_dir / "report.json")
    ssr = schema.find(rep, "mirror-floor", "ssr-linear")  # its default stride is a knob value
    [alg] = [t for t in ssr["budget"]["terms"] if t["name"] == "algorithm"]
    [own] = [p for p in ssr["timing"]["quality_points"] if p.get("from") == "comparison"]
    assert own["algorithm_rmse"] == pytest.approx(alg["rmse"], rel=1e-6)
    # SSDO on cornell: nearly all of its error is light from beyond r, none of its own
    points = schema.find(rep, "cornell", "ssdo")["timing"]["quality_points"]
    assert len(points) == 3 and all(p["algorithm_rmse"] < 0.2 * p["rmse"] for p in points)
    # SSAO has no split: its error is against the whole reference, and no second number
    assert not any("algorithm_rmse" in p
                   for p in schema.find(rep, "cornell", "ssao")["timing"]["quality_points"])


def test_a_comparison_not_judged_says_so_where_its_numbers_would_be(cache_env, tmp_path):
    """A scene without light: SSDO's reference and output are black, so its budget terms are all
    0. The summary had shown that row as a budget of zeros (a perfect method) and the page had
    not said why; both now name it not judged, with the record's reason."""
    import re

    from reports.views import SUMMARY_TERMS
    from scenes.registry import BUILTIN_DIR

    cornell = (BUILTIN_DIR / "cornell.xml").read_text()
    dark = tmp_path / "dark.xml"
    dark.write_text(re.sub(r'<emitter type="point">.*?</emitter>', "", cornell, flags=re.S))
    out = tmp_path / "rep"
    r = run_ssgi("report", str(dark), "--method", "ssdo", "--res", "8", "--spp", "8", "--out",
                 str(out), env=cache_env)
    assert r.code == 0, r.stderr
    assert "report: 1 comparisons not judged (no light to compare): dark ssdo" in r.stdout
    rec = json.loads((out / "report.json").read_text())["comparisons"][0]
    why = rec["not_judged"]
    assert rec["budget"]["total"]["mean"] == 0.0  # what the row of zeros had shown
    md = (out / "summary.md").read_text()
    assert f"Not judged (1):\n\n- dark ssdo: {why}" in md
    row = next(line for line in md.splitlines() if line.startswith("| dark | ssdo |"))
    assert row.count("not judged") == len(SUMMARY_TERMS) + 1, row  # and the algorithm RMSE
    page = (out / "index.html").read_text()
    assert "Not judged (1)" in page and f"<strong>Not judged:</strong> {why}." in page
