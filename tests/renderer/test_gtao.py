"""GTAO: its estimate converges to the ground truth where the height-field assumption holds,
and each of its settings moves the estimate the way its definition says.

ao-corner is two perpendicular planes: the depth buffer is an exact shell and no surface hides
behind another, so GTAO's horizons are the true ones and, with enough slices and steps, its AO
is the scene's closed form (tests/groundtruth/helpers.py, ``ao_closed_form``) up to the
reference's own noise.
"""
from __future__ import annotations

import numpy as np
import pytest

from renderer.pipeline import render
from tests.groundtruth.helpers import ao_closed_form, camera_hits, erode

#: The settings the convergence is shown at: 32 slices x 2 sides x 64 steps per pixel.
FINE = {"slices": 32, "steps": 64, "blur": 0}


@pytest.fixture(scope="module")
def corner(loaded):
    return loaded("ao-corner", 128)


#: Columns at each side of the frame where ao-corner's occluders lie beyond it: the planes'
#: corner runs out of the frame left and right, and a horizon search cannot see the occluders
#: past the film's edge (the off-screen loss). 8 columns hold 90 % of the fine settings' squared
#: error in 12.5 % of the pixels; at 16 the rest is within 1.02 floors.
OFFSCREEN_BAND = 8


def test_gtao_on_ao_corner_converges_to_the_reference_within_twice_its_noise_floor(corner):
    """Through the product (``ssgi compare ao-corner --method gtao``, its pixel-centre reference):
    away from the frame's sides, at the fine settings the RMSE is within 2 noise floors
    (measured 1.31) and at the default ones (4 slices, 8 steps, blur 1) it is larger (1.90).
    Over the whole frame it is not (4.13 floors at the fine settings): the band beside the
    frame's sides holds what is left, occlusion from beyond the frame. A reference noisy enough
    to hide that (the independent sampler's floor was 3.6x this one) would let the
    whole frame pass; this test fails then."""
    import metrics
    from reports.compare import compare

    def errors(settings):
        c = compare(None, "gtao", loaded=corner, settings=settings, repeats=1, warmup=0,
                    metric_names=("rmse",), null_outputs=False, budget_footprint=False)
        inside = np.zeros(c.output.shape[:2], bool)
        inside[:, OFFSCREEN_BAND:-OFFSCREEN_BAND] = True
        whole = c.record["metrics"][0]
        part = metrics.evaluate(c.reference, c.reference_variance, c.output, metrics=("rmse",),
                                mask=inside)[0]
        return (whole["value"], whole["noise_floor"]), (part.value, part.noise_floor)

    (fine_all, floor_all), (fine, floor) = errors(FINE)
    _, (default, _) = errors(None)
    assert fine <= 2.0 * floor, (fine, floor)
    assert fine < default
    # the band beside the frame's sides holds most of the rest: 90 % of the squared error
    inside_share = (fine ** 2 * (1 - 2 * OFFSCREEN_BAND / corner.resolution[0])) / fine_all ** 2
    assert fine_all > 3.0 * floor_all and inside_share < 0.25, (fine_all, floor_all, inside_share)


def test_gtao_matches_the_closed_form_on_the_floor_near_the_wall(ctx, corner):
    """Independent of Mitsuba's samples: each floor pixel's AO against the closed form at the
    point its centre ray hits. The closed form is exact; what is left is GTAO's own
    discretisation (slices, steps, the per-pixel rotations): measured mean |error| 0.0035 over
    the floor pixels within r of the wall. Bound 0.006: above that, below the 0.0087 of slices
    spaced evenly in screen angle instead of about the view vector (a fault the product test's
    two noise floors do not see)."""
    r = corner.source.info.method_params["radius"]
    out = render(corner.data, "gtao", FINE).outputs["ao"][..., 0]
    hits = camera_hits(corner, 1)
    p = hits.p[..., 0, :]
    floor = erode(hits.valid.all(axis=2) & (np.abs(hits.p[..., 1]) < 1e-4).all(axis=2))
    h = p[..., 2]  # distance from the wall z = 0
    band = floor & (h < r) & (h > 0.02)
    expected = ao_closed_form(h, r)
    assert band.sum() >= 100
    err = np.abs(out[band] - expected[band])
    assert float(err.mean()) < 0.006, float(err.mean())
    # Beyond r nothing occludes: no horizon rises above a plane's own points, and the slices'
    # visibility averages to 1 (measured mean 0.9999, the slice rotation's scatter to 0.994).
    open_ = floor & (h > r * 1.05)
    assert open_.sum() >= 100
    assert float(out[open_].mean()) >= 0.999, float(out[open_].mean())
    assert float(out[open_].min()) >= 0.99, float(out[open_].min())


def test_bent_normals_point_along_the_normal_on_an_open_plane_and_away_from_the_wall(ctx, corner):
    res = render(corner.data, "gtao", {**FINE, "bent_normals": True})
    bent = res.outputs["bent_normal"]
    assert np.isfinite(bent).all()
    from renderer.pipeline import Renderer

    rd = Renderer(corner.data)
    rd.render("gtao", {**FINE, "bent_normals": True})
    n = rd.frame().read("normal")[..., :3]
    hits = camera_hits(corner, 1)
    floor = erode(hits.valid.all(axis=2) & (np.abs(hits.p[..., 1]) < 1e-4).all(axis=2))
    h = hits.p[..., 0, 2]
    r = corner.source.info.method_params["radius"]
    cos = np.sum(bent * n, axis=-1)
    assert float(cos[floor & (h > 1.05 * r)].min()) > 0.999
    # Near the wall the unoccluded directions lean away from it: the bent normal tilts.
    near = floor & (h < 0.25 * r) & (h > 0.02)
    assert float(np.median(cos[near])) < 0.99
    without = render(corner.data, "gtao", FINE).outputs["bent_normal"]
    assert not without.any()  # off by default: nothing written


def test_falloff_and_thickness_only_ever_open_directions(ctx, loaded):
    """A falloff fades occluders near r out and the thickness heuristic pulls horizons back
    down: neither can add occlusion, pixel by pixel (cornell: boxes in front of walls)."""
    data = loaded("cornell", 64).data
    base = render(data, "gtao", {**FINE, "slices": 8}).outputs["ao"]
    for extra in ({"falloff": 0.5}, {"thickness_blend": 0.3}):
        more = render(data, "gtao", {**FINE, "slices": 8, **extra}).outputs["ao"]
        assert (more >= base - 1e-6).all(), extra
        assert float(more.mean()) > float(base.mean()), extra


def test_gtao_is_deterministic_and_seeded(ctx, loaded):
    data = loaded("cornell", 64).data
    a = render(data, "gtao").outputs["ao"]
    assert np.array_equal(a, render(data, "gtao").outputs["ao"])
    assert not np.array_equal(a, render(data, "gtao", {"seed": 3}).outputs["ao"])
    assert np.isfinite(a).all() and a.min() >= 0.0 and a.max() <= 1.0
