"""Ray-traced screen-space GI (``ssgi``): its rays are counted exactly, its estimate converges to
the screen-bound layer (the same sender model), and it is deterministic.

ao-corner's two planes are an exact depth shell (no ray passes behind a surface), so what
separates SSGI from the screen-bound layer there is its own Monte Carlo noise, which falls as
1 / sqrt(rays).
"""
from __future__ import annotations

import numpy as np
import pytest

from renderer.pipeline import Renderer, render


@pytest.fixture(scope="module")
def corner(loaded):
    return loaded("ao-corner", 128)


def test_every_diffuse_pixel_traces_its_rays_and_counts_its_fetches(ctx, corner):
    rd = Renderer(corner.data)
    out = rd.render("ssgi", {"rays": 3}).outputs
    normal = rd.frame().read("normal")
    material = rd.frame().read("material")
    traced, fetches, hit = out["traced"][..., 0], out["iterations"][..., 0], out["hit_mask"][..., 0]
    shaded = (normal[..., 3] > 0.5) & (material[..., 2] < 0.5)  # both planes are diffuse
    assert shaded.sum() > 1000
    assert (traced[shaded] == 3).all() and (traced[~shaded] == 0).all()
    assert np.array_equal(fetches, np.round(fetches)) and (fetches[~shaded] == 0).all()
    # A ray that leaves the frame before its first cell fetches nothing; on average the walk
    # reads several depths per ray. Hits are a fraction of the traced rays.
    assert fetches.min() >= 0.0 and fetches[shaded].sum() > 3 * traced[shaded].sum()
    assert hit.min() >= 0.0 and hit.max() <= 1.0 and 0.0 < hit[shaded].mean() < 1.0


def test_infinite_thickness_hits_at_least_as_often(ctx, loaded):
    data = loaded("cornell", 64).data
    thin = render(data, "ssgi", {"thickness": 0.01, "blur": 0}).outputs["hit_mask"]
    inf = render(data, "ssgi", {"infinite_thickness": True, "blur": 0}).outputs["hit_mask"]
    # Per pixel the first cell hit can change (and then fail the sender's facing test), so the
    # claim is over the image: more of the rays find a sender.
    assert float(inf.mean()) > float(thin.mean())


def test_the_algorithm_term_falls_with_the_rays_towards_the_noise_floor(corner):
    """Through the product's budget: the RMSE against the screen-bound layer at 4, 64, 256
    rays (measured 0.0143, 0.0105, 0.0059; floor 0.0019). From 64 to 256 rays pure noise would
    halve; it falls by 1.8x. Bound at 256 rays: 3.5 floors (measured 3.1)."""
    from reports.compare import compare

    def algorithm(rays):
        rec = compare(None, "ssgi", loaded=corner, settings={"rays": rays, "blur": 0},
                      repeats=1, warmup=0, metric_names=("rmse",), null_outputs=False,
                      budget_footprint=False).record
        m = next(m for m in rec["budget"]["algorithm_metrics"] if m["name"] == "rmse")
        return m["value"], m["noise_floor"]

    few, _ = algorithm(4)
    some, _ = algorithm(64)
    many, floor = algorithm(256)
    assert few > some > many
    assert some / many > 1.5
    assert many <= 3.5 * floor, (many, floor)


def test_ssgi_is_deterministic_seeded_and_finite(ctx, loaded):
    data = loaded("cornell", 64).data
    a = render(data, "ssgi").outputs["indirect_diffuse"]
    assert np.array_equal(a, render(data, "ssgi").outputs["indirect_diffuse"])
    assert not np.array_equal(a, render(data, "ssgi", {"seed": 5}).outputs["indirect_diffuse"])
    assert np.isfinite(a).all() and a.min() >= 0.0


def test_the_walk_over_children_bounds_gives_the_same_image_with_fewer_fetches(ctx, loaded):
    """pyramid = "quads" (SSR's walk over the children bounds): the same hits, so every output
    but the fetch counts is the RG32F walk's to the bit; on cornell's diffuse rays it reads
    fewer depths in all (a texel answers for 4 cells)."""
    rd = Renderer(loaded("cornell", 96).data)
    out = {p: rd.render("ssgi", {"pyramid": p, "rays": 2}).outputs for p in ("rg", "quads")}
    for name in ("indirect_diffuse", "hit_mask", "traced"):
        np.testing.assert_array_equal(out["quads"][name], out["rg"][name], err_msg=name)
    assert out["rg"]["hit_mask"].mean() > 0
    fetches = {p: float(out[p]["iterations"].sum(dtype=np.float64)) for p in out}
    assert fetches["quads"] < fetches["rg"], fetches
