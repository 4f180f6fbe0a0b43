"""The numpy HDR-FLIP / LDR-FLIP (metrics.flip_numpy) against flip-evaluator, the oracle.

Each case is a fixed image pair; the tolerances are fixed numbers. The mean is held to 1e-4 of
the mean of the package's own map (the package's reported mean sums in float32 and drifts by
~1e-4 at 512x512 on its own). Per pixel the two agree to float32 rounding, 1e-4 here, except
where a colour difference of a few float32 ulps is raised to the power 0.7: at a sharp edge
between flat regions the package itself is 1.6e-3 from a float64 evaluation of its formulas,
so that case is held to 2e-3.
"""

import os

import numpy as np
import pytest

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # see test_metrics_flip.py
import flip_evaluator  # noqa: E402

from metrics import flip_numpy as fn  # noqa: E402

MEAN_TOL = 1e-4
PIXEL_TOL = 1e-4
EDGE_PIXEL_TOL = 2e-3
FIXED = {"ppd": 67.0, "start_exposure": -8.0, "stop_exposure": 4.0, "num_exposures": 13,
         "tonemapper": "aces"}


def _rng(seed):
    return np.random.default_rng(seed)


def _log_uniform(rng, shape, lo=1e-4, hi=1e4):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), shape))


def _scene_like(rng, h, w):
    """A render-like image: smooth light falloff, hard shadow and object edges, noise."""
    y, x = np.mgrid[0:h, 0:w] / max(h, w)
    light = 2.0 / (1.0 + 8 * ((x - 0.3) ** 2 + (y - 0.2) ** 2))
    img = light[:, :, None] * np.array([0.8, 0.6, 0.4])
    img[(x > 0.55) & (x < 0.8) & (y > 0.4)] *= [0.2, 0.9, 0.3]  # a green box
    img[(y > 0.75) & (x < 0.5)] *= 0.05  # a shadow
    return np.clip(img * (1 + 0.1 * rng.standard_normal(img.shape)), 0, None)


def _cases():
    r = _rng(11)
    lu = _log_uniform(r, (48, 48, 3))
    scene = _scene_like(r, 72, 96)
    smooth = r.uniform(0, 3, (40, 50, 3))
    edge = np.full((50, 50, 3), 5.0)
    edge[20:30, 20:30] = 0.0
    checker = np.zeros((40, 40, 3))
    checker[::2, ::2] = 100.0
    grey = np.repeat(r.uniform(0.2, 1.0, (32, 32, 1)), 3, axis=2)
    return {
        "hdr range 1e-4..1e4, independent": (lu, _log_uniform(r, lu.shape), {}, PIXEL_TOL),
        "hdr range 1e-4..1e4, test 0.9 x ref": (lu, lu * 0.9, {}, PIXEL_TOL),
        "scene-like, noisy test": (scene, scene * r.uniform(0.8, 1.2, scene.shape), {}, PIXEL_TOL),
        "constant 0.5 vs 0.25": (np.full((16, 16, 3), 0.5), np.full((16, 16, 3), 0.25), {}, PIXEL_TOL),
        "zeros vs ones": (np.zeros((12, 12, 3)), np.ones((12, 12, 3)), {}, PIXEL_TOL),
        "1x1": (np.full((1, 1, 3), 0.5), np.full((1, 1, 3), 0.2), {}, PIXEL_TOL),
        "1x7": (r.uniform(0, 2, (1, 7, 3)), r.uniform(0, 2, (1, 7, 3)), {}, PIXEL_TOL),
        "9x1": (r.uniform(0, 2, (9, 1, 3)), r.uniform(0, 2, (9, 1, 3)), {}, PIXEL_TOL),
        "1x130": (r.uniform(0, 2, (1, 130, 3)), r.uniform(0, 2, (1, 130, 3)), {}, PIXEL_TOL),
        "odd 33x97": (r.uniform(0, 3, (33, 97, 3)), r.uniform(0, 3, (33, 97, 3)), {}, PIXEL_TOL),
        "grey (AO-like)": (grey, grey * 0.8, {}, PIXEL_TOL),
        "hable": (smooth, smooth * 1.2, {"tonemapper": "hable"}, PIXEL_TOL),
        "reinhard": (smooth, smooth * 1.2, {"tonemapper": "reinhard"}, PIXEL_TOL),
        "ppd 10": (smooth, smooth * 1.2, {"ppd": 10.0}, PIXEL_TOL),
        "ppd 200, filters wider than the image": (smooth, smooth * 1.2, {"ppd": 200.0}, PIXEL_TOL),
        "2 exposures": (smooth, smooth * 1.2, {"num_exposures": 2}, PIXEL_TOL),
        "5 exposures over -3.3..2.7": (smooth, smooth * 1.2,
                                       {"start_exposure": -3.3, "stop_exposure": 2.7, "num_exposures": 5},
                                       PIXEL_TOL),
        "checker 100 vs black": (checker, np.zeros_like(checker), {}, PIXEL_TOL),
        "sharp edge, flat regions": (edge, np.full_like(edge, 5.0), {}, EDGE_PIXEL_TOL),
    }


CASES = _cases()


def _library_map(ref, test, mode, **params):
    out, _, _ = flip_evaluator.evaluate(np.ascontiguousarray(ref, np.float32),
                                        np.ascontiguousarray(test, np.float32), mode,
                                        applyMagma=False, computeMeanError=False, **params)
    return np.asarray(out, np.float64)[:, :, 0]


@pytest.mark.parametrize("name", list(CASES))
def test_hdr_map_equals_flip_evaluator(name):
    ref, test, options, pixel_tol = CASES[name]
    kw = {**FIXED, **options}
    lib = _library_map(ref, test, "HDR", inputsRGB=False, parameters={
        "ppd": kw["ppd"], "startExposure": kw["start_exposure"], "stopExposure": kw["stop_exposure"],
        "numExposures": kw["num_exposures"], "tonemapper": kw["tonemapper"]})
    ours = fn.hdr_flip_map(ref, test, **kw).astype(np.float64)
    assert ours.shape == lib.shape and ours.dtype == np.float64
    assert abs(ours.mean() - lib.mean()) <= MEAN_TOL
    assert np.abs(ours - lib).max() <= pixel_tol


def test_identical_images_give_exactly_zero():
    ref = _scene_like(_rng(1), 40, 30)
    assert not fn.hdr_flip_map(ref, ref, **FIXED).any()


@pytest.mark.parametrize("srgb", [True, False])
def test_ldr_map_equals_flip_evaluator(srgb):
    r = _rng(5)
    ref = r.uniform(0, 1, (30, 41, 3))
    test = np.clip(ref + r.normal(0, 0.1, ref.shape), 0, 1)
    lib = _library_map(ref, test, "LDR", inputsRGB=srgb, parameters={"ppd": 67.0})
    ours = fn.ldr_flip_map(ref, test, ppd=67.0, inputs_srgb=srgb)
    assert abs(ours.mean(dtype=np.float64) - lib.mean()) <= MEAN_TOL
    assert np.abs(ours - lib).max() <= PIXEL_TOL


def test_result_does_not_depend_on_the_thread_count(monkeypatch):
    ref, test, _, _ = CASES["scene-like, noisy test"]
    many = fn.hdr_flip_map(ref, test, **FIXED)
    monkeypatch.setattr(fn, "workers", lambda: 1)
    np.testing.assert_array_equal(fn.hdr_flip_map(ref, test, **FIXED), many)
    monkeypatch.setattr(fn, "workers", lambda: 5)
    np.testing.assert_array_equal(fn.hdr_flip_map(ref, test, **FIXED), many)


def test_result_does_not_depend_on_memory_layout():
    ref, test, _, _ = CASES["odd 33x97"]
    base = fn.hdr_flip_map(ref, test, **FIXED)
    raw = np.empty(ref.size * 8 + 8, np.uint8)[4:4 + ref.size * 8]  # misaligned float64
    shifted = raw.view(np.float64).reshape(ref.shape)
    shifted[...] = ref
    np.testing.assert_array_equal(fn.hdr_flip_map(shifted, np.asfortranarray(test), **FIXED), base)


def test_exposure_groups_cover_every_exposure_once_and_split_for_two_threads():
    levels = fn.exposures(-8.0, 4.0, 13)
    np.testing.assert_array_equal(levels, np.arange(-8, 5, dtype=np.float32))
    for h, w in [(1, 1), (64, 64), (512, 512), (2048, 2048)]:
        groups = fn.exposure_groups(levels, h, w)
        np.testing.assert_array_equal(np.concatenate(groups), levels)
        assert len(groups) >= 2 and max(len(g) for g in groups) <= 7
        assert all(2 * h * w * len(g) <= max(fn.CHUNK_ELEMENTS, 2 * h * w) for g in groups)


@pytest.mark.parametrize("n", [1, 2, 5, 23, 64])
def test_band_matrix_is_the_clamped_correlation(n):
    taps = _rng(n).standard_normal(21)
    x = _rng(n + 1).standard_normal(n)
    padded = np.pad(x, 10, mode="edge")
    expect = np.array([padded[i:i + 21] @ taps for i in range(n)])
    np.testing.assert_allclose(fn.band_matrix(n, taps) @ x, expect, rtol=0, atol=1e-12)


def test_filters_are_normalised_as_flip_defines_them():
    g_y, g_cx, g_cz1, g_cz2 = fn.spatial_filters(67.0)
    assert len(g_y) == 21  # radius ceil(3 sqrt(0.04 / (2 pi^2)) 67) = 10
    assert g_y.sum() == pytest.approx(1, abs=1e-15) and g_cx.sum() == pytest.approx(1, abs=1e-15)
    assert g_cz1.sum() ** 2 + g_cz2.sum() ** 2 == pytest.approx(1, abs=1e-15)  # the 2-D Cz filter sums to 1
    g, dg, ddg = fn.feature_filters(67.0)
    assert len(g) == 19  # radius ceil(3 * 0.5 * 0.082 * 67) = 9
    assert g.sum() == pytest.approx(1, abs=1e-15)
    for d in (dg, ddg):
        assert d[d > 0].sum() == pytest.approx(1, abs=1e-15)
        assert d[d < 0].sum() == pytest.approx(-1, abs=1e-15)
    cmax, knee = fn.colour_limits()
    assert knee == pytest.approx(fn.GPC * cmax)


def test_blas_runs_one_thread_while_any_caller_is_inside_and_is_restored_after():
    """The process's OpenBLAS thread count (a product split over threads may round otherwise
    from run to run): 1 from the first caller in to the last one out, in every thread, and the
    count before afterwards, with callers overlapping as the exposure groups' threads do."""
    import threading

    controls = fn._blas_thread_controls()
    if not controls:
        pytest.skip("no OpenBLAS whose thread count can be set in this process")
    before = [get() for _, get in controls]
    for set_fn, _ in controls:
        set_fn(2)
    seen, entered, leave = [], threading.Barrier(2, timeout=30), threading.Event()

    def first():
        with fn.single_blas_thread():
            entered.wait()
            leave.wait(30)  # the second caller leaves while this one is still inside
            seen.append([get() for _, get in controls])

    t = threading.Thread(target=first)
    t.start()
    with fn.single_blas_thread():
        entered.wait()
        seen.append([get() for _, get in controls])
    seen.append([get() for _, get in controls])  # the first is still inside
    leave.set()
    t.join()
    after = [get() for _, get in controls]
    for (set_fn, _), n in zip(controls, before):
        set_fn(n)
    assert seen == [[1] * len(controls)] * 3
    assert after == [2] * len(controls)


def test_hdr_map_is_the_maximum_of_the_exposure_maps():
    ref, test, _, _ = CASES["scene-like, noisy test"]
    levels = fn.exposures(-8.0, 4.0, 13)
    maps = fn.exposure_maps(ref, test, levels, ppd=67.0, tonemapper="aces")
    assert maps.shape == (13,) + ref.shape[:2]
    np.testing.assert_array_equal(maps.max(axis=0), fn.hdr_flip_map(ref, test, **FIXED))


def test_strips_and_groups_of_any_size_give_the_same_map(monkeypatch):
    # One filter block per strip and one exposure per group: 4 strips of 48 rows (the last
    # short), each reading its neighbours' rows, against the package and the default split.
    r = _rng(21)
    ref = _scene_like(r, 150, 60)
    test = ref * r.uniform(0.8, 1.2, ref.shape)
    default = fn.hdr_flip_map(ref, test, **FIXED).astype(np.float64)
    monkeypatch.setattr(fn, "CHUNK_ELEMENTS", 1)
    small = fn.hdr_flip_map(ref, test, **FIXED).astype(np.float64)
    assert len(fn.exposure_groups(fn.exposures(-8.0, 4.0, 13), 150, 60)) == 13
    lib = _library_map(ref, test, "HDR", inputsRGB=False, parameters={
        "ppd": 67.0, "startExposure": -8.0, "stopExposure": 4.0, "numExposures": 13})
    assert np.abs(small - lib).max() <= PIXEL_TOL and abs(small.mean() - lib.mean()) <= MEAN_TOL
    assert np.abs(small - default).max() <= PIXEL_TOL
