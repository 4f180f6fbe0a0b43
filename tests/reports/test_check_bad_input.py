"""``ssgi check`` refuses bad thresholds and reports with one clear line and exit code 2."""
from __future__ import annotations

import json

import pytest

from reports import schema, thresholds
from tests.helpers import assert_bad_input, run_ssgi

GOOD_BOUND = """
[[bound]]
scene = "cornell"
method = "ssao"
metric = "rmse"
max = 0.1
reason = "test"
"""


@pytest.fixture
def empty_report(tmp_path):
    path = tmp_path / "report.json"
    schema.write(path, schema.new_report([], scenes={}, generated={}))
    return path


def write(tmp_path, text):
    p = tmp_path / "t.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, fragment", [
    ("version = 1\n[[bound]\nscene = 'x'", "malformed TOML"),
    ("version = 2\n" + GOOD_BOUND, "version must be 1 (`version = 1` at the top); got 2"),
    (GOOD_BOUND, "version must be 1 (`version = 1` at the top); it has none"),  # had: got None
    ("version = 1\n" + GOOD_BOUND.replace('"cornell"', '"nowhere"'), "unknown scene 'nowhere'"),
    ("version = 1\n" + GOOD_BOUND.replace('"ssao"', '"rtgi"'), "unknown method 'rtgi'"),
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"psnrr"'), "unknown metric 'psnrr'"),
    ("version = 1\n" + GOOD_BOUND.replace('reason = "test"', ''), "'reason' must be"),
    # a control character went into JUnit's <failure> and made the XML unreadable
    ("version = 1\n" + GOOD_BOUND.replace('"test"', '"te\\u0001st"'),
     "'reason' must be printable text on one line (no control or format characters); "
     "got 'te\\x01st'"),
    ("version = 1\n" + GOOD_BOUND.replace("max = 0.1", "min = 0.1"), "takes 'max'"),
    ("version = 1\n" + GOOD_BOUND.replace("max = 0.1", "max = nan"), "finite number"),
    ("version = 1\n" + GOOD_BOUND + "colour = 'red'\n", "unknown key 'colour'"),
    ("version = 1\n", "no [[bound]] entries"),
    # Bounds no output can fail, or none can pass: a defect of the file, refused on reading.
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"flip_hdr"').replace("0.1", "1.156"),
     "flip_hdr max 1.156 >= 1 passes an all-black output (FLIP lies in [0, 1])"),
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"mean_bias"').replace("0.1", "1.001"),
     "mean_bias max 1.001 >= 1 passes an all-black output"),
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"relmse"').replace("0.1", "1"),
     "relmse max 1 >= 1 passes an all-black output"),
    ("version = 1\n" + GOOD_BOUND.replace("max = 0.1", "max = -0.1"), "no output can pass it"),
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"ssim"').replace("max = 0.1", "min = -1"),
     "ssim min -1 outside (0, 1]"),
    ("version = 1\n" + GOOD_BOUND.replace('"rmse"', '"ssim"').replace("max = 0.1", "min = 1.5"),
     "ssim min 1.5 outside (0, 1]"),
    ("version = 1\n" + GOOD_BOUND.replace("max = 0.1", "max = true"), "finite number"),
    # the right tag, the wrong structure
    ("version = 1\nbound = [1, 2]\n", "bound 1 must be a table"),
    ("version = 1\n[bound]\nscene = 'cornell'\n", "'bound' must be an array of tables"),
    ("version = 1\nbounds = []\n" + GOOD_BOUND, "unknown top-level key 'bounds'"),
    ("version = 1\n" + GOOD_BOUND + "scene_hash = 'abc'\n", "'scene_hash' must be 64 hexadecimal"),
    ("version = 1\n" + GOOD_BOUND + "against = ['screen']\n", "'against' must be one of"),
])
def test_bad_thresholds(tmp_path, empty_report, text, fragment):
    r = run_ssgi("check", "--thresholds", str(write(tmp_path, text)), "--report", str(empty_report))
    assert_bad_input(r, fragment)


def test_missing_and_malformed_report(tmp_path):
    t = write(tmp_path, "version = 1\n" + GOOD_BOUND)
    assert_bad_input(run_ssgi("check", "--thresholds", str(t), "--report", str(tmp_path / "no.json")),
                     "does not exist")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert_bad_input(run_ssgi("check", "--thresholds", str(t), "--report", str(bad)), "not valid JSON")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": "something-else"}))
    assert_bad_input(run_ssgi("check", "--thresholds", str(t), "--report", str(other)), "not an ssgi report")


def test_a_bound_with_no_comparison_fails_the_check(tmp_path, empty_report):
    t = write(tmp_path, "version = 1\n" + GOOD_BOUND)
    r = run_ssgi("check", "--thresholds", str(t), "--report", str(empty_report))
    assert r.code == 1
    assert r.stderr_lines == ["check: 1 bounds have no comparison in the report (1 scenes: "
                              "cornell); to judge only the scenes the report holds, pass "
                              "--only-present"]


def test_shipped_thresholds_parse():
    bounds = thresholds.load(thresholds.DEFAULT_FILE)
    assert bounds and all(b.reason.strip() for b in bounds)


def test_unknown_against_is_refused(tmp_path, empty_report):
    text = "version = 1\n" + GOOD_BOUND.replace('metric = "rmse"', 'metric = "rmse"\nagainst = "truth"')
    assert_bad_input(run_ssgi("check", "--thresholds", str(write(tmp_path, text)),
                              "--report", str(empty_report)), "'against' must be one of")


@pytest.mark.parametrize("mutate, fragment", [
    (lambda r: r.update(comparisons=[1, 2, 3]), "comparisons[0] must be a comparison"),
    (lambda r: r.update(comparisons={}), "'comparisons' must be a list"),
    (lambda r: r["comparisons"][0].pop("metrics"), "has no 'metrics'"),
    (lambda r: r["comparisons"][0]["metrics"][0].update(value=None), "got null"),
    (lambda r: r["comparisons"][0]["metrics"][0].update(value="inf"), "must be a finite number"),
    (lambda r: r["comparisons"][0]["metrics"][0].update(name="psnrr"), ".name must be one of"),
    (lambda r: r["comparisons"][0].update(nulls=[1]), "nulls must be a table"),
    (lambda r: r["comparisons"][0].update(resolution=[16]), "resolution must be [width, height]"),
    (lambda r: r["comparisons"].append(dict(r["comparisons"][0])), "a second comparison of"),
    (lambda r: r["comparisons"][0]["metrics"].append(dict(r["comparisons"][0]["metrics"][0])),
     "is listed twice"),
    # an impossible value is no measurement: a bound proposed from it would say "measured -5"
    (lambda r: r["comparisons"][0]["metrics"][0].update(value=-5.0),
     "value (rmse) must lie in [0, inf]; got -5.0"),
    (lambda r: r["comparisons"][0]["metrics"].append({"name": "ssim", "value": 1.5}),
     "value (ssim) must lie in [-1, 1]; got 1.5"),
    (lambda r: r["comparisons"][0].update(timing=None), "timing must be a table; got null"),
])
def test_reports_of_the_wrong_structure(tmp_path, mutate, fragment):
    """A report of the right schema tag but the wrong structure: one line naming the field,
    for ssgi check and for a baseline alike (never a traceback later)."""
    rec = {"scene": "cornell", "method": "ssao", "resolution": [16, 16],
           "metrics": [{"name": "rmse", "value": 0.1, "noise_floor": 0.001}]}
    report = schema.new_report([rec], scenes={}, generated={})
    mutate(report)
    path = tmp_path / "r.json"
    path.write_text(json.dumps(report))
    t = write(tmp_path, "version = 1\n" + GOOD_BOUND)
    assert_bad_input(run_ssgi("check", "--thresholds", str(t), "--report", str(path)), fragment)
    with pytest.raises(schema.ReportError, match="comparisons"):
        schema.load(path)


def test_outputs_into_folders_that_do_not_exist_yet(tmp_path):
    """The output checks try a missing folder and leave none behind (a refused command writes
    nothing); the writers then make it: --junit and --propose into new folders."""
    rec = {"scene": "cornell", "method": "ssao", "resolution": [16, 16],
           "metrics": [{"name": "rmse", "value": 0.1, "noise_floor": 0.001}],
           "nulls": {"black": {"reference": {"rmse": 0.5}},
                     **{n: {"equals_output": True} for n in ("half", "double", "shifted", "off")}}}
    path = tmp_path / "r.json"
    path.write_text(json.dumps(schema.new_report([rec], scenes={}, generated={})))
    t = write(tmp_path, "version = 1\n" + GOOD_BOUND)
    junit = tmp_path / "new" / "deeper" / "junit.xml"
    r = run_ssgi("check", "--thresholds", str(t), "--report", str(path), "--junit", str(junit))
    assert r.code == 0, r.stderr
    assert junit.is_file()
    proposed = tmp_path / "other" / "proposed.toml"
    r = run_ssgi("check", "--report", str(path), "--propose", str(proposed))
    assert r.code == 0, r.stderr
    assert proposed.is_file()


def test_propose_with_no_bound_to_propose_writes_nothing(tmp_path, empty_report):
    """A report of no comparisons (or only failed ones) gave exit 0 and a bounds file that
    `ssgi check --thresholds` then refused ("no [[bound]] entries")."""
    failed = tmp_path / "failed.json"
    rec = {"scene": "cornell", "method": "ssao", "error": "GL error", "metrics": [],
           "timing": {"method_ms": 0.0}}
    schema.write(failed, schema.new_report([rec], scenes={}, generated={}))
    for report, counts in ((empty_report, "0 comparisons (0 failed, 0 not judged"),
                           (failed, "1 comparisons (1 failed, 0 not judged")):
        out = tmp_path / "proposed.toml"
        r = run_ssgi("check", "--report", str(report), "--propose", str(out))
        assert_bad_input(r, "--propose: no bound can be proposed from " + counts,
                         f"nothing written to {out}")
        assert not out.exists()


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_a_report_baseline_or_bounds_that_is_not_a_regular_file_is_one_line(tmp_path, kind):
    """/dev/zero as --baseline was read until the machine's memory ran out (24 GB, then the
    kernel's OOM killer), a FIFO waited for a writer for ever: now one line, exit 2."""
    import os

    if kind == "fifo":
        path = tmp_path / "pipe.json"
        os.mkfifo(path)
    elif kind == "device":
        path = "/dev/zero"
    else:
        path = tmp_path
    cases = [(("check", "--report", str(path)), f"report {path} is not a regular file"),
             (("check", "--thresholds", str(path), "--report", str(path)),
              "is not a regular file"),
             (("report", "cornell", "--res", "16", "--out", str(tmp_path / "out"),
               "--baseline", str(path)), f"--baseline {path} is not a regular file"),
             (("bench", "--quick", "--compare", str(path), "--out", str(tmp_path / "b.json")),
              f"--compare {path}: not a regular file")]
    for args, fragment in cases:
        assert_bad_input(run_ssgi(*args, timeout=60), fragment)
    assert not (tmp_path / "out").exists() and not (tmp_path / "b.json").exists()


@pytest.mark.parametrize("regression, fragment", [
    ([1], "regressions[0] must be a table"),
    ({"scene": "cornell", "method": "ssao"}, None),  # replaced below: no metric
])
def test_a_report_whose_regressions_are_not_records_is_one_line(tmp_path, regression, fragment):
    """ssgi check fails a report's regressions by scene, method and metric: one without them
    had to be bad input, not a KeyError."""
    rec = {"scene": "cornell", "method": "ssao", "resolution": [16, 16],
           "metrics": [{"name": "rmse", "value": 0.1, "noise_floor": 0.001}]}
    report = schema.new_report([rec], scenes={}, generated={})
    report["regressions"] = regression if isinstance(regression, list) else [regression]
    path = tmp_path / "r.json"
    path.write_text(json.dumps(report))
    t = write(tmp_path, "version = 1\n" + GOOD_BOUND)
    assert_bad_input(run_ssgi("check", "--thresholds", str(t), "--report", str(path)),
                     fragment or "regressions[0].metric must be a non-empty string; got null")


@pytest.mark.parametrize("field, value", [
    ("error", "x\ny\nz"), ("error", "\ud800"), ("error", "boom\x01\x1b[31m"),
    ("not_judged", "line one\nline two"), ("not_judged", "\ud800"),
    ("baseline.path", "a\nb\nc"), ("baseline.path", "\ud800"),
])
def test_a_message_that_is_not_one_printable_line_is_printed_as_one(tmp_path, field, value):
    """ssgi check prints a comparison's error and not_judged, and the baseline's path, in its
    one stderr line and in JUnit: a newline had made the line three, a lone surrogate an
    internal error (UnicodeEncodeError). A report of another writer stays readable."""
    import xml.etree.ElementTree as ET

    rec = {"scene": "cornell", "method": "ssao", "resolution": [16, 16],
           "metrics": [{"name": "rmse", "value": 0.01, "noise_floor": 0.001}]}
    report = schema.new_report([rec], scenes={}, generated={})
    if field == "baseline.path":
        report["baseline"] = {"path": value, "compared": 0}
    else:
        rec[field] = value
    path = tmp_path / "r.json"
    path.write_text(json.dumps(report))
    junit = tmp_path / "j.xml"
    r = run_ssgi("check", "--thresholds", str(write(tmp_path, "version = 1\n" + GOOD_BOUND)),
                 "--report", str(path), "--junit", str(junit))
    assert r.code == 1, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr_lines) <= 1, r.stderr
    out = r.stdout + r.stderr
    assert all(line.isprintable() for line in out.splitlines()), out
    assert schema.printable_line(value) in out, out
    ET.parse(junit)  # readable


def test_a_message_is_made_one_printable_line_by_escaping_not_dropping():
    """schema.printable_line, which the reader applies and ssgi report writes its failed
    comparisons' messages with: whitespace runs one space, every other control or format
    character escaped (what the message said stays there to read)."""
    text = schema.printable_line("GL said:\n  \x1b[31mboom\x01 \ud800\tend\u200b")
    assert text == "GL said: \\x1b[31mboom\\x01 \\ud800 end\\u200b"
    assert text.isprintable()


@pytest.mark.parametrize("extra, named", [
    (["--thresholds", "{d}/nonexistent.toml"], "--thresholds does not apply"),
    (["--only-present"], "--only-present does not apply"),
    (["--allow-ungated", "--only-present"], "--only-present, --allow-ungated do not apply"),
])
def test_propose_refuses_the_options_of_a_check(tmp_path, empty_report, extra, named):
    """Each shapes a check, which --propose does not make: each had been ignored without a
    word, a thresholds file that does not exist included (exit 0)."""
    out = tmp_path / "p.toml"
    args = [a.replace("{d}", str(tmp_path)) for a in extra]
    assert_bad_input(run_ssgi("check", "--report", str(empty_report), "--propose", str(out),
                              *args), "--propose writes bounds instead of checking", named)
    assert not out.exists()
