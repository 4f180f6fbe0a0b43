"""The error budget's arithmetic: the terms telescope to the total, each is what it says."""
from __future__ import annotations

import numpy as np
import pytest

from reports import budget


def _img(rng, scale=1.0):
    return (rng.random((9, 7, 3)) * scale).astype(np.float32)


def test_terms_are_the_chain_differences_and_sum_to_the_total():
    rng = np.random.default_rng(1)
    area, centre, near = _img(rng), _img(rng), _img(rng, 0.8)
    off, hid, screen, out = _img(rng, 0.1), _img(rng, 0.1), _img(rng, 0.5), _img(rng, 0.5)
    start, links = budget.chain(area=area, centre=centre, near=near, offscreen=off, hidden=hid,
                                screen=screen)
    b = budget.budget(start, out, links, algorithm_floor=0.01)
    assert [t["name"] for t in b["terms"]] == list(budget.TERMS)
    f = lambda a: a.astype(np.float64)  # noqa: E731
    expect = {"footprint": f(centre) - f(area), "beyond_radius": f(near) - f(centre),
              "offscreen": -f(off), "hidden": -f(hid),
              "sender": f(screen) - (f(near) - f(off) - f(hid)),
              "algorithm": f(out) - f(screen)}
    for t in b["terms"]:
        assert t["mean"] == pytest.approx(expect[t["name"]].mean(), rel=1e-12, abs=1e-15)
        assert t["rmse"] == pytest.approx(np.sqrt((expect[t["name"]] ** 2).mean()), rel=1e-12)
    assert b["terms"][-1]["noise_floor"] == 0.01 and b["against"] == "area"
    assert b["total"]["mean"] == pytest.approx((f(out) - f(area)).mean(), rel=1e-12)
    assert b["sum_residual"] < 1e-12


def test_a_shorter_chain_without_the_footprint_or_blame():
    rng = np.random.default_rng(2)
    centre, out = _img(rng), _img(rng)
    start, links = budget.chain(area=None, centre=centre)
    b = budget.budget(start, out, links)
    assert [t["name"] for t in b["terms"]] == ["algorithm"] and b["against"] == "centre"
    assert b["terms"][0]["mean"] == pytest.approx(b["total"]["mean"], rel=1e-12)


def test_waterfall_has_a_bar_per_term_and_the_total():
    from reports.plots import waterfall_svg

    terms = [{"name": "footprint", "mean": 0.01}, {"name": "offscreen", "mean": -0.2},
             {"name": "algorithm", "mean": 0.05}]
    svg = waterfall_svg(terms, total=-0.14)
    assert svg.count("<rect") == 4 and "total" in svg and "+0.05" in svg and "-0.2" in svg


class _Layers:
    """A reference's layers as plain arrays (what groundtruth.Reference.layer returns)."""

    def __init__(self, rng, names):
        self.images = {n: _img(rng, 0.2) for n in names}

    def layer(self, name):
        return self.images[name]

    def variance(self, name):
        return self.images[name] * np.float32(1e-3)


def test_of_comparison_takes_each_term_from_its_own_layer():
    """Which stored layer feeds which term (a swapped or mis-named layer shows here; the
    telescoping sum alone would not)."""
    from renderer.registry import get as spec

    rng = np.random.default_rng(5)
    p = "indirect1.diffuse"
    names = [p] + [f"{p}.{x}" for x in ("near", "offscreen.near", "hidden.near", "visible.near",
                                         "screen.near")]
    centre, area = _Layers(rng, names), _Layers(rng, names)
    # Make the partition consistent: near = visible + offscreen + hidden (near parts).
    c = centre.images
    c[f"{p}.near"] = c[f"{p}.visible.near"] + c[f"{p}.offscreen.near"] + c[f"{p}.hidden.near"]
    out = _img(rng, 0.2)
    b, (screen, _) = budget.of_comparison(spec("ssdo"), centre, area, out)
    f = lambda n: c[n].astype(np.float64)  # noqa: E731
    means = {t["name"]: t["mean"] for t in b["terms"]}
    assert means["offscreen"] == pytest.approx(-f(f"{p}.offscreen.near").mean(), rel=1e-9)
    assert means["hidden"] == pytest.approx(-f(f"{p}.hidden.near").mean(), rel=1e-9)
    assert means["beyond_radius"] == pytest.approx((f(f"{p}.near") - f(p)).mean(), rel=1e-9)
    assert means["sender"] == pytest.approx((f(f"{p}.screen.near") - f(f"{p}.visible.near")).mean(),
                                            rel=1e-6)
    assert means["footprint"] == pytest.approx(
        (f(p) - area.images[p].astype(np.float64)).mean(), rel=1e-9)
    assert np.array_equal(screen, c[f"{p}.screen.near"])
    assert b["visible_residual"] <= budget.VISIBLE_TOLERANCE
    assert b["terms"][0]["noise_floor"] > 0 and b["screen_layer"] == f"{p}.screen.near"
    # A partition that does not add up is flagged
    c[f"{p}.near"] = c[f"{p}.near"] * np.float32(1.1)
    b, _ = budget.of_comparison(spec("ssdo"), centre, area, out)
    assert b["visible_residual"] > budget.VISIBLE_TOLERANCE


def test_a_method_without_a_blame_split_has_the_references_own_floor_on_its_algorithm_term():
    """AO and direct light: the algorithm term is the method against the reference itself, so
    its RMSE floor is the reference's (it had none: the report's column showed no floor)."""
    import metrics
    from renderer.registry import get as spec

    rng = np.random.default_rng(7)
    centre, area = _Layers(rng, ["ao"]), _Layers(rng, ["ao"])
    b, held = budget.of_comparison(spec("ssao"), centre, area, _img(rng, 0.2))
    assert held is None and [t["name"] for t in b["terms"]] == ["footprint", "algorithm"]
    own = metrics.noise_floor("rmse", centre.layer("ao"), centre.variance("ao"))
    assert b["terms"][-1]["noise_floor"] == pytest.approx(own, rel=1e-12) and own > 0
