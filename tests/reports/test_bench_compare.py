"""``ssgi bench --compare``: every timing carries its repeats, and a change is flagged only
beyond the run-to-run noise of both runs (reports/bench_compare.py states the rule).

Two real quick runs are compared as they come (what they flag depends on the machine's load,
so the test checks that each verdict follows the rule, recomputed here from the two files'
samples); doctored copies of a run and made-up runs make the verdicts known: a pass 3x slower
is flagged, one moved within the noise is not, one outlier repeat does not hide a slower
pass, and nothing fails across machines.
"""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from reports import bench_compare as bc
from reports.bench import spread
from tests.helpers import assert_bad_input, run_ssgi

PASS = ("128", "ssao", "ssao")  # size, method, pass doctored below


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench-compare")
    env = {"SSGI_CACHE_DIR": str(tmp_path_factory.mktemp("bench-compare-cache"))}
    old, new = d / "old.json", d / "new.json"
    first = run_ssgi("bench", "--quick", "--repeats", "3", "--out", str(old), env=env)
    assert first.code == 0, first.stderr
    second = run_ssgi("bench", "--quick", "--repeats", "3", "--out", str(new), "--compare", str(old),
                      "--all", env=env)
    return d, old, new, second


def _scaled(stats: dict, factor: float) -> dict:
    samples = [x * factor for x in stats["samples"]]
    return {**stats, "samples": samples, "median": stats["median"] * factor,
            "min": stats["min"] * factor, "max": stats["max"] * factor,
            "mad": stats["mad"] * factor, "spread": stats["spread"] * factor}


def _write(path, data):
    path.write_text(json.dumps(data))
    return path


def _fixed(stats: dict, median: float, rel: float) -> dict:
    """`stats` with three repeats at median x (1 - rel, 1, 1 + rel): a known spread."""
    samples = [median * (1 - rel), median, median * (1 + rel)]
    return {**stats, "samples": samples, "median": median, "min": samples[0], "max": samples[2],
            "mad": median * rel, "spread": median * rel, "repeats": 3}


def _doctored_pair(old_path):
    """A real run with two passes given known spreads (5 % and 10 %), and a copy in which
    the first is 3x slower and the second moved by 15 % (inside 10 % + 10 %)."""
    base = json.loads(old_path.read_text())
    size, method, name = PASS
    passes = base["pass_times"][size][method]["passes"]
    passes[name]["wall"] = _fixed(passes[name]["wall"], passes[name]["wall_ms"], 0.05)
    passes["gbuffer"]["wall"] = _fixed(passes["gbuffer"]["wall"], passes["gbuffer"]["wall_ms"], 0.10)
    slow = copy.deepcopy(base)
    moved = slow["pass_times"][size][method]["passes"]
    moved[name]["wall"] = _scaled(moved[name]["wall"], 3.0)
    moved["gbuffer"]["wall"] = _fixed(moved["gbuffer"]["wall"], moved["gbuffer"]["wall_ms"] * 1.15, 0.10)
    return base, slow


def test_every_timing_records_its_repeats_and_spread(two_runs):
    _, old, _, _ = two_runs
    data = json.loads(old.read_text())
    assert data["repeats"] == 3
    for size, methods in data["pass_times"].items():
        for method, row in methods.items():
            for name, p in row["passes"].items():
                w = p["wall"]
                assert w["repeats"] == len(w["samples"]) == 3 and w["unit"] == "ms"
                assert w["min"] <= w["median"] == p["wall_ms"] <= w["max"]
                assert w["spread"] == max(abs(x - w["median"]) for x in w["samples"])
                assert 0 <= w["mad"] <= w["spread"]
            assert row["total"]["repeats"] == 3
    for size, row in data["flip"]["sizes"].items():
        assert row["seconds"]["repeats"] == 3 and row["seconds"]["unit"] == "s"
    assert set(data["flip"]["sizes"]) == {"64", "128"}
    # The SSDO/SSAO ratio: an even number of paired rounds (3 repeats -> 4), each round's ratio
    # the two passes' times of that round, the ratio their median.
    a = data["ssdo_over_ssao"]
    assert a["rounds"] == 4 and a["size"] == 128
    pairs = list(zip(a["ssdo"]["samples"], a["ssao"]["samples"], strict=True))
    assert len(pairs) == 4 and a["ratios"]["samples"] == [d / s for d, s in pairs]
    assert a["ratio"] == a["ratios"]["median"] and a["ratios"]["unit"] == "ratio"
    assert a["minima"] == min(a["ssdo"]["samples"]) / min(a["ssao"]["samples"])
    assert "128px ssdo/ssao ratio" in bc.timings(data)


def test_two_real_runs_compare_by_the_stated_rule(two_runs):
    from scipy import stats

    _, old, new, second = two_runs
    assert second.code in (0, 1), second.stderr
    out = second.stdout
    assert bc.RULE in out
    assert "machine: the same" in out
    a, b = json.loads(old.read_text()), json.loads(new.read_text())
    changes = bc.compare(a, b)
    assert len(changes) == len(bc.timings(b)) > 0
    weighed = [c for c in changes if c.verdict != "no spread"]
    assert weighed and all(c.k == len(weighed) for c in changes)
    for c in weighed:  # each verdict: the rule, recomputed by scipy's own two-sample t-test
        la, lb = np.log(c.old["samples"]), np.log(c.new["samples"])
        t, p = stats.ttest_ind(lb, la, equal_var=True)
        ratio = np.exp(lb.mean() - la.mean())
        beyond = p < bc.ALPHA / len(weighed) and abs(ratio - 1) >= bc.MIN_CHANGE
        assert c.ratio == pytest.approx(ratio, rel=1e-9)
        assert c.verdict == ("within noise" if not beyond else "slower" if t > 0 else "faster")
        assert f"{c.key} " in out  # --all lists every timing
    slower = sum(c.verdict == "slower" for c in changes)
    assert second.code == (1 if slower else 0)
    if slower:
        assert "slower than" in second.stderr and "beyond the run-to-run noise" in second.stderr


def test_a_pass_three_times_slower_is_flagged_and_one_within_spread_is_not(two_runs, tmp_path):
    _, old, _, _ = two_runs
    base, slow = _doctored_pair(old)
    base_path, slow_path = _write(tmp_path / "base.json", base), _write(tmp_path / "slow.json", slow)
    size, method, name = PASS
    r = run_ssgi("bench", "--compare", str(base_path), "--new", str(slow_path), "--all")
    assert r.code == 1, (r.stdout, r.stderr)
    rows = {ln.split("  ")[0].strip(): ln for ln in r.stdout.splitlines() if ln.startswith(f"{size}px ")}
    assert rows[f"{size}px {method} pass {name}"].rstrip().endswith("slower")
    assert "x3.00" in rows[f"{size}px {method} pass {name}"]
    assert rows[f"{size}px {method} pass gbuffer"].rstrip().endswith("within noise")
    assert "x1.15" in rows[f"{size}px {method} pass gbuffer"]
    assert "bench --compare: " in r.stderr and "slower than" in r.stderr
    # Only the doctored timings can differ: the rest are the same numbers in both files.
    changes = {c.key: c.verdict for c in bc.compare(base, slow)}
    assert changes.pop(f"{size}px {method} pass {name}") == "slower"
    assert changes.pop(f"{size}px {method} pass gbuffer") == "within noise"
    assert set(changes.values()) <= {"within noise", "no spread"}
    # The other way round: faster, and nothing fails.
    r = run_ssgi("bench", "--compare", str(slow_path), "--new", str(base_path))
    assert r.code == 0, r.stderr
    assert any(ln.rstrip().endswith("faster") and "x0.33" in ln for ln in r.stdout.splitlines())
    # A run compared with itself: every timing within its noise.
    r = run_ssgi("bench", "--compare", str(old), "--new", str(old), "--json")
    assert r.code == 0, r.stderr
    verdicts = {t["verdict"] for t in json.loads(r.stdout)["compare"]["timings"]}
    assert verdicts <= {"within noise", "no spread"} and "within noise" in verdicts


def test_another_machine_is_stated_and_does_not_fail(two_runs, tmp_path):
    _, old, _, _ = two_runs
    base, slow = _doctored_pair(old)
    slow["machine"]["cpu"] = "Some Other CPU"
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "base.json", base)),
                 "--new", str(_write(tmp_path / "other.json", slow)))
    assert r.code == 0, r.stderr
    assert "machine: ANOTHER MACHINE; differs in cpu:" in r.stdout
    assert "'Some Other CPU'" in r.stdout
    assert any(ln.rstrip().endswith("slower") for ln in r.stdout.splitlines())


def test_other_vector_instructions_are_another_machine(two_runs, tmp_path):
    """Two "AMD EPYC" machines, one with AVX-512: what the host compiles differs (the
    pixel-centre references once differed between two such machines), so a slower timing does
    not fail."""
    _, old, _, _ = two_runs
    base, slow = _doctored_pair(old)
    assert base["machine"]["simd"] is not None  # recorded on Linux
    base["machine"]["simd"], slow["machine"]["simd"] = "sse4_2 avx avx2 fma", \
        "sse4_2 avx avx2 fma avx512f avx512bw avx512dq avx512vl"
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "base.json", base)),
                 "--new", str(_write(tmp_path / "other.json", slow)))
    assert r.code == 0, r.stderr
    assert "machine: ANOTHER MACHINE; differs in simd:" in r.stdout


def test_a_result_from_before_simd_was_recorded_is_still_the_same_machine(two_runs, tmp_path):
    """Its lack is stated, and a 3x slower pass still fails: an old saved result keeps gating."""
    _, old, _, _ = two_runs
    base, slow = _doctored_pair(old)
    del base["machine"]["simd"]
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "base.json", base)),
                 "--new", str(_write(tmp_path / "slow.json", slow)))
    assert r.code == 1, (r.stdout, r.stderr)
    assert "machine: the same machine; differs in simd: None" in r.stdout


def test_single_repeats_have_no_spread_and_are_never_flagged(two_runs, tmp_path):
    _, old, _, _ = two_runs
    one = json.loads(old.read_text())
    for methods in one["pass_times"].values():
        for row in methods.values():
            for p in row["passes"].values():
                one_repeat = _scaled(p["wall"], 3.0)
                p["wall"] = {**one_repeat, "repeats": 1, "samples": [one_repeat["median"]]}
    r = run_ssgi("bench", "--compare", str(old), "--new", str(_write(tmp_path / "one.json", one)),
                 "--json")
    assert r.code == 0, r.stderr
    pass_rows = [t for t in json.loads(r.stdout)["compare"]["timings"] if " pass " in t["timing"]]
    assert pass_rows and {t["verdict"] for t in pass_rows} == {"no spread"}


@pytest.mark.parametrize("content, fragment", [
    (None, "no such file"),
    ("{not json", "not JSON"),
    ("[1, 2]", "not an ssgi bench result"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall_ms": 1.0}}, '
     '"total_ms": 1.0}}}}', "no timing carries its repeats' spread"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": NaN, '
     '"spread": 1, "repeats": 3, "unit": "ms"}}}}}}}',
     "NaN is not JSON (a bench result holds finite numbers only)"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": -1, "repeats": 3, "unit": "ms"}}}}}}}', "got median 2, spread -1"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": 3}}}}}',
     "pass_times.64.ssao.passes must be an object of objects"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": 1, "repeats": 100000, "unit": "ms"}}}}}}}', "repeats a whole number in 1..1000"),
    # a median given as a string had been skipped: a file of no timings passed as compared
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": '
     '"2", "spread": 1, "repeats": 3, "unit": "ms"}}}}}}}', "got median '2'"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": 1, "repeats": 3, "unit": "ms", "samples": [1, 2]}}}}}}}',
     "samples must be 3 numbers, each 0 or in [1e-12, 1e+12] (one per repeat)"),
    # one repeat everywhere: nothing could ever be flagged, a comparison that cannot fail
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": 0, "repeats": 1, "unit": "ms", "samples": [2]}}}}}}}',
     "no timing has 2 or more repeats"),
    # ... but the SSDO/SSAO ratio, which has 2 rounds at --repeats 1 and never fails a
    # comparison: a --repeats 1 bench passed as one that could be weighed
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": 0, "repeats": 1, "unit": "ms", "samples": [2]}}}}}}, "ssdo_over_ssao": {"size": '
     '64, "ratios": {"median": 1.1, "spread": 0.1, "repeats": 2, "unit": "ratio", "samples": '
     '[1.0, 1.2]}}}', "no timing has 2 or more repeats"),
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 2, '
     '"spread": 1, "repeats": 2, "unit": "ms", "samples": [1, 3]}}}}}}, "quick": "yes"}',
     "'quick' must be true or false; got \"yes\""),
    ('{"machine": {}, "pass_times": {}, "flip": [1]}', "flip must be an object"),
    # iterated to match the runs' kinds: an int there was an internal error (exit 70)
    ('{"machine": {}, "pass_times": {}, "sizes": 5}', "'sizes' must be a list of film sizes"),
    # an integer beyond any float: math.isfinite raised OverflowError (exit 70)
    ('{"machine": {}, "pass_times": {"64": {"ssao": {"passes": {"ssao": {"wall": {"median": 1'
     + "0" * 400 + ', "spread": 1, "repeats": 3, "unit": "ms"}}}}}}}',
     "median and spread must be finite and >= 0"),
])
def test_a_bad_old_json_is_one_line_and_exit_2(tmp_path, content, fragment):
    path = tmp_path / "old.json"
    if content is not None:
        path.write_text(content)
    # Refused before the bench runs (no --new: it would otherwise run it).
    r = run_ssgi("bench", "--quick", "--out", str(tmp_path / "new.json"), "--compare", str(path))
    assert_bad_input(r, f"--compare {path}", fragment)
    assert not (tmp_path / "new.json").exists()


def test_a_ratio_that_rose_because_ssao_got_faster_is_shown_and_does_not_fail(two_runs, tmp_path):
    _, old, _, _ = two_runs
    base = json.loads(old.read_text())
    # a known 5 % spread: the measured ratios of a loaded machine can spread too far for x3
    # to stand out of them (a CI run had 4 samples for which x3.00 was "within noise")
    ratios = base["ssdo_over_ssao"]["ratios"]
    base["ssdo_over_ssao"]["ratios"] = _fixed(ratios, ratios["median"], 0.05)
    risen = json.loads(json.dumps(base))
    risen["ssdo_over_ssao"]["ratios"] = _scaled(base["ssdo_over_ssao"]["ratios"], 3.0)
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "base.json", base)),
                 "--new", str(_write(tmp_path / "risen.json", risen)), "--all")
    assert r.code == 0, (r.stdout, r.stderr)
    size = base["ssdo_over_ssao"]["size"]
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith(f"{size}px ssdo/ssao ratio"))
    assert row.rstrip().endswith("slower") and "x3.00" in row


def test_compare_needs_repeats_to_weigh(two_runs, tmp_path):
    """One repeat has no spread: every timing would be "no spread", a gate that cannot fail."""
    _, old, _, _ = two_runs
    r = run_ssgi("bench", "--quick", "--repeats", "1", "--compare", str(old),
                 "--out", str(tmp_path / "new.json"))
    assert_bad_input(r, "--compare", "--repeats >= 2", "got --repeats 1")
    assert not (tmp_path / "new.json").exists()


def test_runs_without_a_timing_in_common_are_bad_input(two_runs, tmp_path):
    _, old, _, _ = two_runs
    moved = json.loads(old.read_text())
    moved["pass_times"] = {str(int(k) * 8): v for k, v in moved["pass_times"].items()}
    moved["flip"]["sizes"] = {}
    moved["ssdo_over_ssao"]["size"] *= 8
    r = run_ssgi("bench", "--compare", str(old), "--new", str(_write(tmp_path / "big.json", moved)))
    assert_bad_input(r, "no timing in common")


def test_out_may_not_overwrite_the_run_it_is_compared_with(two_runs):
    _, old, _, _ = two_runs
    r = run_ssgi("bench", "--quick", "--out", str(old), "--compare", str(old))
    assert_bad_input(r, "--out")


def test_new_needs_compare(tmp_path):
    r = run_ssgi("bench", "--new", str(tmp_path / "x.json"))
    assert_bad_input(r, "--new NEW.json", "--compare OLD.json")


def test_new_of_another_kind_is_refused(two_runs, tmp_path):
    """The kind check of a live run holds for a saved one too (--new skipped it)."""
    _, old, _, _ = two_runs
    full = json.loads(old.read_text())
    full["quick"] = False
    r = run_ssgi("bench", "--compare", str(old), "--new", str(_write(tmp_path / "full.json", full)))
    assert_bad_input(r, "is a --quick bench and --new", "a full one: compare runs of the same kind")


def test_new_takes_no_sizes_or_variants(two_runs):
    _, old, new, _ = two_runs
    r = run_ssgi("bench", "--compare", str(old), "--new", str(new), "--size", "1920x1080")
    assert_bad_input(r, "--size and --variant", "with --new no bench runs")


def test_a_run_at_other_films_is_refused_before_the_run(two_runs, tmp_path):
    """The default quick films (64, 128) and a run asked for 48x32 share no per-pass timing."""
    _, old, _, _ = two_runs
    r = run_ssgi("bench", "--quick", "--repeats", "2", "--size", "48x32", "--compare", str(old),
                 "--out", str(tmp_path / "new.json"))
    assert_bad_input(r, "at sizes [64, 128]", "['48x32']", "compare runs of the same kind")
    assert not (tmp_path / "new.json").exists()


def test_a_square_size_given_as_such_still_compares_with_a_default_run(two_runs, tmp_path):
    """--size 128 writes the film as the default run did (128, rows "128"), so the two compare."""
    _, old, _, _ = two_runs
    new = tmp_path / "new.json"
    r = run_ssgi("bench", "--quick", "--repeats", "2", "--size", "128", "--compare", str(old),
                 "--out", str(new), "--json", "--all")
    assert r.code in (0, 1), r.stderr  # 1: a timing slower on this machine, by the rule
    data = json.loads(new.read_text())
    assert data["sizes"] == [128] and list(data["pass_times"]) == ["128"]
    compared = {t["timing"] for t in json.loads(r.stdout)["compare"]["timings"]}
    assert any(k.startswith("128px ssao pass") for k in compared), sorted(compared)[:5]


def _made_up(passes: dict[str, list[float]], unit: str = "ms") -> dict:
    """A bench result of one method's passes at 64 px, with these samples."""
    return {"machine": {"cpu": "X", "cores": 2, "gl_renderer": "Y"}, "quick": True,
            "sizes": [64], "pass_times": {"64": {"m": {"passes": {
                name: {"wall": spread(xs, unit)} for name, xs in passes.items()}}}}}


QUIET = [0.99, 1.0, 1.01, 0.995, 1.005]  # 1 % noise, five repeats


def test_an_outlier_repeat_invents_no_change_and_timings_keep_their_own_noise():
    """One 3x outlier repeat widens its own timing's noise: nothing is flagged there. A timing
    15 times noisier than the others moved by its own noise is not flagged either (the rule
    before this one floored every timing's noise to the run's median: it was)."""
    others = {f"p{i}": [10 * x for x in QUIET] for i in range(10)}
    noisy = [10 * x for x in (0.8, 0.95, 1.0, 1.1, 1.25)]
    old = _made_up({**others, "hit": [10 * x for x in QUIET[:4]] + [30.0], "noisy": noisy})
    new = _made_up({**others, "hit": [10 * x for x in QUIET],
                    "noisy": [x * 1.15 for x in noisy]})
    verdicts = {c.key: c.verdict for c in bc.compare(old, new)}
    assert set(verdicts.values()) == {"within noise"}
    # ... while a quiet timing 10 % slower is flagged
    slow = _made_up({**others, "hit": [11 * x for x in QUIET], "noisy": noisy})
    again = {c.key: c.verdict for c in bc.compare(_made_up({**others, "hit": others["p0"],
                                                             "noisy": noisy}), slow)}
    assert again.pop("64px m pass hit") == "slower"
    assert set(again.values()) == {"within noise"}


def test_more_repeats_see_a_smaller_change():
    """With the same noise, 3 repeats do not resolve a change of 12 % and 20 repeats do: the
    standard error and the t quantile shrink with the repeats (the first rule's band, the
    largest distance of a repeat, grew with them)."""
    rng = np.random.default_rng(7)

    def runs(n, factor):
        draws = {f"p{i}": list(10 * np.exp(rng.normal(0, 0.04, n))) for i in range(20)}
        moved = {k: [x * factor for x in v] for k, v in draws.items()}
        return _made_up(draws), _made_up(moved)

    few = bc.compare(*runs(3, 1.12))
    many = bc.compare(*runs(20, 1.12))
    assert sum(c.verdict == "slower" for c in many) > sum(c.verdict == "slower" for c in few)
    assert all(c.verdict == "slower" for c in many)


def test_units_that_convert_are_compared_and_the_rest_is_counted(tmp_path):

    old = _made_up({"a": [10 * x for x in QUIET], "b": [5 * x for x in QUIET],
                    "c": [2 * x for x in QUIET]})
    new = _made_up({"a": [10 * x for x in QUIET], "b": [5 * x for x in QUIET],
                    "d": [2 * x for x in QUIET]})
    new["pass_times"]["64"]["m"]["passes"]["a"]["wall"] = spread([0.010 * x for x in QUIET], "s")
    # ... the same times, in seconds
    changes = {c.key: c for c in bc.compare(old, new)}
    assert changes["64px m pass a"].verdict == "within noise"
    assert changes["64px m pass a"].new["median"] == pytest.approx(10.0)
    missing = bc.unmatched(old, new)
    assert missing.only_old == ["64px m pass c"] and missing.only_new == ["64px m pass d"]
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                 "--new", str(_write(tmp_path / "new.json", new)), "--all")
    assert r.code == 0, r.stderr
    assert "not compared: 1 only in OLD, 1 only in NEW" in r.stdout
    assert any(ln.startswith("64px m pass c") and ln.rstrip().endswith("only in OLD")
               for ln in r.stdout.splitlines())


def test_a_row_of_another_scene_or_other_settings_is_not_compared(tmp_path):
    """A commit that changed the bench's settings (SSAO at 64 samples, 3x the time) had read as
    "1 slower" (exit 1), and one that changed its scene was compared without a word."""
    old = _made_up({"ao": [10 * x for x in QUIET], "blur": [2 * x for x in QUIET]})
    old["pass_times"]["64"]["m"].update(scene="cornell", settings={"ssao": {"samples": 16}})
    for change in ({"settings": {"ssao": {"samples": 64}}}, {"scene": "mirror-floor"}):
        new = copy.deepcopy(old)
        new["pass_times"]["64"]["m"].update(change)
        new["pass_times"]["64"]["m"]["passes"]["ao"]["wall"] = _scaled(
            new["pass_times"]["64"]["m"]["passes"]["ao"]["wall"], 3.0)
        with pytest.raises(Exception, match="no timing in common"):
            bc.compare(old, new)  # every timing of the row measured something else
        assert bc.unmatched(old, new).other_rows == ["64px m pass ao", "64px m pass blur"]
        new["pass_times"]["64"]["n"] = copy.deepcopy(old["pass_times"]["64"]["m"])
        old2 = copy.deepcopy(old)
        old2["pass_times"]["64"]["n"] = copy.deepcopy(old["pass_times"]["64"]["m"])
        r = run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old2)),
                     "--new", str(_write(tmp_path / "new.json", new)), "--all")
        assert r.code == 0, (r.stdout, r.stderr)
        assert "not compared: 2 of another scene or other settings" in r.stdout, r.stdout
        assert any(ln.startswith("64px m pass ao") and
                   ln.rstrip().endswith("another scene or other settings")
                   for ln in r.stdout.splitlines())


def test_a_median_that_is_not_its_samples_is_refused(tmp_path):
    """The table shows medians and the test weighs the samples: a doubled median alone had
    printed 23.55 -> 47.1 ms beside x1.00, within noise."""
    old = _made_up({"ao": [10 * x for x in QUIET]})
    new = copy.deepcopy(old)
    new["pass_times"]["64"]["m"]["passes"]["ao"]["wall"]["median"] *= 2
    assert_bad_input(run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                              "--new", str(_write(tmp_path / "new.json", new))),
                     "pass_times.64.m.passes.ao.wall: median 20.0 is not the median of its "
                     "samples (10.0)")


def test_a_timing_beyond_any_number_in_the_old_unit_is_bad_input(tmp_path):
    """1e306 s is finite and inf in ms: it had printed xinf xnan, and with --json ended in an
    internal error (exit 70). No timing is near MAX_TIMING, and any within it converts."""

    old = _made_up({"ao": [10 * x for x in QUIET]})
    new = copy.deepcopy(old)
    new["pass_times"]["64"]["m"]["passes"]["ao"]["wall"] = spread([1e306 * x for x in QUIET], "s")
    for extra in ((), ("--json",)):
        assert_bad_input(run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                                  "--new", str(_write(tmp_path / "new.json", new)), *extra),
                         "pass_times.64.m.passes.ao.wall.median must be 0 or a number in "
                         "[1e-12, 1e+12] s; got 1e+306")


@pytest.mark.parametrize("edit, fragment", [
    # 1e-300 ms against 1e300 ms: the ratio overflowed a float (exit 70)
    (lambda w: w.update(spread([1e300 * x for x in QUIET], "ms")),
     "wall.median must be 0 or a number in [1e-12, 1e+12] ms"),
    (lambda w: w.update(samples=[1e-300, *w["samples"][1:]]),
     "wall.samples must be 5 numbers, each 0 or in [1e-12, 1e+12]"),
    # a statistic the unit conversion reads had been multiplied as it was (a TypeError)
    (lambda w: w.update(min={}), "wall.min must be 0 or a number in [1e-12, 1e+12] ms; got {}"),
])
def test_a_timing_number_out_of_any_benchs_range_is_bad_input(tmp_path, edit, fragment):
    old = _made_up({"ao": [10 * x for x in QUIET]})
    new = copy.deepcopy(old)
    edit(new["pass_times"]["64"]["m"]["passes"]["ao"]["wall"])
    for extra in ((), ("--json",), ("--all",)):
        assert_bad_input(run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                                  "--new", str(_write(tmp_path / "new.json", new)), *extra),
                         "--new", fragment)


@pytest.mark.parametrize("text", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_a_number_no_json_holds_is_bad_input_wherever_it_is(tmp_path, text):
    """In the machine's record nothing else checks: --json had ended in an internal error when
    it wrote the NaN back."""
    old = _made_up({"ao": [10 * x for x in QUIET]})
    path = _write(tmp_path / "new.json", old)
    path.write_text(path.read_text().replace('"cores": 2', f'"cores": {text}'))
    assert_bad_input(run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                              "--new", str(path), "--json"), f"--new {path}", "is not JSON"
                     if text != "1e999" else "1e999 is beyond a float's range")


def test_a_noise_too_wide_to_tell_any_change_says_so_in_the_table(tmp_path):
    """Samples 1e-12 and 1e12 ms apart are within range; --all showed what change the test
    needs, and its exp had overflowed a float."""
    wide = [1e-12, 1e11, 1.0, 1e6, 1e-6]
    old, new = _made_up({"ao": wide}), _made_up({"ao": [x * 1.5 for x in wide]})
    r = run_ssgi("bench", "--compare", str(_write(tmp_path / "old.json", old)),
                 "--new", str(_write(tmp_path / "new.json", new)), "--all")
    assert r.code == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("64px m pass ao"))
    assert ">x1000" in row and "within noise" in row, row


def test_a_bench_of_another_kind_is_refused_before_the_run(two_runs, tmp_path):
    """A full bench compared with a --quick run shares no timing: said at once, not after the
    whole bench has run and written --out."""
    _, old, _, _ = two_runs
    full = json.loads(old.read_text())
    full["quick"], full["sizes"] = False, [512, 1024]
    path = _write(tmp_path / "full.json", full)
    r = run_ssgi("bench", "--quick", "--out", str(tmp_path / "new.json"), "--compare", str(path))
    assert_bad_input(r, f"--compare {path}", "a full bench at sizes [512, 1024]", "--quick")
    assert not (tmp_path / "new.json").exists()


def test_the_rules_simulation_runs_through_the_rule_itself():
    """reports.bench_noise, which gives the table in reports/bench_compare.py: identical runs
    flag nothing at 2 % noise here, and the slower timings are caught."""
    from reports import bench_noise

    rng = np.random.default_rng(3)
    r = bench_noise.case(rng, 0.02, 5, pairs=3, timings=20)
    assert r["false"] == 0.0 and r["20 %"] == 1.0
    r = bench_noise.case(rng, "mixed", 20, pairs=3, timings=20)
    assert r["false"] == 0.0 and r["20 %"] == 1.0
