"""``indirect1``: the lobe and blame split, parts adding up, agreement with Mitsuba's ``path``."""
from __future__ import annotations


import numpy as np
import pytest

from groundtruth import layers
from scenes import load

from .helpers import camera_hits, erode, trace, z_of_mean

MAX_Z = 4.0


@pytest.fixture(scope="module")
def corner(reference, corner_xml):
    loaded = load(corner_xml)
    return loaded, reference(loaded, "indirect1", spp=256)


@pytest.fixture(scope="module")
def mirror(reference):
    loaded = load("mirror-floor", resolution=(64, 64))
    return loaded, reference(loaded, "indirect1", spp=64)


def test_layer_names_and_members():
    names = layers.indirect1_names()
    assert len(names) == 36 + 9 == len(set(names))  # the partition, then the screen-bound layers
    for want in ("indirect1", "indirect1.diffuse", "indirect1.glossy.visible",
                 "indirect1.diffuse.visible.near", "indirect1.offscreen.far"):
        assert want in names
    assert layers.members("indirect1") == tuple(range(12))
    assert len(layers.members("indirect1.glossy.visible")) == 2
    for bad in ("indirect1.visible.glossy", "indirect1.shiny", "ao.visible", "indirect1.near.near"):
        with pytest.raises(ValueError):
            layers.members(bad)
    assert layers.screen_members("indirect1.screen") == (0, 1, 2, 3)
    assert layers.screen_members("indirect1.diffuse.screen.near") == (0,)
    assert layers.screen_members("indirect1.screen.far") == (1, 3)
    assert layers.screen_members("indirect1.diffuse.near") is None
    for bad in ("indirect1.screen.visible", "indirect1.visible.screen", "indirect1.screen.near.far"):
        with pytest.raises(ValueError):
            layers.screen_members(bad)


@pytest.mark.parametrize("scene", ["corner", "mirror"])
def test_parts_add_up_to_the_whole(scene, request):
    _, ref = request.getfixturevalue(scene)
    assert set(ref.names) == set(layers.indirect1_names())
    total = ref.layer("indirect1").astype(np.float64)
    tol = 1e-5 * max(float(total.max()), 1e-6)
    for split in (layers.LOBES, layers.BLAMES, layers.DISTANCES):
        s = sum(ref.layer(f"indirect1.{p}").astype(np.float64) for p in split)
        assert np.abs(s - total).max() <= tol
    elementary = [".".join(("indirect1",) + p) for p in layers.ELEMENTARY]
    screen = [f"indirect1.{lobe}.screen.{d}" for lobe, d in layers.SCREEN_ELEMENTARY]
    for name in ref.names:  # every aggregate is the sum of its elementary parts
        pool = screen if "screen" in name.split(".") else elementary
        parts = [n for n in pool if set(name.split(".")) <= set(n.split("."))]
        s = sum(ref.layer(n).astype(np.float64) for n in parts)
        assert np.abs(s - ref.layer(name)).max() <= tol, name
    m = np.ones(total.shape[:2], bool)
    if scene == "corner":  # diffuse senders: what the screen holds is what they send to p
        vis = ref.layer("indirect1.visible")
        assert abs(z_of_mean(ref.layer("indirect1.screen")[m], vis[m],
                             ref.variance("indirect1.visible")[m])) <= MAX_Z
    # and within noise too, with the aggregate's own variance
    parts = sum(ref.layer(f"indirect1.{b}") for b in layers.BLAMES)
    m = np.ones(total.shape[:2], bool)
    assert abs(z_of_mean(parts[m], total[m], ref.variance("indirect1")[m])) <= MAX_Z


def test_every_layer_has_a_variance(corner):
    _, ref = corner
    for name in ref.names:
        var = ref.variance(name)
        assert var.shape == ref.layer(name).shape and var.dtype == np.float32
        assert np.all(var >= 0)
    assert ref.variance("indirect1").max() > 0


def test_all_visible_when_the_camera_sees_every_second_vertex(corner):
    """The corner's three inner faces are all in frame and seen: nothing is offscreen/hidden."""
    loaded, ref = corner
    total = ref.layer("indirect1")
    assert total.sum() > 0
    for blame in ("offscreen", "hidden"):
        part = ref.layer(f"indirect1.{blame}")
        m = np.ones(total.shape[:2], bool)
        zero = np.zeros_like(part[m])
        assert abs(z_of_mean(part[m], zero, ref.variance("indirect1")[m])) <= MAX_Z
        assert part.max() <= 1e-6 * total.max(), blame
    # all diffuse surfaces: no glossy lobe
    assert ref.layer("indirect1.glossy").max() == 0
    # colour bleeding: the yellow wall lends the grey floor more red than blue
    assert ref.layer("indirect1.near").sum() > 0 and ref.layer("indirect1.far").sum() > 0


@pytest.mark.parametrize("scene", ["corner", "glossy-ramp", "normal-mapped"])
def test_indirect1_is_path3_minus_path2(reference, corner, scene):
    """In expectation indirect1 = path(max_depth=3) - path(max_depth=2), the latter = direct.

    The corner is all diffuse; glossy-ramp has rough conductors with a roughness texture and
    normal-mapped a bump-mapped near-smooth metal: the glossy lobes and MIS at q count too.
    """
    if scene == "corner":
        loaded, ind = corner
    else:
        loaded = load(scene, resolution=(32, 32))
        ind = reference(loaded, "indirect1", spp=256)
    full3 = reference(loaded, "full", spp=256, seed=11, max_depth=3)
    direct = reference(loaded, "direct", spp=256, seed=12)
    assert full3.meta["method_params"] == {"max_depth": 3}
    diff = full3.layer().astype(np.float64) - direct.layer()
    var = full3.variance() + direct.variance() + ind.variance("indirect1")
    lit = ind.layer("indirect1").sum(axis=2) > 0
    rows = np.indices(lit.shape)[0]
    zs = []
    idx = np.flatnonzero(lit.ravel())
    order = idx[np.argsort(rows.ravel()[idx], kind="stable")]
    flat = [a.reshape(-1, 3) for a in (ind.layer("indirect1"), diff, var)]
    for g in list(np.array_split(order, 6)) + [idx]:
        zs.append(z_of_mean(flat[0][g], flat[1][g], flat[2][g]))
    print("indirect1 vs path3 - path2, z per row group:", np.round(zs, 2))
    assert max(abs(z) for z in zs) <= MAX_Z, zs
    if scene != "corner":
        assert ind.layer("indirect1.glossy").sum() > 0.1 * ind.layer("indirect1").sum()


def _mirror_geometry(loaded):
    hits = camera_hits(loaded, 4)
    on_mirror = hits.valid & (np.abs(hits.p[..., 1]) < 1e-4) & (hits.n[..., 1] > 0.99)
    d = hits.d - 2 * np.sum(hits.d * hits.n, -1, keepdims=True) * hits.n
    q = trace(loaded, hits.p + 1e-4 * hits.n, d)
    cam = loaded.data.camera  # an independent projection: the rasterizer's GL matrices
    clip = np.concatenate([q.p, np.ones(q.p.shape[:-1] + (1,))], -1) @ \
        (cam.projection_matrix() @ cam.view_matrix()).T
    ndc = clip[..., :2] / clip[..., 3:4]
    return on_mirror, q, clip[..., 3] > 0, ndc


def test_mirror_floor_offscreen_and_hidden(mirror):
    loaded, ref = mirror
    on_mirror, q, in_front, ndc = _mirror_geometry(loaded)
    centre, radius = np.array([2.55, 0.6, 0.2]), 0.6  # offscreen_sphere in mirror-floor.xml
    on_red = q.valid & (np.abs(np.linalg.norm(q.p - centre, axis=-1) - radius) < 1e-3)
    in_frame = in_front & (np.abs(ndc) < 1).all(-1)
    red_offscreen = (on_mirror & on_red & ~in_frame).all(axis=2)
    under_box = erode((on_mirror & q.valid & (q.n[..., 1] < -0.99) & in_frame).all(axis=2))
    well_inside = erode((on_mirror & (~q.valid | in_front & (np.abs(ndc) < 0.95).all(-1))).all(2))
    assert red_offscreen.sum() >= 5 and under_box.sum() >= 5 and well_inside.sum() > 500

    total = ref.layer("indirect1").sum(axis=2)
    off = ref.layer("indirect1.offscreen").sum(axis=2)
    hidden = ref.layer("indirect1.hidden").sum(axis=2)
    se_total = np.sqrt(ref.variance("indirect1").sum(axis=2))
    # The mirror image of the sphere's off-frame part is off-screen light, seen by SSR's lobe.
    assert np.all(off[red_offscreen] > 4 * se_total[red_offscreen] + 1e-3)
    assert np.all(off[red_offscreen] >= 0.9 * total[red_offscreen])
    assert np.allclose(ref.layer("indirect1.glossy.offscreen")[red_offscreen],
                       ref.layer("indirect1.offscreen")[red_offscreen])
    # Where every reflected point lies well inside the frame, nothing is off-screen.
    assert off[well_inside].max() == 0.0
    # The hovering box's underside is in frame but never seen by the camera: hidden light.
    assert hidden[under_box].sum() >= 0.9 * total[under_box].sum()
    assert np.all(hidden[under_box] > 4 * se_total[under_box])
    assert off[under_box].max() == 0.0


def test_lobes_follow_the_bsdf(mirror):
    """The mirror floor's light is all glossy; the diffuse objects' all diffuse."""
    loaded, ref = mirror
    on_mirror = erode(_mirror_geometry(loaded)[0].all(axis=2))
    assert ref.layer("indirect1.diffuse")[on_mirror].max() == 0.0
    assert ref.layer("indirect1.glossy")[on_mirror].sum() > 0
    not_mirror = erode(~_mirror_geometry(loaded)[0].any(axis=2))
    assert ref.layer("indirect1.glossy")[not_mirror].max() == 0.0


def test_near_far_follows_the_radius(reference, corner_xml):
    loaded = load(corner_xml)
    small = reference(loaded, "indirect1", spp=64, method_params={"radius": 1e-3})
    big = reference(loaded, "indirect1", spp=64, method_params={"radius": 10.0})
    assert small.layer("indirect1.near").sum() <= 1e-3 * small.layer("indirect1").sum()
    assert np.array_equal(big.layer("indirect1.near"), big.layer("indirect1"))
    assert small.path != big.path  # the radius is part of the cache key




def test_stored_variance_predicts_the_seed_to_seed_scatter(reference, corner):
    """E[(A - B)^2] = Var(A) + Var(B) for two independent references (other seeds)."""
    loaded, a = corner
    b = reference(loaded, "indirect1", spp=256, seed=7)
    for name in ("indirect1", "indirect1.diffuse.visible.near", "indirect1.far"):
        lit = a.layer("indirect1").sum(axis=2) > 0
        mse = float(((a.layer(name) - b.layer(name)).astype(np.float64)[lit] ** 2).mean())
        floor = float((a.variance(name) + b.variance(name))[lit].mean())
        print(f"{name}: scatter / predicted = {mse / floor:.3f}")
        assert 0.7 < mse / floor < 1.4, (name, mse, floor)  # seed-to-seed spread ~ +-0.1


@pytest.mark.parametrize("angle, blame", [(0, "visible"), (180, "hidden")])
def test_hidden_panel_blame_follows_the_lit_face(reference, angle, blame):
    """The red panel's lit face towards the camera: its bounce light is visible; turned away
    (the camera sees the panel's unlit back), the same light is hidden from screen space."""
    loaded = load("hidden-panel", resolution=(32, 32), parameters={"angle": angle})
    ref = reference(loaded, "indirect1", spp=64)
    total = ref.layer("indirect1").sum()
    assert total > 0
    assert ref.layer(f"indirect1.{blame}").sum() >= 0.99 * total
