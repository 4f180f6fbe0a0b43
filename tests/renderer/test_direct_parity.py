"""Direct-light parity with Mitsuba's ``direct`` component on every built-in scene.

The reference is the ground truth's ``direct`` (``groundtruth.get_reference``: Mitsuba's
``path`` with max_depth=2) at the ``area`` footprint (the box-filtered pixel). The rasterizer
samples pixel centres, so it is rendered at SS x SS the size and box-downsampled: silhouettes
and shadow edges are then integrated over the pixel on both sides. The shadow-edge mask
(covered pixels whose Mitsuba shadow-ray visibility differs from a neighbour's) is where shadow
maps and shadow rays may legitimately differ; it is reported, and the bound is asserted both
outside it and on the whole image. The product's own comparison, against the pixel-centre
reference at each scene's film, is in test_direct_parity_product.py.
"""
from pathlib import Path

import numpy as np
import pytest

import groundtruth
import metrics
import mitsuba_ref as M
from conftest import ALL_SCENES
from renderer.pipeline import render

RES, SS, SPP = 64, 4, 512
BOUND = 0.005


@pytest.fixture(scope="module")
def direct_refs(loaded, gt_cache):
    return {n: groundtruth.get_reference(loaded(n, RES), "direct", spp=SPP, footprint="area",
                                         cache_dir=gt_cache)
            for n in ALL_SCENES}


#: Not within this test's bound, and why: a room lit only through its windows by a sky. Each
#: of the 64 environment regions throws one sharp window-shaped patch where the sky's light
#: through a window is a soft gradient: relMSE 0.0096 here (64x64, box-filtered), 0.017 at the
#: scene's own 192x108 through ssgi compare, 0.0079 there with 256 regions (5 s a frame).
NOT_AT_PARITY = {"env-interior": "window-lit interior: 64 shadowed sky regions make sharp "
                                 "window patches (measured relMSE 0.0096 at 64x64)"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(
    strict=True, reason=NOT_AT_PARITY[n])) if n in NOT_AT_PARITY else n for n in ALL_SCENES])
def test_direct_matches_mitsuba(ctx, loaded, direct_refs, name):
    L = loaded(name, RES)
    ref = direct_refs[name]
    gt, var = ref.layer("direct"), ref.variance("direct")
    out = render(L.data, "direct", width=RES * SS, height=RES * SS).outputs["direct"]
    out = out.reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))
    gb = M.aov_gbuffer(L)
    vis = M.shadow_visibility(L)
    mask = M.shadow_edges(vis, gb) if vis.shape[-1] else np.zeros((RES, RES), bool)
    keep = ~mask
    # the reference's own noise is far below the bound
    assert float(np.mean(var / (gt ** 2 + metrics.RELMSE_EPSILON))) < 0.2 * BOUND  # the reference noise alone stays 5x below the bound
    assert metrics.relmse(gt[keep], out[keep]) <= BOUND
    assert metrics.relmse(gt, out) <= BOUND
    assert mask.mean() <= 0.12


def test_spot_falloff_is_mitsubas(ctx, loaded, direct_refs):
    """hidden-panel is lit by a spot only: the floor's falloff ring between beam_width and
    cutoff_angle is compared on its own (pixels with 0 < E < max)."""
    L = loaded("hidden-panel", RES)
    ref = direct_refs["hidden-panel"].layer("direct")
    out = render(L.data, "direct", width=RES * SS, height=RES * SS).outputs["direct"]
    out = out.reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))
    ring = (ref[..., 0] > 0.02 * ref[..., 0].max()) & (ref[..., 0] < 0.6 * ref[..., 0].max())
    assert ring.sum() > 50
    assert metrics.relmse(ref[ring], out[ring]) <= BOUND


AREA_SCENE = __import__("pathlib").Path(__file__).parent / "xml" / "cornell-area.xml"
# relMSE measured against a 1024-spp reference, whole image, no mask
MEASURED_AREA = {4: 0.00335, 16: 0.00174, 64: 0.00102}


def test_area_light_as_shadowed_point_samples(ctx, gt_cache):
    """The Cornell box lit by a small area light (a test scene): the area emitter becomes
    ``area_samples`` shadowed point samples; the error falls with the sample count and stays
    within 1.3x the measured figure."""
    import scenes

    L = scenes.load(AREA_SCENE, resolution=(RES, RES))
    ref = groundtruth.get_reference(L, "direct", spp=1024, footprint="area", cache_dir=gt_cache)
    gt = ref.layer("direct")
    errs = {}
    for n in (4, 16):
        out = render(L.data, "direct", {"area_samples": n}, width=RES * SS,
                     height=RES * SS).outputs["direct"]
        errs[n] = metrics.relmse(gt, out.reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3)))
        assert errs[n] <= 1.3 * MEASURED_AREA[n]
    assert errs[16] < errs[4]


def _hiding(path: Path, tmp_path: Path, name: str) -> Path:
    """The scene at ``path`` with its integrator hiding the emitters the camera sees; its
    assets linked beside it."""
    text = path.read_text()
    assert text.count("<integrator type=\"path\">") == 1
    out = tmp_path / name
    out.write_text(text.replace('<integrator type="path">', '<integrator type="path">'
                                '<boolean name="hide_emitters" value="true"/>'))
    for asset in path.parent.iterdir():
        if asset.is_dir() and not (tmp_path / asset.name).exists():
            (tmp_path / asset.name).symlink_to(asset)
    return out


def test_hidden_emitters_are_black_in_both_views_and_still_light_the_scene(ctx, gt_cache,
                                                                           tmp_path):
    """Mitsuba's hide_emitters: both renderers had shown the area light the camera sees (and the
    sky behind the geometry), so a scene that hides them was compared as one that does not."""
    import scenes
    from scenes.registry import BUILTIN_DIR

    L = scenes.load(_hiding(AREA_SCENE, tmp_path, "hidden-area.xml"), resolution=(RES, RES))
    shown = scenes.load(AREA_SCENE, resolution=(RES, RES))
    assert L.data.hide_emitters and not shown.data.hide_emitters
    gt = groundtruth.get_reference(L, "direct", spp=1024, footprint="area",
                                   cache_dir=gt_cache).layer("direct")
    gt_shown = groundtruth.get_reference(shown, "direct", spp=1024, footprint="area",
                                         cache_dir=gt_cache).layer("direct")
    lamp = gt_shown.max(axis=2) > 2.0  # the emitter's own pixels (radiance 15)
    assert lamp.sum() >= 4 and float(gt[lamp].max()) < 2.0  # Mitsuba hides it
    out = render(L.data, "direct", {"area_samples": 16}, width=RES * SS,
                 height=RES * SS).outputs["direct"].reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))
    assert metrics.relmse(gt, out) <= 1.3 * MEASURED_AREA[16]  # the bound of the shown scene
    shown_out = render(shown.data, "direct", {"area_samples": 16}, width=RES * SS,
                       height=RES * SS).outputs["direct"]
    assert metrics.relmse(gt, shown_out.reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))) \
        > 10 * MEASURED_AREA[16]  # the emitters shown fail it
    # the sky behind the geometry: black in both
    sky = scenes.load(_hiding(BUILTIN_DIR / "env-sky.xml", tmp_path, "hidden-sky.xml"),
                      resolution=(32, 32))
    gt_sky = groundtruth.get_reference(sky, "direct", spp=64, footprint="centre",
                                       cache_dir=gt_cache).layer("direct")
    out_sky = render(sky.data, "direct", width=32, height=32).outputs["direct"]
    background = M.aov_gbuffer(sky)["depth"] == 0  # camera rays that hit nothing
    assert 0 < background.mean() < 1
    assert float(gt_sky[background].max()) == 0.0 and float(out_sky[background].max()) == 0.0
    assert float(gt_sky[~background].min()) > 0 and float(out_sky[~background].min()) > 0


def test_every_bsdf_plugin_matches_mitsuba(ctx, gt_cache):
    """A test scene with one sphere per BSDF (plastic, nonlinear plastic, roughplastic with
    Mitsuba's own transmittance tables, gold roughconductor) under a point light and a spot:
    direct light per object within the bound (measured relMSE 1.3e-4 .. 4.6e-4)."""
    import drjit as dr

    import scenes
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    L = scenes.load(AREA_SCENE.parent / "materials.xml", resolution=(RES, RES))
    gt = groundtruth.get_reference(L, "direct", spp=1024, footprint="area",
                                   cache_dir=gt_cache).layer("direct")
    out = render(L.data, "direct", width=RES * SS, height=RES * SS).outputs["direct"]
    out = out.reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))
    ids = np.array(dr.reinterpret_array(mi.UInt32, M.centre_hits(L).shape))
    ids = ids.reshape(RES, RES)
    for shape in L.mitsuba.shapes():
        mask = ids == np.array(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(shape)))[0]
        assert mask.sum() > 100, shape.id()
        assert metrics.relmse(gt[mask][:, None], out[mask][:, None]) <= BOUND / 5, shape.id()


#: |mean bias| of grazing's direct light 1 mm above its floor at 64x64, 16 spp: -0.059 with the
#: acne, -0.0022 without it (what remains is not the shadows': at 128x128 any bias setting left
#: the same -0.0023), +0.0017 at the scene's own height. Between them, 3.6x above the one and
#: 7x below the other.
ACNE_BIAS = 0.008


def test_no_shadow_acne_when_the_visible_depths_start_a_millimetre_from_the_camera(ctx,
                                                                                  gt_cache):
    """grazing with its camera 1 mm above the floor: the cascade fitted to the nearest surfaces
    has texels of 1e-5 while the atlas stores distances of 400 (one float32 step 6e-5), and the
    bias in texels alone fell below their rounding: the near floor was speckled dark (mean bias
    -0.027 at 128x128, noise floor 8e-7). The bias now keeps two float32 steps of the
    distance; at the scene's own height nothing changes."""
    import scenes

    biases = {}
    for height in ("1e-3", "0.25"):
        L = scenes.load("grazing", resolution=(RES, RES), parameters={"camera_height": height})
        ref = groundtruth.get_reference(L, "direct", spp=16, footprint="centre",
                                        cache_dir=gt_cache).layer("direct")
        out = render(L.data, "direct").outputs["direct"]
        biases[height] = metrics.mean_bias(ref, out)
    assert abs(biases["1e-3"]) <= ACNE_BIAS and abs(biases["0.25"]) <= ACNE_BIAS, biases
