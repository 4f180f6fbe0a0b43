"""Closed-form checks: the furnace and the AO corner, within 4 standard errors of the noise.

Each check compares the mean over a group of pixels with its closed form, in units of that
mean's standard error from the reference's own stored variance (pixels are independent with a
box filter, so the variance of the group mean is the sum of the pixel variances over n^2).
Groups are rows of pixels (plus all of them), so a local error cannot hide in an average.
"""
from __future__ import annotations

import numpy as np
import pytest

from scenes import load

from .helpers import ao_closed_form, camera_hits, erode, z_of_mean

RES = 64
MAX_Z = 4.0


def _check_groups(value, expected, variance, mask, key, label, max_z=MAX_Z, groups=8):
    """The mean over each of ``groups`` equal-count groups of ``mask`` pixels, sorted by
    ``key`` (e.g. the distance h, so a local error cannot hide in an average), and over all of
    them, within ``max_z`` standard errors."""
    idx = np.flatnonzero(mask.ravel())
    assert idx.size >= 4 * groups, f"{label}: only {idx.size} pixels to test"
    order = idx[np.argsort(key.ravel()[idx], kind="stable")]
    v, e, var = (a.reshape(-1, 3) for a in (value, expected, variance))
    zs = [z_of_mean(v[g], e[g], var[g]) for g in np.array_split(order, groups)]
    zs.append(z_of_mean(v[idx], e[idx], var[idx]))
    worst = max(abs(z) for z in zs)
    print(f"{label}: {idx.size} px, max |z| = {worst:.2f}", np.round(zs, 2))
    assert worst <= max_z, (label, zs)
    return worst


@pytest.fixture(scope="module")
def furnace():
    loaded = load("furnace", resolution=(RES, RES))
    hits = camera_hits(loaded, 4)
    on_unit_sphere = np.abs(np.linalg.norm(hits.p, axis=-1) - 1) < 1e-3
    on_sphere = (hits.valid & on_unit_sphere).all(axis=2)
    return loaded, erode(on_sphere)


@pytest.mark.parametrize("footprint", ["area", "centre"])
@pytest.mark.parametrize("component", ["full", "direct"])
def test_furnace_radiance_is_albedo(reference, furnace, component, footprint):
    loaded, sphere = furnace
    # Different seeds: on a convex sphere full and direct take the same random path.
    ref = reference(loaded, component, spp=128, seed={"full": 0, "direct": 1}[component],
                    footprint=footprint)
    assert ref.footprint == footprint
    expected = np.full((RES, RES, 3), 0.8)  # albedo x environment radiance 1
    rows = np.indices((RES, RES))[0]
    _check_groups(ref.layer(), expected, ref.variance(), sphere, rows,
                  f"furnace {component} {footprint}")
    assert sphere.sum() > 200


def test_furnace_centre_pixels_are_what_the_centre_ray_sees(reference, furnace):
    """At the centre footprint a pixel whose centre ray misses the sphere is the environment,
    exactly 1 with no variance, even where the sphere covers part of the pixel; the area
    footprint mixes sphere and environment there."""
    loaded, _ = furnace
    centre = reference(loaded, "direct", spp=128, seed=1, footprint="centre")
    area = reference(loaded, "direct", spp=128, seed=1, footprint="area")
    assert centre.path != area.path  # the footprint is part of the key
    misses = ~camera_hits(loaded, 1).valid[..., 0]
    partly = camera_hits(loaded, 4).valid.any(axis=2) & misses
    assert partly.sum() > 20
    assert np.all(centre.layer()[misses] == 1.0) and np.all(centre.variance()[misses] == 0.0)
    assert area.layer()[partly].mean() < 0.99


def test_furnace_ao_is_one(reference, furnace):
    loaded, sphere = furnace
    ref = reference(loaded, "ao", spp=64)
    ao = ref.layer("ao")
    assert np.all(ao[sphere] == 1.0)  # a convex sphere never occludes itself
    assert np.all(ref.variance("ao")[sphere] == 0.0)
    hits = camera_hits(loaded, 4)
    assert np.all(ao[erode(~hits.valid.any(axis=2))] == 0.0)  # background pixels are 0


def test_furnace_has_no_indirect_light(reference, furnace):
    # Every bounce off a convex sphere escapes to the environment: that is direct light.
    loaded, _ = furnace
    ref = reference(loaded, "indirect1", spp=16)
    assert all(np.all(ref.layer(n) == 0) for n in ref.names)


def test_ao_closed_form_itself():
    # Cosine-weighted directions project to the uniform unit disk; the wall at distance h is hit
    # within r exactly when the horizontal component towards it exceeds h / r: the disk's
    # circular segment beyond a, of area acos(a) - a sqrt(1 - a^2), over the disk's pi.
    rng = np.random.default_rng(1)
    u1, u2 = rng.random(400_000), rng.random(400_000)
    towards = np.sqrt(u1) * np.cos(2 * np.pi * u2)  # disk x = horizontal component to the wall
    up = np.sqrt(1 - u1)
    for h in (0.05, 0.2, 0.4):
        # reaches the plane at distance h/towards along the ray, which must be within r
        hit = (towards > 0) & (h / np.maximum(towards, 1e-12) < 0.5)
        assert abs((1 - hit.mean()) - ao_closed_form(h, 0.5)) < 3e-3
        assert up.min() >= 0
    assert ao_closed_form(0.0, 0.5) == pytest.approx(0.5)
    assert ao_closed_form(0.7, 0.5) == 1.0


@pytest.mark.parametrize("footprint", ["area", "centre"])
def test_ao_corner_matches_closed_form(reference, footprint):
    loaded = load("ao-corner", resolution=(RES, RES))
    r = loaded.source.info.method_params["radius"]
    ref = reference(loaded, "ao", spp=256, footprint=footprint)
    assert ref.meta["method_params"]["radius"] == r
    n = 6
    hits = camera_hits(loaded, n)
    # The pixel's box-filtered mean, or the value where its centre ray lands.
    at = hits if footprint == "area" else camera_hits(loaded, 1)
    floor = hits.valid.all(axis=2) & (np.abs(hits.p[..., 1]) < 1e-4).all(axis=2)
    floor = erode(floor)
    h = hits.p[..., 2]  # distance from the wall z = 0
    expected = ao_closed_form(at.p[..., 2], r).mean(axis=2)
    expected = np.repeat(expected[..., None], 3, axis=2)
    ao, var = ref.layer("ao"), ref.variance("ao")
    # Pixels just short of r are occluded so rarely that 256 spp see too few hits for a
    # variance estimate; they are left out here (beyond r, AO = 1 is checked exactly).
    near = floor & (h < r).any(axis=2) & (expected[..., 0] <= 0.99)
    far = floor & (h > r).all(axis=2)
    assert near.sum() >= 30 and far.sum() >= 100
    _check_groups(ao, expected, var, near, h.mean(axis=2), "ao-corner floor, h < r")
    # A plane with nothing within r: AO is exactly 1, every sample unoccluded.
    assert np.all(ao[far] == 1.0), ao[far].min()
    # The wall sees the floor the same way: a wall point at height y has AO(y).
    wall = erode(hits.valid.all(axis=2) & (np.abs(hits.p[..., 2]) < 1e-4).all(axis=2))
    y = hits.p[..., 1]
    expected_wall = np.repeat(ao_closed_form(at.p[..., 1], r).mean(axis=2)[..., None], 3,
                              axis=2)
    wall_near = wall & (y < r).any(axis=2) & (expected_wall[..., 0] <= 0.99)
    _check_groups(ao, expected_wall, var, wall_near, y.mean(axis=2), "ao-corner wall, y < r")
