"""Cost counters: exact depth-fetch counts (never wall time) of the walk against the march."""
import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from renderer import raygi
from renderer.context import get_context
from renderer.ssr import tracers
from renderer.ssr_harness import RayTracer, fetch_stats
from renderer.ssr_harness.fields import box_field, surface_rays
from renderer.ssr_harness.rays import FETCH_KINDS, KINDS

N = 2000
RENDERER = Path(__file__).resolve().parents[2] / "renderer"


@pytest.fixture(scope="module")
def stats():
    out = {}
    for field in ("boxes", "smooth"):
        for size, length in ((512, 128), (1024, 256)):
            out[field, size] = fetch_stats(size, size, N, length, seed=0, field=field)
            out[field, size, "quads"] = fetch_stats(size, size, N, length, seed=0, field=field,
                                                    pyramid="quads")
    for k, v in out.items():
        print(k, v)
    return out


@pytest.mark.parametrize("field", ["boxes", "smooth"])
def test_walk_over_children_bounds_hits_alike_with_a_quarter_fewer_fetches(stats, field):
    """pyramid = "quads": a texel answers for a cell's 3 siblings too, and the walk holds its
    last 3 texels. Its hits are the march's on every ray (so the RG32F walk's), and at 1024x1024
    it reads at most 0.8 of the RG32F walk's fetches (measured: boxes 0.768, smooth 0.674; a
    walk that held nothing would be near 1). On the smooth field, ssgi bench's ray set, it
    stays within issue 18's 28 fetches per ray (measured 27.66)."""
    for size in (512, 1024):
        q, rg = stats[field, size, "quads"], stats[field, size]
        assert q["agree"] == 1.0 and q["rays"] == rg["rays"] == N, (q, rg)  # the march's hits
        assert q["kinds"]["held"] > 0
        assert rg["kinds"]["held"] == 0  # the RG32F walk holds nothing
    q, rg = stats[field, 1024, "quads"], stats[field, 1024]
    assert q["hiz"] <= 0.8 * rg["hiz"], (q["hiz"], rg["hiz"])
    if field == "smooth":
        assert q["hiz"] <= 28.0, q["hiz"]


def test_walk_reads_under_a_twelfth_of_the_march_on_long_rays(stats):
    s = stats["boxes", 1024]
    assert s["rays"] == N and s["agree"] == 1.0
    assert s["mean_length_px"] >= 256
    assert s["hiz"] <= 0.07 * s["linear"], s
    t = stats["smooth", 1024]  # rays skimming a wavy surface: the harder case
    assert t["agree"] == 1.0 and t["mean_length_px"] >= 256
    assert t["hiz"] <= 0.085 * t["linear"], t


@pytest.mark.parametrize("field", ["boxes", "smooth"])
def test_march_doubles_and_walk_grows_little_from_512_to_1024(stats, field):
    lo, hi = stats[field, 512], stats[field, 1024]
    assert 1.8 <= hi["linear"] / lo["linear"] <= 2.2, (lo, hi)
    assert hi["hiz"] / lo["hiz"] <= 1.15, (lo, hi)


@pytest.mark.parametrize("key", [("boxes", 512), ("boxes", 1024), ("smooth", 512),
                                 ("smooth", 1024), ("smooth", 1024, "quads")])
def test_kinds_account_for_every_fetch(stats, key):
    s = stats[key]
    k = s["kinds"]
    assert list(k) == list(KINDS)
    assert sum(list(k.values())[:FETCH_KINDS]) == pytest.approx(s["hiz"], abs=1e-9)
    assert k["start"] == 1.0  # every kept ray is long, so each makes a first test
    assert k["final"] == pytest.approx(s["hit_rate"], abs=1e-9)  # one hit test per hit ray
    assert k["failed"] + k["final"] < s["hiz"]
    # the perfect walk (cover.glsl) is the floor the walk is measured against, in cells tested
    # (a fetch, or a held texel's cell for the quads walk)
    assert 0 < s["cover"] <= s["hiz"] + k["held"] - k["failed"]


def test_counting_build_gives_the_plain_walk_ray_for_ray():
    # ... and every move of the walk that costs no fetch happens here, with the march's hits
    # (test_ssr_equivalence.py holds the walk to the march and the oracle on more rays)
    ctx = get_context()
    depth = box_field(257, 131, seed=5)
    rt = RayTracer(ctx, 257, 131)
    rt.hiz.build_from_array(depth, hit_limit=13.9)
    rays = surface_rays(depth, 3000, seed=2)
    try:
        for th, pyramid in itertools.product((0.3, np.inf), tracers.PYRAMIDS):
            opts = dict(thickness=th, max_hit=13.9, start_level=2, pyramid=pyramid)
            a = rt.trace(rays, tracer="hiz", **opts)
            b = rt.trace(rays, tracer="hiz", kinds=True, **opts)
            for key in ("cell", "hit", "fetches"):
                np.testing.assert_array_equal(a[key], b[key])
            np.testing.assert_array_equal(b["kinds"][:, :FETCH_KINDS].sum(1), a["fetches"])
            m = rt.trace(rays, tracer="linear", thickness=th, max_hit=13.9)
            np.testing.assert_array_equal(a["hit"], m["hit"])
            np.testing.assert_array_equal(a["cell"][m["hit"]], m["cell"][m["hit"]])
            for kind in ("reused", "advance", "double_descent"):
                assert b["kinds"][:, KINDS.index(kind)].sum() > 0, (kind, th, pyramid)
            behind = b["kinds"][:, KINDS.index("behind")].sum()
            assert behind > 0 if th < np.inf else behind == 0  # max + inf: nothing is behind
            held = b["kinds"][:, KINDS.index("held")].sum()
            assert held > 0 if pyramid == "quads" else held == 0
        with pytest.raises(ValueError, match="walk"):
            rt.trace(rays, tracer="linear", kinds=True)
    finally:
        rt.release()


def test_no_pass_is_built_with_the_counters():
    assert "SSR_COUNT_KINDS" not in tracers.defines()
    assert "SSR_COUNT_KINDS" not in raygi.defines()
    text = {p: p.read_text() for p in RENDERER.rglob("*") if p.suffix in (".glsl", ".comp")}
    assert not [p for p, t in text.items() if re.search(r"#\s*define\s+SSR_COUNT_KINDS", t)]
    users = {p.name for p, t in text.items() if "SSR_COUNT_KINDS" in t}
    assert users == {"trace.glsl", "rays.comp"}, users


def test_counts_are_deterministic():
    a = fetch_stats(256, 256, 300, 64, seed=4, field="boxes")
    b = fetch_stats(256, 256, 300, 64, seed=4, field="boxes")
    assert a == b


@pytest.mark.parametrize("thickness", [np.inf, 0.05])
def test_reads_over_other_layouts_keep_the_walk_and_only_drop_reads(thickness):
    """The layout builds count the same walk: every hit and cell is the plain walk's, and per
    ray the reads only drop (pairs: a held texel is a read saved; quads: the same, plus the one
    exact depth of a hit), and holding one texel per level saves at least what holding the last
    one does."""
    from renderer.ssr_harness.rays import HOLDS, LAYOUTS

    depth = box_field(256, 256, 1)
    rt = RayTracer(get_context(), 256, 256)
    try:
        rt.hiz.build_from_array(depth)
        rays = surface_rays(depth, 1500, 7, min_length=0.2)
        plain = rt.trace(rays, tracer="hiz", thickness=thickness)
        got = {}
        for layout in LAYOUTS:
            for hold in HOLDS:
                g = got[layout, hold] = rt.trace(rays, tracer="hiz", thickness=thickness,
                                                 kinds=True, layout=(layout, hold))
                np.testing.assert_array_equal(g["hit"], plain["hit"])
                np.testing.assert_array_equal(g["cell"], plain["cell"])
                assert (g["kinds"][:, :FETCH_KINDS].sum(1) == g["fetches"]).all()
                extra = plain["hit"].astype(int) if layout == "quads" else 0
                assert (g["fetches"] <= plain["fetches"] + extra).all(), (layout, hold)
            assert (got[layout, "levels"]["fetches"] <= got[layout, "last"]["fetches"]).all()
        # holding saves reads on this ray set, or the count would not be measuring anything
        assert got["pairs", "last"]["fetches"].mean() < 0.95 * plain["fetches"].mean()
        with pytest.raises(ValueError, match="kinds=True"):
            rt.trace(rays, tracer="hiz", layout=("pairs", "last"))
        with pytest.raises(ValueError, match="layout must be one of"):
            rt.trace(rays, tracer="hiz", kinds=True, layout=("octs", "last"))
    finally:
        rt.release()


def test_the_pass_rays_counted_over_other_layouts_keep_its_image():
    """The SSR pass's own rays, counted the same way: its image is unchanged (pass_fetches
    raises otherwise), and the counts order as the harness's do."""
    from renderer.ssr_harness.layouts import pass_fetches

    row = pass_fetches("mirror-floor", 128)
    assert row["rg"] > 0
    assert row["pairs/last"] <= row["rg"]
    for layout in ("pairs", "quads"):
        assert row[f"{layout}/levels"] <= row[f"{layout}/last"]
    assert row["quads/levels"] < row["rg"]
    assert row["built"] < row["rg"]  # the quads walk through the pass, its outputs the same


def test_the_quads_walk_refuses_a_pyramid_without_children_bounds():
    from renderer.hiz import HiZ

    ctx = get_context()
    hiz = HiZ(ctx, 16, 16)
    rt = RayTracer(ctx, 16, 16, hiz=hiz)
    rays = np.array([[1.5, 1.5, 1.0, 14.5, 9.5, 0.5]], np.float32)
    try:
        hiz.build_from_array(np.full((16, 16), 3.0, np.float32))
        assert rt.trace(rays, tracer="hiz")["fetches"][0] > 0  # the RG32F walk needs none
        with pytest.raises(ValueError, match="quads=True"):
            rt.trace(rays, tracer="hiz", pyramid="quads")
        with pytest.raises(ValueError, match="pyramid must be one of rg, quads; got 'octs'"):
            rt.trace(rays, tracer="hiz", pyramid="octs")
        with pytest.raises(ValueError, match="pyramid must be 'rg' with a layout"):
            rt.trace(rays, tracer="hiz", kinds=True, layout=("quads", "last"), pyramid="quads")
    finally:
        rt.release()
