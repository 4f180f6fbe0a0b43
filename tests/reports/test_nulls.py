"""The broken outputs every gate must fail, and how they are measured."""
from __future__ import annotations

import numpy as np

import metrics
from reports import nulls


def _image(h=6, w=10):
    return np.arange(h * w * 3, dtype=np.float32).reshape(h, w, 3) / (h * w * 3)


def test_shift_moves_the_image_diagonally_without_wrapping_around():
    img = _image()
    out = nulls.shifted(img, 4)
    assert np.array_equal(out[4:, 4:], img[:-4, :-4])
    assert np.array_equal(out[4:, :4], np.repeat(img[:-4, :1], 4, axis=1))  # the edges repeat
    assert np.array_equal(out[:4, 4:], np.repeat(img[:1, :-4], 4, axis=0))
    thin = _image(h=12, w=3)  # narrower than the shift: by what the film allows
    assert np.array_equal(nulls.shifted(thin, 4)[4:, 2:], thin[:-4, :1])
    assert np.array_equal(nulls.shifted(_image(1, 1), 4), _image(1, 1))


def test_null_outputs():
    img = _image()
    out = nulls.null_outputs(img)
    assert set(out) == {"black", "half", "double", "shifted"}
    assert not out["black"].any()
    assert np.array_equal(out["half"] * 2, img) and np.array_equal(out["double"], img * 2)
    off = nulls.null_outputs(img, off_value=1.0)["off"]
    assert (off == 1.0).all() and off.shape == img.shape


def test_measure_records_each_null_and_skips_those_equal_to_the_output():
    ref = _image() + 0.1
    out = ref * 0.9
    m = nulls.measure(out, ref, names=("rmse", "relmse", "flip_hdr", "mean_bias"), visible=ref,
                      visible_names=("rmse",))
    assert m["black"]["reference"] == {
        "rmse": metrics.rmse(ref, 0 * ref), "relmse": metrics.relmse(ref, 0 * ref),
        "mean_bias": -1.0}  # FLIP is not measured on broken outputs (its cost)
    assert abs(m["double"]["reference"]["mean_bias"] - 0.8) < 1e-6  # 2 x 0.9 of the reference
    assert m["half"]["visible"] == {"rmse": metrics.rmse(ref, out * np.float32(0.5))}
    black = nulls.measure(np.zeros_like(ref), ref, names=("rmse",), visible=None)
    assert black["black"] == black["half"] == black["double"] == black["shifted"] == \
        {"equals_output": True}


def test_required_nulls_by_metric():
    assert nulls.required("rmse") == {"black", "half", "double", "shifted", "off"}
    assert nulls.required("mean_bias") == {"black", "half", "double", "off"}
    assert nulls.required("flip_hdr") is None


def _complete(measured: dict) -> dict:
    """A record's nulls: those given, the rest of nulls.ALWAYS and SSAO's "off" equal to the
    output (a report lacking one fails the check:
    test_a_report_without_its_broken_outputs_fails_the_check)."""
    return {**{n: {"equals_output": True} for n in (*nulls.ALWAYS, "off")}, **measured}


def _rec(rmse, floor, nulls_rmse):
    m = metrics.MetricResult(name="rmse", value=rmse, params={}, noise_floor=floor,
                             mask_pixels=1, lower_is_better=True, signed=False).to_dict()
    return {"scene": "cornell", "method": "ssao", "metrics": [m], "visible": None,
            "nulls": _complete({k: {"reference": {"rmse": v}} for k, v in nulls_rmse.items()})}


def test_the_gate_fails_a_separable_broken_output_it_lets_through_and_names_blind_ones():
    from reports import thresholds

    loose = [thresholds.Bound("cornell", "ssao", "rmse", "test", max=1.0)]
    tight = [thresholds.Bound("cornell", "ssao", "rmse", "test", max=0.15)]
    rec = _rec(0.1, 0.001, {"black": 0.5, "shifted": 0.104, "half": 0.08})
    report = {"comparisons": [rec]}
    by = {o.message.split(" a ")[1].split(" output")[0]: o
          for o in thresholds.judge_nulls(loose, report)}
    assert not by["black"].passed and not by["black"].blind  # separably worse, let through
    assert by["shifted"].passed and by["shifted"].blind  # +4 %: inside 2 x 5 %
    assert by["half"].passed and by["half"].blind  # closer to the truth: no upper bound can
    by = {o.message.split(" a ")[1].split(" output")[0]: o
          for o in thresholds.judge_nulls(tight, report)}
    assert by["black"].passed and not by["black"].blind
    # mean_bias cannot see a shift: a shifted output is never required of it
    mb = metrics.MetricResult(name="mean_bias", value=0.01, params={}, noise_floor=0.0,
                              mask_pixels=1, lower_is_better=True, signed=True).to_dict()
    rec2 = {**rec, "metrics": [mb], "nulls": {"shifted": {"reference": {"mean_bias": 0.5}}}}
    assert not thresholds.distinguishable(rec2, "shifted", rec2["nulls"]["shifted"])


def _metric(name, value, floor, signed=False):
    return metrics.MetricResult(name=name, value=value, params={}, noise_floor=floor,
                                mask_pixels=1, lower_is_better=True, signed=signed).to_dict()


def test_a_bound_on_a_metric_blind_to_a_null_does_not_catch_it():
    """A shift moves mean_bias only by the edge rows the shifted output repeats: a mean_bias
    bound it happens to fail is not a catch, as distinguishable() does not count it either."""
    from reports import thresholds

    rec = {"scene": "cornell", "method": "ssao", "visible": None,
           "metrics": [_metric("mean_bias", 0.01, 0.0, signed=True)],
           "nulls": _complete({"shifted": {"reference": {"mean_bias": 0.5}}})}
    bound = [thresholds.Bound("cornell", "ssao", "mean_bias", "test", max=0.02)]
    [o] = thresholds.judge_nulls(bound, {"comparisons": [rec]})
    assert o.passed and o.blind and o.bound is None


def test_a_null_only_metrics_black_passes_can_see_is_blind():
    """The method as far from the truth as black by rmse: a bound there would pass black, so a
    double output that only rmse puts farther away cannot be failed by a bound propose writes."""
    from reports import thresholds

    rec = _rec(0.1, 0.001, {"black": 0.101, "double": 0.3})
    assert thresholds.black_error(rec, "reference", "rmse") == 0.101
    assert thresholds.distinguishable(rec, "double", rec["nulls"]["double"], black_too=False)
    assert not thresholds.distinguishable(rec, "double", rec["nulls"]["double"])
    by = {o.message.split(" a ")[1].split(" output")[0]: o
          for o in thresholds.judge_nulls([thresholds.Bound("cornell", "ssao", "rmse", "t",
                                                            max=0.2)], {"comparisons": [rec]})}
    assert by["double"].passed and not by["double"].blind  # a bound given by hand still may
    # The output is all black and so is the truth (SSDO on the furnace sphere): black is right.
    black_is_right = {**_rec(0.0, 0.0, {}), "nulls": {"black": {"equals_output": True},
                                                     "double": {"equals_output": True}}}
    assert thresholds.black_error(black_is_right, "reference", "rmse") is None
    # The output is all black and the truth is not (a user's method that writes 0): black is
    # the method's own error, so no bound above it can fail black.
    black_output = {**rec, "nulls": {"black": {"equals_output": True},
                                     "double": {"reference": {"rmse": 0.3}}}}
    assert thresholds.black_error(black_output, "reference", "rmse") == 0.1
    assert not thresholds.distinguishable(black_output, "double", black_output["nulls"]["double"])


def test_propose_gives_an_all_black_method_no_bound_and_keeps_the_black_truths():
    import tomllib

    from reports.propose import propose

    black = {**_rec(0.9589, 0.001, {}), "method": "my-black"}
    black["nulls"] = {n: {"equals_output": True} for n in black["nulls"]}
    text = propose({"comparisons": [black]}, source="test")
    assert tomllib.loads(text).get("bound", []) == []
    assert "my-black rmse: measured 0.9589, bound 1.198, an all-black output 0.9589" in text
    zero = {**_rec(0.0, 0.0, {}), "scene": "furnace", "method": "ssdo"}
    zero["nulls"] = {n: {"equals_output": True} for n in zero["nulls"]}
    [kept] = tomllib.loads(propose({"comparisons": [zero]}, source="test"))["bound"]
    assert kept["max"] == 9.99e-07  # what a method that must give exactly 0 may add


def test_propose_keeps_its_room_from_a_broken_output_just_above_the_bound():
    """grazing's SSR relMSE: measured + 25 % landed 0.3 % below the all-black output, and the
    bound was kept there; it is now halfway, with room on both sides."""
    import tomllib

    from reports.propose import propose

    rec = _rec(0.1, 0.0001, {"black": 0.126, "double": 0.5})
    [kept] = tomllib.loads(propose({"comparisons": [rec]}, source="test"))["bound"]
    assert kept["max"] == 0.113  # 0.1 + (0.126 - 0.1) / 2, rounded down
    assert "halfway to the black output's 0.126" in kept["reason"]


def test_propose_leaves_out_a_bound_an_all_black_output_passes():
    from reports import thresholds
    from reports.propose import propose

    rec = {"scene": "cornell", "method": "ssao", "visible": None,
           "metrics": [_metric("rmse", 0.1, 0.001), _metric("relmse", 0.2, 0.001)],
           "nulls": _complete({"black": {"reference": {"rmse": 0.11, "relmse": 0.9}},
                               "double": {"reference": {"rmse": 0.3, "relmse": 0.5}}})}
    text = propose({"comparisons": [rec]}, source="test")
    assert "#   cornell ssao rmse: measured 0.1, bound 0.125, an all-black output 0.11\n" in text
    import tomllib

    [kept] = tomllib.loads(text)["bound"]
    assert kept["metric"] == "relmse" and kept["max"] == 0.25  # measured + 25 %
    assert "bound = measured + the largest of 25%, 3 floors and 1e-06" in kept["reason"]
    b = thresholds.Bound("cornell", "ssao", "relmse", "t", max=kept["max"])
    assert all(o.passed and not o.blind
               for o in thresholds.judge_nulls([b], {"comparisons": [rec]}))


def test_a_report_without_its_broken_outputs_fails_the_check():
    """Not measured is not blind: a comparison missing a broken output, or a value of one that
    a bound needs, fails; before, both passed as blind (0 of 336 caught, exit 0)."""
    from reports import thresholds

    bound = [thresholds.Bound("cornell", "ssao", "rmse", "test", max=0.15)]
    whole = _rec(0.1, 0.001, {"black": 0.5, "half": 0.3, "double": 0.4, "shifted": 0.2})
    assert all(o.passed and not o.blind
               for o in thresholds.judge_nulls(bound, {"comparisons": [whole]}))
    for name in ("double", "off"):  # off: SSAO's effect switched off, required of it
        lacking = {**whole, "nulls": {k: v for k, v in whole["nulls"].items() if k != name}}
        [o] = [o for o in thresholds.judge_nulls(bound, {"comparisons": [lacking]})
               if not o.passed]
        assert f"has no {name} output" in o.message
    empty = {**whole, "nulls": {k: {"reference": {}} for k in whole["nulls"]}}
    failed = [o for o in thresholds.judge_nulls(bound, {"comparisons": [empty]}) if not o.passed]
    assert len(failed) == 5 and all("has no rmse of the" in o.message for o in failed)


def test_a_bound_failing_an_output_its_metric_cannot_separate_catches_nothing():
    """env-sky SSDO's mean bias -0.899: halfway to black's 1 is 0.9496, exactly a half output's
    |-0.9497| rounded; the bound fails the half output by its last digit, which is no catch."""
    from reports import thresholds

    rec = {"scene": "cornell", "method": "ssao", "visible": None,
           "metrics": [_metric("mean_bias", -0.8994, 1e-5, signed=True)],
           "nulls": _complete({"black": {"reference": {"mean_bias": -1.0}},
                               "half": {"reference": {"mean_bias": -0.9497}}})}
    bound = [thresholds.Bound("cornell", "ssao", "mean_bias", "test", max=0.9496)]
    by = {o.message.split(" a ")[1].split(" output")[0]: o
          for o in thresholds.judge_nulls(bound, {"comparisons": [rec]})}
    assert by["black"].passed and not by["black"].blind  # 1 against 0.899: separable
    assert by["half"].passed and by["half"].blind and by["half"].bound is None


def test_propose_takes_a_signed_metric_by_its_name_not_the_records_flag():
    """A report may leave out `signed`; mean_bias's bound is on |value| all the same (on the
    raw value it was below the method's own, so the method failed it: ao-corner SSDO's -0.9076
    gave a bound of 2.8e-5)."""
    import tomllib

    from reports.propose import propose

    m = _metric("mean_bias", -0.2, 1e-4, signed=True)
    m.pop("signed", None)
    rec = {"scene": "cornell", "method": "ssao", "visible": None, "metrics": [m],
           "nulls": _complete({"black": {"reference": {"mean_bias": -1.0}}})}
    [kept] = tomllib.loads(propose({"comparisons": [rec]}, source="test"))["bound"]
    assert kept["max"] == 0.25  # |-0.2| + 25 %


def test_a_failed_comparison_fails_its_bounds_whatever_numbers_it_kept():
    """NaN at a knob value fails a comparison and keeps its own numbers: `ssgi check` had
    judged its bounds on them and passed it (exit 0, and a passed JUnit case)."""
    from reports import thresholds

    rec = {**_rec(0.1, 0.001, {"black": 0.5}), "error": "at its knob's value samples = 4: NaN"}
    bound = thresholds.Bound("cornell", "ssao", "rmse", "test", max=1.0)
    [o] = thresholds.judge([bound], {"comparisons": [rec]})
    assert not o.passed and "the comparison failed (at its knob's value samples = 4" in o.message
