"""The error budget: each term is the difference of the layers it names.

The terms telescope, so they add up to the total for any images at all; a test of that sum
could not fail. What can be wrong is which layer feeds which term, and a reference whose
layers do not partition (its visible layer is not near - offscreen - hidden): these tests
check each term against its own layers, per kind of chain, and that such a reference fails."""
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


def test_a_shorter_chain_without_the_footprint_or_blame():
    rng = np.random.default_rng(2)
    centre, out = _img(rng), _img(rng)
    start, links = budget.chain(area=None, centre=centre)
    b = budget.budget(start, out, links)
    assert [t["name"] for t in b["terms"]] == ["algorithm"] and b["against"] == "centre"
    d = out.astype(np.float64) - centre.astype(np.float64)
    assert b["terms"][0]["mean"] == pytest.approx(d.mean(), rel=1e-12)
    assert b["terms"][0]["rmse"] == pytest.approx(np.sqrt((d ** 2).mean()), rel=1e-12)


def test_a_black_reference_and_output_with_lit_links_closes_within_rounding():
    """Reference and output black, the layers between them not: the total and the start are 0,
    and the terms' rounding (1e-16) over a 1e-30 floor had read as a residual of 1e14."""
    rng = np.random.default_rng(1)
    black = np.zeros((4, 4, 3), np.float32)
    start, links = budget.chain(area=None, centre=black, near=_img(rng)[:4, :4],
                                offscreen=_img(rng)[:4, :4], hidden=_img(rng)[:4, :4],
                                screen=_img(rng)[:4, :4])
    b = budget.budget(start, black, links)
    assert b["total"]["mean"] == 0.0 and max(abs(t["mean"]) for t in b["terms"]) > 0.1
    assert b["sum_residual"] <= budget.SUM_TOLERANCE, b["sum_residual"]


def test_waterfall_has_a_bar_per_term_and_the_total():
    from reports.plots import waterfall_svg

    terms = [{"name": "footprint", "mean": 0.01}, {"name": "offscreen", "mean": -0.2},
             {"name": "algorithm", "mean": 0.05}]
    svg = waterfall_svg(terms, total=-0.14)
    assert svg.count("<rect") == 4 and "total" in svg and "+0.05" in svg and "-0.2" in svg


def test_shares_are_shown_only_where_the_terms_do_not_cancel():
    """env-sky's SSAO: footprint -0.00157 and algorithm +0.00181 leave a total of +2.4e-4, and
    the page showed them as -656 % and +756 % of it."""
    from reports.views import _budget_view

    def budget(*means):
        terms = [{"name": n, "mean": m, "rmse": abs(m)}
                 for n, m in zip(("footprint", "algorithm"), means)]
        return {"terms": terms, "total": {"mean": sum(means), "rmse": 0.1}}

    cancelling = _budget_view(budget(-0.001566, 0.001805))
    assert cancelling["budget_cells"]["footprint"] == "-0.001566"
    assert [r["share"] for r in cancelling["budget_rows"]] == ["–", "–", "–"]
    adding = _budget_view(budget(0.01, 0.03))
    assert adding["budget_cells"] == {**adding["budget_cells"], "footprint": "25%",
                                      "algorithm": "75%"}
    assert [r["share"] for r in adding["budget_rows"]] == ["25%", "75%", "100%"]


class _Layers:
    """A reference's layers as plain arrays (what groundtruth.Reference.layer returns)."""

    def __init__(self, rng, names):
        self.images = {n: _img(rng, 0.2) for n in names}
        self.meta = {"key": "0123456789abcdef"}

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
    assert means["algorithm"] == pytest.approx((out.astype(np.float64)
                                                - f(f"{p}.screen.near")).mean(), rel=1e-9)
    assert b["visible_residual"] <= budget.VISIBLE_TOLERANCE
    assert b["terms"][0]["noise_floor"] > 0 and b["screen_layer"] == f"{p}.screen.near"
    # A partition that does not add up fails the comparison (the sender term would take up
    # the difference): one pixel of the near layer off by a share of the reference's peak,
    # twice the tolerance fails and half of it passes.
    peak = float(np.abs(c[p].astype(np.float64)).max())
    for share, fails in ((0.5, False), (2.0, True), (1e4, True)):
        bad = {**c, f"{p}.near": c[f"{p}.near"].copy()}
        bad[f"{p}.near"][4, 3, 1] += np.float32(share * budget.VISIBLE_TOLERANCE * peak)
        centre.images = bad
        if not fails:
            b, _ = budget.of_comparison(spec("ssdo"), centre, area, out)
            assert budget.VISIBLE_TOLERANCE / 4 < b["visible_residual"] <= budget.VISIBLE_TOLERANCE
            continue
        with pytest.raises(budget.BudgetError, match=r"do not partition: indirect1\.diffuse"
                                                     r"\.near - .* differs from "
                                                     r"indirect1\.diffuse\.visible\.near by .*"
                                                     r"cache entry \(0123456789ab\) is damaged"):
            budget.of_comparison(spec("ssdo"), centre, area, out)
    centre.images = c


def _partitioned(rng, prefix, near):
    """Layers of a reference whose visible part is its near part less the off-screen and hidden
    ones, as the integrators write them (``near``: the suffix of the radius-limited layers)."""
    names = [prefix] + [f"{prefix}.{x}{near}" for x in ("offscreen", "hidden", "visible")]
    names += [f"{prefix}.near"] if near else []
    layers = _Layers(rng, names)
    c = layers.images
    whole = sum(c[f"{prefix}.{x}{near}"] for x in ("visible", "offscreen", "hidden"))
    c[f"{prefix}.near" if near else prefix] = whole
    return layers


def test_a_method_without_a_radius_has_no_beyond_radius_term_and_reads_the_whole_layers():
    """SSR (and the ray-traced SSGI): offscreen and hidden are the layers without ``.near``, the
    sender term ends at the screen-bound layer and the algorithm term at the output."""
    from renderer.registry import get as spec

    rng = np.random.default_rng(11)
    p = "indirect1.glossy"
    centre, area = _partitioned(rng, p, ""), _Layers(rng, [p])
    centre.images[f"{p}.screen"] = _img(rng, 0.2)
    out = _img(rng, 0.2)
    b, (screen, _) = budget.of_comparison(spec("ssr-hiz"), centre, area, out)
    c = {n: v.astype(np.float64) for n, v in centre.images.items()}
    means = {t["name"]: t["mean"] for t in b["terms"]}
    assert list(means) == ["footprint", "offscreen", "hidden", "sender", "algorithm"]
    assert means["footprint"] == pytest.approx((c[p] - area.images[p].astype(np.float64)).mean(),
                                               rel=1e-9)
    assert means["offscreen"] == pytest.approx(-c[f"{p}.offscreen"].mean(), rel=1e-9)
    assert means["hidden"] == pytest.approx(-c[f"{p}.hidden"].mean(), rel=1e-9)
    assert means["sender"] == pytest.approx((c[f"{p}.screen"] - c[f"{p}.visible"]).mean(),
                                            rel=1e-6)
    assert means["algorithm"] == pytest.approx((out.astype(np.float64) - c[f"{p}.screen"]).mean(),
                                               rel=1e-9)
    assert np.array_equal(screen, centre.images[f"{p}.screen"])
    assert b["screen_layer"] == f"{p}.screen"


def test_an_environment_method_ends_its_chain_at_the_visible_occluders():
    """SSDO's directional occlusion of the environment (and SSAO/GTAO-IBL): no screen-bound
    layer, so no sender term; the algorithm term is the output against what the visible
    occluders within the radius let through, and its metrics are against that stored layer."""
    from renderer.registry import get as spec

    rng = np.random.default_rng(12)
    p = "env.diffuse"
    centre, area = _partitioned(rng, p, ".near"), _Layers(rng, [p])
    out = _img(rng, 0.2)
    b, (screen, _) = budget.of_comparison(spec("ssdo-do"), centre, area, out)
    c = {n: v.astype(np.float64) for n, v in centre.images.items()}
    means = {t["name"]: t["mean"] for t in b["terms"]}
    assert list(means) == ["footprint", "beyond_radius", "offscreen", "hidden", "algorithm"]
    assert means["beyond_radius"] == pytest.approx((c[f"{p}.near"] - c[p]).mean(), rel=1e-9)
    assert means["offscreen"] == pytest.approx(-c[f"{p}.offscreen.near"].mean(), rel=1e-9)
    assert means["hidden"] == pytest.approx(-c[f"{p}.hidden.near"].mean(), rel=1e-9)
    assert means["algorithm"] == pytest.approx(
        (out.astype(np.float64) - c[f"{p}.visible.near"]).mean(), rel=1e-6)
    assert b["screen_layer"] == f"{p}.visible.near"
    assert np.array_equal(screen, centre.images[f"{p}.visible.near"])
    rmse = next(m for m in b["algorithm_metrics"] if m["name"] == "rmse")["value"]
    assert rmse == pytest.approx(next(t for t in b["terms"] if t["name"] == "algorithm")["rmse"],
                                 rel=1e-6)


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


@pytest.mark.slow
def test_compare_fails_a_reference_whose_layers_do_not_partition(tmp_path):
    """Through the product: a cached indirect1 reference whose near layer was changed after it
    was written (its header still matches the request, so the cache reads it) fails the
    comparison with one line, exit 1; the intact entry compared first passes."""
    from groundtruth import exr
    from groundtruth.reference import META_FIELDS
    from tests.helpers import run_ssgi

    env = {"SSGI_CACHE_DIR": str(tmp_path / "cache")}
    args = ("compare", "cornell", "--method", "ssdo", "--res", "16", "--spp", "16", "--json")
    first = run_ssgi(*args, env=env)
    assert first.code == 0, first.stderr
    entries = [p for p in (tmp_path / "cache").rglob("*.exr")
               if exr.read(p, META_FIELDS)[2]["footprint"] == "centre"]
    assert len(entries) == 1, entries
    means, variances, meta = exr.read(entries[0], META_FIELDS)
    means["indirect1.diffuse.near"] = means["indirect1.diffuse.near"] * np.float32(1.05)
    exr.write(entries[0], means, variances, meta)
    r = run_ssgi(*args, env=env)
    assert r.code == 1, (r.code, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("ssgi: warning:")]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("ssgi: failed: the reference's layers do not partition: "
                               "indirect1.diffuse.near - "), lines[0]
    assert meta["key"][:12] in lines[0]


def test_speed_plot_draws_a_front_through_an_exact_point():
    """A knob value can be exact (furnace's AO at 4 samples: RMSE 0) and on the Pareto front;
    the front's step line went through log10(0), a ValueError that failed the report (exit 70)
    whenever timing noise put a second point on the front."""
    from reports.plots import speed_vs_error_svg

    points = [{"label": "ssao", "seconds": 0.004, "rmse": 0.02},
              {"label": "ssao samples=4", "seconds": 0.001, "rmse": 0.0, "series": "ssao"},
              {"label": "ssao samples=64", "seconds": 0.01, "rmse": 0.01, "series": "ssao"}]
    front = [points[1], points[0]]
    svg = speed_vs_error_svg(points, [], "ao", front=front)
    assert svg.startswith("<svg") and "Pareto front" in svg and "ssao: samples sweep" in svg
