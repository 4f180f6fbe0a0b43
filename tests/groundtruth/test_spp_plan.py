"""The library's sample plan (groundtruth/spp_plan.py): its file's rules, and where it applies.

What the plan claims of the gate (bounds keep their margins, broken outputs are judged as with
the defaults) is checked on the gate's own report in tests/reports/test_spp_plan_gate.py."""
from __future__ import annotations

import shutil

import pytest

import scenes
from groundtruth import spp_plan
from groundtruth.render import DEFAULT_PASSES, DEFAULT_SPP, settings


def test_the_shipped_plan_keeps_its_own_rules():
    plan = spp_plan.shipped()
    assert plan, "the shipped plan is empty: nothing would take fewer samples"
    for (scene, component), e in plan.items():
        assert e.spp < DEFAULT_SPP[component]
        assert e.spp in spp_plan.allowed_spp(component)
        assert e.spp // DEFAULT_PASSES >= spp_plan.MIN_SPP_PER_PASS
        assert DEFAULT_SPP[component] // e.spp <= 2 ** spp_plan.MAX_HALVINGS
        assert "gated bound" in e.reason and "broken output" in e.reason


def _entry(**kw) -> str:
    e = {"scene": '"cornell"', "component": '"direct"', "spp": "64", "reason": '"why"', **kw}
    return "".join(f"{k} = {v}\n" for k, v in e.items() if v is not None)


@pytest.mark.parametrize("text, words", [
    ("version = 2\n", "version must be 1; got 2"),
    ("version = 1\n[[reference]]\n" + _entry(scene='"kitchen"'),
     "scene must be a built-in scene; got 'kitchen'"),
    ("version = 1\n[[reference]]\n" + _entry(component='"glossy"'),
     "component must be one of full, direct, ao, indirect1, env; got 'glossy'"),
    ("version = 1\n[[reference]]\n" + _entry(spp="256"), "got 256"),       # the default itself
    ("version = 1\n[[reference]]\n" + _entry(spp="32"), "8 or more per pass (128, 64); got 32"),
    ("version = 1\n[[reference]]\n" + _entry(spp="100"), "got 100"),
    ("version = 1\n[[reference]]\n" + _entry(reason='" "'), "every entry states its reason"),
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


def test_the_plan_applies_only_where_it_was_measured(tmp_path):
    # an entry whose scene file stands alone (no meshes or textures beside it), to copy below
    (scene, component), entry = next(
        (k, e) for k, e in sorted(spp_plan.shipped().items())
        if "filename" not in scenes.load(k[0]).source.path.read_text())
    loaded = scenes.load(scene)
    base = DEFAULT_SPP[component]
    assert settings(loaded, component, footprint="centre").spp == entry.spp
    assert spp_plan.spp_from(loaded, component, "centre", None) == spp_plan.FROM_PLAN
    # at another film size too: the floors it rests on are per-pixel
    small = scenes.load(scene, resolution=(32, 32))
    assert settings(small, component, footprint="centre").spp == entry.spp
    # not for the box-filtered reference (the budget's), nor the default footprint (area)
    assert settings(loaded, component, footprint="area").spp == base
    assert settings(loaded, component).spp == base
    # --spp wins, and the record says so
    assert settings(loaded, component, spp=base, footprint="centre").spp == base
    assert spp_plan.spp_from(loaded, component, "centre", base) == spp_plan.FROM_GIVEN
    # a file with the same name and content is not the library's scene
    mine = tmp_path / f"{scene}.xml"
    shutil.copy(loaded.source.path, mine)
    user = scenes.load(mine)
    assert user.source.info is None
    assert settings(user, component, footprint="centre").spp == base
    assert spp_plan.spp_from(user, component, "centre", None) == spp_plan.FROM_DEFAULT


def test_the_plan_is_for_the_default_parameters_only():
    plan = spp_plan.shipped()
    name, values = next((s.name, s.series) for s in scenes.registry.SCENES
                        if s.series and any(k[0] == s.name for k in plan))
    component = next(c for s, c in sorted(plan) if s == name)
    param, series = next(iter(values.items()))
    swept = scenes.load(name, parameters={param: str(series[-1])})
    assert settings(swept, component, footprint="centre").spp == DEFAULT_SPP[component]
    assert spp_plan.spp_from(swept, component, "centre", None) == spp_plan.FROM_DEFAULT
