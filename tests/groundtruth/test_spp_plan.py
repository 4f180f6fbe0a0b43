"""The library's sample plan (groundtruth/spp_plan.py): its file's rules, and where it applies.

What the plan claims of the gate (bounds keep their margins, broken outputs are judged as with
the defaults) is checked on the gate's own report in tests/reports/test_spp_plan_gate.py."""
from __future__ import annotations

import shutil

import pytest

import scenes
from groundtruth import spp_plan
from groundtruth.render import DEFAULT_PASSES, DEFAULT_SPP, rendered_spp, settings


def test_the_shipped_plan_reads_and_each_entry_says_why():
    plan = spp_plan.shipped()  # parse() enforces the rules an entry must keep
    assert plan, "the shipped plan is empty: nothing would take fewer samples"
    for e in plan.values():
        assert "gated bound" in e.reason and "broken output" in e.reason, e.reason


def test_the_plan_is_for_the_footprint_the_comparisons_use():
    from reports.compare import FOOTPRINT

    assert spp_plan.PLAN_FOOTPRINT == FOOTPRINT


def _entry(**kw) -> str:
    e = {"scene": '"cornell"', "component": '"direct"', "spp": "64", "reason": '"why"', **kw}
    return "".join(f"{k} = {v}\n" for k, v in e.items() if v is not None)


@pytest.mark.parametrize("text, words", [
    ("version = 2\n", "version must be 1; got 2"),
    ("version = 1\n[[reference]]\n" + _entry(scene='"kitchen"'),
     "scene must be a built-in scene; got 'kitchen'"),
    ("version = 1\n[[reference]]\n" + _entry(scene="[1]"), "scene must be a built-in scene; got [1]"),
    ("version = 1\n[[reference]]\n" + _entry(component='"glossy"'),
     "component must be one of full, direct, ao, indirect1, env; got 'glossy'"),
    ("version = 1\n[[reference]]\n" + _entry(spp="256"), "got 256"),       # the default itself
    ("version = 1\n[[reference]]\n" + _entry(spp="32"), "8 or more per pass (128, 64); got 32"),
    ("version = 1\n[[reference]]\n" + _entry(spp="100"), "got 100"),
    ("version = 1\n[[reference]]\n" + _entry(spp="64.0"), "got 64.0"),
    ("version = 1\n[[reference]]\n" + _entry(reason='" "'),
     "every entry states its reason; got ' '"),
    ("version = 1\n[[references]]\n" + _entry(),
     "version and [[reference]] entries only; got references"),
    ("version = 1\nreference = [1]\n", "exactly scene, component, spp and reason; got 1"),
    ("version = 1\nreference = 1\n", "reference must be an array of tables"),
    ("version = 1\n[[reference]]\n" + _entry(reason=None),
     "exactly scene, component, spp and reason; got component, scene, spp"),
    ("version = 1\n[[reference]]\n" + _entry() + "[[reference]]\n" + _entry(),
     "cornell direct is listed twice"),
    ("version = 1\n[[reference]\n", "not valid TOML"),
])
def test_a_plan_that_breaks_a_rule_is_refused_naming_it(text, words):
    with pytest.raises(spp_plan.PlanError) as info:
        spp_plan.parse(text, "plan.toml")
    assert words in str(info.value) and str(info.value).startswith("plan.toml")


def _standalone_entry():
    """A plan entry whose scene file stands alone (no meshes or textures beside it)."""
    return next((k, e) for k, e in sorted(spp_plan.shipped().items())
                if "filename" not in scenes.load(k[0]).source.path.read_text())


def _default(loaded, component, passes: int = DEFAULT_PASSES) -> tuple[int, str]:
    return rendered_spp(loaded, DEFAULT_SPP[component], passes), spp_plan.FROM_DEFAULT


def test_the_plan_applies_only_where_it_was_measured(tmp_path):
    (scene, component), entry = _standalone_entry()
    loaded = scenes.load(scene)
    planned = settings(loaded, component, footprint="centre")
    assert (planned.spp, planned.spp_from) == (rendered_spp(loaded, entry.spp), spp_plan.FROM_PLAN)
    plain = _default(loaded, component)
    # not at another film size (the floors it rests on were measured at the library's)
    small = scenes.load(scene, resolution=(32, 32))
    s = settings(small, component, footprint="centre")
    assert (s.spp, s.spp_from) == plain
    # not for the box-filtered reference (the budget's), nor the default footprint (area)
    for fp in ("area", None):
        s = settings(loaded, component, footprint=fp)
        assert (s.spp, s.spp_from) == plain, fp
    # not with other passes: at 64 spp, 16 passes would be 4 samples per pass
    s = settings(loaded, component, footprint="centre", passes=16)
    assert (s.spp, s.spp_from) == _default(loaded, component, passes=16)
    # an explicit count wins, and says so
    s = settings(loaded, component, spp=entry.spp * 2, footprint="centre")
    assert (s.spp, s.spp_from) == (rendered_spp(loaded, entry.spp * 2), spp_plan.FROM_GIVEN)
    # a file with the same name and content is not the library's scene
    mine = tmp_path / f"{scene}.xml"
    shutil.copy(loaded.source.path, mine)
    user = scenes.load(mine)
    assert user.source.info is None
    s = settings(user, component, footprint="centre")
    assert (s.spp, s.spp_from) == _default(user, component)


def test_the_plan_is_for_the_scene_s_own_radius():
    (scene, component), entry = next((k, e) for k, e in sorted(spp_plan.shipped().items())
                                     if k[1] in ("ao", "indirect1"))
    loaded = scenes.load(scene)
    own = settings(loaded, component, footprint="centre")
    assert own.spp == rendered_spp(loaded, entry.spp)
    same = settings(loaded, component, footprint="centre",
                    method_params={"radius": own.params["radius"]})
    assert same.spp == own.spp
    other = settings(loaded, component, footprint="centre",
                     method_params={"radius": own.params["radius"] * 2})
    assert (other.spp, other.spp_from) == _default(loaded, component)


def test_the_plan_is_for_the_default_parameters_only():
    plan = spp_plan.shipped()
    name, values = next((s.name, s.series) for s in scenes.registry.SCENES
                        if s.series and any(k[0] == s.name for k in plan))
    component = next(c for s, c in sorted(plan) if s == name)
    param, series = next(iter(values.items()))
    swept = scenes.load(name, parameters={param: str(series[-1])})
    s = settings(swept, component, footprint="centre")
    assert (s.spp, s.spp_from) == _default(swept, component)
