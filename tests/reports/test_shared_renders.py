"""A report renders the same work once: ``ssdo-do`` reads the ``ssdo`` render (one pass, the same
settings, two outputs), while methods whose passes differ (the linear march and the min-Z walk,
which share a pass name) never share, nor do other settings or repeats."""
import numpy as np
import pytest

import scenes
from reports import renders


@pytest.fixture()
def fresh():
    renders.forget()
    yield
    renders.forget()


def test_the_same_work_is_rendered_once(fresh):
    data = scenes.load("furnace", resolution=(24, 24)).data
    a, of_a = renders.render(data, "ssdo", repeats=1, warmup=0, lighting=False)
    b, of_b = renders.render(data, "ssdo-do", repeats=1, warmup=0, lighting=False)
    assert b is a and (of_a, of_b) == ("ssdo", "ssdo")
    with pytest.raises(ValueError):
        b.outputs["environment_visible"][0, 0, 0] = 1.0  # shared: read-only
    other, _ = renders.render(data, "ssdo-do", {"samples": 4}, repeats=1, warmup=0,
                              lighting=False)
    more, _ = renders.render(data, "ssdo", repeats=2, warmup=0, lighting=False)
    assert other is not a and more is not a
    # another scene object of the same file is another scene to the memo
    again = scenes.load("furnace", resolution=(24, 24)).data
    c, _ = renders.render(again, "ssdo", repeats=1, warmup=0, lighting=False)
    assert c is not a and np.array_equal(c.outputs["indirect_diffuse"],
                                          a.outputs["indirect_diffuse"])


def test_passes_of_one_name_but_other_builds_are_not_shared(fresh):
    data = scenes.load("mirror-floor", resolution=(32, 24)).data
    linear, of_linear = renders.render(data, "ssr-linear", repeats=1, warmup=0, lighting=False)
    walk, of_walk = renders.render(data, "ssr-hiz", repeats=1, warmup=0, lighting=False)
    assert walk is not linear and (of_linear, of_walk) == ("ssr-linear", "ssr-hiz")
    assert "ssr-hiz" in walk.timings and "ssr-linear" in linear.timings


def test_kept_renders_stay_under_their_byte_budget(fresh, monkeypatch):
    data = scenes.load("furnace", resolution=(24, 24)).data
    one, _ = renders.render(data, "ssdo", repeats=1, warmup=0, lighting=False)
    size = sum(image.nbytes for image in one.outputs.values())
    monkeypatch.setattr(renders, "KEEP_BYTES", 2 * size)  # room for two
    for samples in (4, 8, 12):
        renders.render(data, "ssdo", {"samples": samples}, repeats=1, warmup=0, lighting=False)
    assert len(renders._kept) == 2
    again, _ = renders.render(data, "ssdo", repeats=1, warmup=0, lighting=False)
    assert again is not one  # the first was let go to stay within the budget
