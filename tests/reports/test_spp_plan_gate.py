"""The library's sample plan, held to its claims on the report the shipped gate judges (the one
CI makes): the planned references were rendered at their counts and say so, every gated bound
on them keeps its margin and every broken output its judgement at those counts, and the plan
proposed from that report is the shipped one."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from groundtruth import spp_plan
from groundtruth.render import DEFAULT_SPP, rendered_spp
from reports import spp_plan as proposer
from reports.budget import footprint_spp
from tests.helpers import REPO, CliResult, assert_bad_input
from tests.reports.gate_report import gate_report


@pytest.fixture(scope="module")
def gate(tmp_path_factory):
    return gate_report(tmp_path_factory.mktemp("spp-plan-gate"))[1]


def test_each_reference_has_its_planned_count_and_says_where_it_came_from(gate):
    import scenes

    plan = spp_plan.shipped()
    read = set()
    loaded = {}

    def rendered(scene, spp):  # what the product renders for spp asked
        ld = loaded[scene] if scene in loaded else loaded.setdefault(scene, scenes.load(scene))
        return rendered_spp(ld, spp)

    for c in gate["comparisons"]:
        ref = c["reference"]
        key = (c["scene"], ref["component"])
        assert ref["footprint"] == "centre"
        if key in plan:
            assert (ref["spp"], ref["spp_from"]) == (rendered(c["scene"], plan[key].spp),
                                                     spp_plan.FROM_PLAN), key
            read.add(key)
        else:
            assert (ref["spp"], ref["spp_from"]) == (
                rendered(c["scene"], DEFAULT_SPP[ref["component"]]), spp_plan.FROM_DEFAULT), key
        # the budget's box-filtered reference keeps its share of the default
        area = (c.get("budget") or {}).get("area_reference")
        if area:
            assert area["spp"] == rendered(c["scene"], footprint_spp(ref["component"], None)), key
    assert read == set(plan), "a plan entry no comparison of the library reads"


def test_at_the_planned_counts_every_bound_keeps_its_margin_and_every_judgement(gate):
    records, spp, bounds = proposer.references(gate, proposer.DEFAULT_THRESHOLDS)
    plan = spp_plan.shipped()
    assert set(plan) <= set(records)
    for key in plan:
        for label, _, value, floor in bounds.get(key, []):
            share = proposer.margin_share(value, floor)
            assert share <= 1.0, (key, label, value, floor, share)
        for rec in records[key]:
            assert proposer.judgements_kept(rec, 1.0), (key, rec["method"])


def test_the_plan_proposed_from_the_gate_report_is_the_shipped_one(gate):
    proposed = spp_plan.parse(proposer.propose(gate, proposer.DEFAULT_THRESHOLDS, "the gate"))
    assert {k: e.spp for k, e in proposed.items()} == \
        {k: e.spp for k, e in spp_plan.shipped().items()}


def test_records_a_default_report_would_not_make_are_not_measured(gate):
    import copy

    from reports.thresholds import _builtin_hash, is_builtin

    records, _, _ = proposer.references(gate, proposer.DEFAULT_THRESHOLDS)
    key = next(iter(sorted(spp_plan.shipped())))
    for change in ({"resolution": [32, 32]}, {"reference_spp_from": spp_plan.FROM_GIVEN}):
        report = copy.deepcopy(gate)
        for c in report["comparisons"]:
            if (c["scene"], c["reference"]["component"]) == key:
                if "resolution" in change:  # with its film's content hash: still the library's
                    c["resolution"] = change["resolution"]
                    c["scene_hash"] = _builtin_hash(c["scene"], (32, 32))
                else:
                    c["reference"]["spp_from"] = change["reference_spp_from"]
        assert all(is_builtin(c) for c in report["comparisons"])
        kept, _, _ = proposer.references(report, proposer.DEFAULT_THRESHOLDS)
        assert key not in kept and set(kept) == set(records) - {key}, change
    old = copy.deepcopy(gate)
    for c in old["comparisons"]:
        del c["reference"]["spp_from"]
    with pytest.raises(proposer.ReportError, match="made before the sample plan"):
        proposer.references(old, proposer.DEFAULT_THRESHOLDS)


def test_a_count_whose_grown_floors_break_a_margin_or_a_judgement_is_refused():
    # margin: 3 floors against 25 % of the value less one floor
    assert proposer.margin_share(1.0, 0.06) == pytest.approx(0.18 / 0.235)
    assert proposer.margin_share(1.0, 0.06 * 2 ** 0.5) > 1.0  # half the samples: no longer
    rec = {"metrics": [{"name": "rmse", "value": 0.10, "noise_floor": 0.004}],
           "nulls": {"half": {"reference": {"rmse": 0.15}}}}
    # 0.15 is separable from 0.10 (2 x max(5 %, 3 floors) = 0.024 < 0.05) ...
    assert proposer.judgements_kept(rec, 1.0)
    # ... and no longer with floors 4x as large (2 x 3 x 0.016 = 0.096 > 0.05)
    assert not proposer.judgements_kept(rec, 4.0)


def test_a_cut_grows_the_floors_at_least_as_the_library_sampler_s_were_measured_to():
    from scenes.registry import LIBRARY_SAMPLER

    # multijitter's variance grew by 2.1-3.2x per halving (reports.sampler_gain): its noise is
    # grown by 2 per halving (variance 4x); given back, it shrinks by sqrt(2) only
    assert spp_plan.noise_scale(LIBRARY_SAMPLER, 2048, 512) == pytest.approx(4.0)
    assert spp_plan.noise_scale(LIBRARY_SAMPLER, 2048, 1024) ** 2 > 3.2
    assert spp_plan.noise_scale(LIBRARY_SAMPLER, 512, 2048) == pytest.approx(0.5)
    assert spp_plan.noise_scale("independent", 2048, 512) == pytest.approx(2.0)
    # a floor grows with the noise as its metric does: relMSE's as the variance
    assert proposer.grown_floor("rmse", 0.01, 2.0) == pytest.approx(0.02)
    assert proposer.grown_floor("mean_bias", 0.01, 2.0) == pytest.approx(0.02)
    assert proposer.grown_floor("relmse", 0.01, 2.0) == pytest.approx(0.04)


def _plan_cli(*args: str) -> CliResult:
    p = subprocess.run([sys.executable, "-m", "reports.spp_plan", *args], capture_output=True,
                       text=True, cwd=REPO)
    return CliResult(p.returncode, p.stdout, p.stderr)


def test_a_missing_or_foreign_report_and_an_unwritable_out_are_bad_input(tmp_path):
    assert_bad_input(_plan_cli("--report", str(tmp_path / "none.json")),
                     "report", "none.json does not exist")
    foreign = tmp_path / "other.json"
    foreign.write_text("{}")
    assert_bad_input(_plan_cli("--report", str(foreign)), "is not an ssgi report")
    assert_bad_input(_plan_cli("--report", str(foreign), "--out", str(tmp_path)),
                     "is not an ssgi report")  # the report is judged before anything is written


def test_a_plan_written_to_a_folder_is_bad_input_and_leaves_it_as_it_was(gate, tmp_path):
    from scenes import atomic

    report = tmp_path / "report.json"
    atomic.write_text(report, json.dumps(gate))
    (tmp_path / "out").mkdir()
    r = _plan_cli("--report", str(report), "--out", str(tmp_path / "out"))
    assert_bad_input(r, "cannot write", "it is a directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "report.json"]
    ok = _plan_cli("--report", str(report), "--out", str(tmp_path / "plan.toml"))
    assert ok.code == 0, ok.stderr
    assert spp_plan.parse((tmp_path / "plan.toml").read_text()).keys() == spp_plan.shipped().keys()
