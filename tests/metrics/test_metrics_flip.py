"""FLIP wrappers agree with flip_evaluator called directly and refuse bad input before calling it.

``implementation="flip-evaluator"`` must give the package's own map bit for bit; the default
numpy implementation is held to it here for the wrappers' cases and, over hard cases, in
test_metrics_flip_numpy.py.
"""

import os

import numpy as np
import pytest

# libgomp's default active wait makes the package 20x slower when the 2 cores are busy
# (other tests, other processes); it reads this when the package is first imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import flip_evaluator  # noqa: E402

import metrics  # noqa: E402
from metrics import MetricInputError  # noqa: E402
from metrics import flip as mflip  # noqa: E402

ORACLE = {"implementation": "flip-evaluator"}
#: The numpy implementation's agreement with the package on these smooth test images.
MEAN_TOL, PIXEL_TOL = 1e-5, 1e-4

FIXED = {"ppd": metrics.PPD, "startExposure": metrics.HDR_START_EXPOSURE,
         "stopExposure": metrics.HDR_STOP_EXPOSURE, "numExposures": metrics.HDR_NUM_EXPOSURES}


def _library(ref, test, mode, **kw):
    return flip_evaluator.evaluate(ref.astype(np.float32), test.astype(np.float32), mode,
                                   applyMagma=False, computeMeanError=True, **kw)


@pytest.fixture
def hdr_pair(rng):
    ref = rng.uniform(0.0, 4.0, size=(32, 40, 3))
    test = np.clip(ref * rng.uniform(0.7, 1.3, size=ref.shape), 0, None)
    return ref, test


@pytest.fixture
def no_flip_call(monkeypatch):
    """Fail the test if the library is reached: bad input must be refused before it can sys.exit."""
    def refuse(*args, **kwargs):
        raise AssertionError("flip_evaluator.evaluate was called with input that should have been refused")
    monkeypatch.setattr(flip_evaluator, "evaluate", refuse)


def _map_mean(lib_map):
    return float(np.mean(np.asarray(lib_map, np.float64)))


def test_hdr_flip_matches_library_with_fixed_exposures(hdr_pair):
    ref, test = hdr_pair
    lib_map, lib_mean, lib_params = _library(ref, test, "HDR", inputsRGB=False, parameters=dict(FIXED))
    emap, used = metrics.flip_hdr_map(ref, test, **ORACLE)
    np.testing.assert_array_equal(emap, lib_map[:, :, 0])
    # The value is the map's exact mean; the package's own float32 sum is close to it.
    assert metrics.flip_hdr(ref, test, **ORACLE) == pytest.approx(_map_mean(lib_map), abs=1e-12)
    assert abs(metrics.flip_hdr(ref, test, **ORACLE) - lib_mean) < 1e-6
    for u in (used, metrics.flip_hdr_map(ref, test)[1]):
        assert u["startExposure"] == metrics.HDR_START_EXPOSURE
        assert u["stopExposure"] == metrics.HDR_STOP_EXPOSURE
        assert u["numExposures"] == metrics.HDR_NUM_EXPOSURES
        assert u["ppd"] == metrics.PPD
        assert u["tonemapper"] == metrics.TONEMAPPER
    fast, _ = metrics.flip_hdr_map(ref, test)
    assert np.abs(fast - lib_map[:, :, 0]).max() <= PIXEL_TOL
    assert abs(metrics.flip_hdr(ref, test) - _map_mean(lib_map)) <= MEAN_TOL


def test_numpy_is_the_default_implementation(hdr_pair, no_flip_call):
    ref, test = hdr_pair
    assert mflip.IMPLEMENTATION == "numpy"
    top = max(ref.max(), test.max())
    assert metrics.flip_hdr(ref, test) > 0 and metrics.flip_ldr(ref / top, test / top) > 0


def test_hdr_exposure_range_does_not_move_with_the_reference(hdr_pair):
    ref, test = hdr_pair
    # Brightening both images moves FLIP's *automatic* range; ours is fixed, so the
    # parameters stay put and the value equals the library run with the same fixed range.
    _, used = metrics.flip_hdr_map(ref * 8, test * 8, **ORACLE)
    assert (used["startExposure"], used["stopExposure"]) == (metrics.HDR_START_EXPOSURE, metrics.HDR_STOP_EXPOSURE)
    lib_map, _, _ = _library(ref * 8, test * 8, "HDR", inputsRGB=False, parameters=dict(FIXED))
    assert metrics.flip_hdr(ref * 8, test * 8, **ORACLE) == pytest.approx(_map_mean(lib_map), abs=1e-12)
    assert abs(metrics.flip_hdr(ref * 8, test * 8) - _map_mean(lib_map)) <= MEAN_TOL
    _, _, auto = _library(ref * 8, test * 8, "HDR", inputsRGB=False, parameters={"ppd": metrics.PPD})
    assert auto["startExposure"] != metrics.HDR_START_EXPOSURE  # the library's own choice differs


def test_ldr_flip_matches_library(rng):
    ref = rng.uniform(0, 1, size=(20, 20, 3))
    test = np.clip(ref + rng.normal(0, 0.1, ref.shape), 0, 1)
    for srgb in (True, False):
        lib_map, _, _ = _library(ref, test, "LDR", inputsRGB=srgb, parameters={"ppd": 40.0})
        emap, used = metrics.flip_ldr_map(ref, test, ppd=40.0, inputs_srgb=srgb, **ORACLE)
        np.testing.assert_array_equal(emap, lib_map[:, :, 0])
        assert used == {"ppd": 40.0, "inputs_srgb": srgb}
        fast, used_fast = metrics.flip_ldr_map(ref, test, ppd=40.0, inputs_srgb=srgb)
        assert used_fast == used
        assert np.abs(fast - lib_map[:, :, 0]).max() <= PIXEL_TOL
        assert abs(metrics.flip_ldr(ref, test, ppd=40.0, inputs_srgb=srgb) - _map_mean(lib_map)) <= MEAN_TOL


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
def test_identical_images_give_zero_flip(hdr_pair, impl):
    ref, _ = hdr_pair
    assert metrics.flip_hdr(ref, ref, implementation=impl) == 0.0
    assert metrics.flip_ldr(ref / ref.max(), ref / ref.max(), implementation=impl) == 0.0


def test_masked_flip_averages_the_map(hdr_pair):
    ref, test = hdr_pair
    emap, _ = metrics.flip_hdr_map(ref, test)
    mask = np.zeros(ref.shape[:2], bool)
    mask[4:10, 7:30] = True
    assert metrics.flip_hdr(ref, test, mask=mask) == pytest.approx(emap[mask].mean(), rel=1e-12)
    one = np.zeros(ref.shape[:2], bool)
    one[0, 0] = True
    assert metrics.flip_hdr(ref, test, mask=one) == pytest.approx(emap[0, 0], rel=1e-12)


def test_grey_images_are_replicated_to_rgb(rng):
    grey = rng.uniform(0, 1, size=(16, 16))
    test = grey * 0.8
    lib_map, _, _ = _library(np.repeat(grey[:, :, None], 3, 2), np.repeat(test[:, :, None], 3, 2),
                             "HDR", inputsRGB=False, parameters=dict(FIXED))
    assert metrics.flip_hdr(grey, test, **ORACLE) == pytest.approx(_map_mean(lib_map), abs=1e-12)
    assert abs(metrics.flip_hdr(grey, test) - _map_mean(lib_map)) <= MEAN_TOL


def test_tiny_images_are_accepted_by_the_library_rule():
    # FLIP pads its filters, so 1x1 and 1xN images are valid input; compare with the library.
    for shape in [(1, 1, 3), (1, 7, 3)]:
        ref = np.full(shape, 0.5)
        lib_map, _, _ = _library(ref, ref * 0.5, "HDR", inputsRGB=False, parameters=dict(FIXED))
        assert metrics.flip_hdr(ref, ref * 0.5, **ORACLE) == pytest.approx(_map_mean(lib_map), abs=1e-12)
        assert abs(metrics.flip_hdr(ref, ref * 0.5) - _map_mean(lib_map)) <= PIXEL_TOL


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
@pytest.mark.parametrize("fn", [metrics.flip_hdr, metrics.flip_ldr, metrics.flip_hdr_map, metrics.flip_ldr_map])
def test_nan_input_is_refused_before_flip(fn, impl, no_flip_call):
    ref = np.full((8, 8, 3), 0.5)
    test = ref.copy()
    test[2, 3, 1] = np.nan
    test[5, 5, :] = np.inf
    with pytest.raises(MetricInputError, match=r"test has 2 non-finite pixels \(NaN/Inf\)"):
        fn(ref, test, implementation=impl)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
@pytest.mark.parametrize("fn", [metrics.flip_hdr, metrics.flip_ldr])
@pytest.mark.parametrize("channels", [2, 4])
def test_wrong_channel_count_is_refused_before_flip(fn, channels, impl, no_flip_call):
    img = np.full((8, 8, channels), 0.5)
    with pytest.raises(MetricInputError, match=r"shape \(8, 8, %d\) is not an image" % channels):
        fn(img, img, implementation=impl)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
def test_mismatched_channels_are_refused_before_flip(impl, no_flip_call):
    with pytest.raises(MetricInputError, match="channel"):
        metrics.flip_hdr(np.ones((8, 8, 3)), np.ones((8, 8, 1)), implementation=impl)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
def test_negative_hdr_and_out_of_range_ldr_are_refused(impl, no_flip_call):
    ref = np.full((8, 8, 3), 0.5)
    neg = ref.copy()
    neg[1, 1, 0] = -0.25
    with pytest.raises(MetricInputError, match=r"test has 1 pixel with negative values.*HDR-FLIP"):
        metrics.flip_hdr(ref, neg, implementation=impl)
    with pytest.raises(MetricInputError, match=r"reference has 64 pixels outside \[0, 1\]"):
        metrics.flip_ldr(ref * 4, ref, implementation=impl)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
def test_values_beyond_float32_are_refused(impl, no_flip_call):
    ref = np.full((4, 4, 3), 1e39)
    with pytest.raises(MetricInputError, match="exceed float32"):
        metrics.flip_hdr(ref, ref, implementation=impl)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
def test_values_the_tone_mapper_cannot_square_are_refused(impl, no_flip_call):
    # x * 2**4 squared overflows float32 from 2**59 on; the package then scores the pixel black.
    ref = np.full((4, 4, 3), 0.5)
    hot = ref.copy()
    hot[1, 2] = 1e18
    with pytest.raises(MetricInputError, match=r"test values up to 1e\+18 overflow .* below 2\*\*\(63 - stop\) = 5.76e\+17"):
        metrics.flip_hdr(ref, hot, implementation=impl)


def test_values_just_below_the_tone_mapper_limit_agree():
    ref = np.full((4, 4, 3), 0.5)
    hot = ref.copy()
    hot[1, 2] = 5e17
    assert metrics.flip_hdr(ref, hot) == pytest.approx(metrics.flip_hdr(ref, hot, **ORACLE), abs=MEAN_TOL)


@pytest.mark.parametrize("impl", mflip.IMPLEMENTATIONS)
@pytest.mark.parametrize("kwargs, message", [
    ({"ppd": 0.0}, "ppd"),
    ({"ppd": float("nan")}, "ppd"),
    ({"ppd": 1.5}, r"ppd = 1.5; it must be >= 2"),  # the package drops its feature term there
    ({"ppd": 1e12}, r"ppd = 1000000000000.0; it must be <= 10000"),  # 2 TiB of filter taps
    ({"ppd": True}, r"FLIP ppd = True is not a number"),  # float(True) is 1.0
    ({"start_exposure": 2.0, "stop_exposure": 1.0}, "start < stop"),
    ({"num_exposures": 1}, "num_exposures"),  # the library silently returns 0 for one exposure
    ({"num_exposures": 10**9}, r"num_exposures = 1000000000; it must be an integer in \[2, 1000\]"),
    ({"tonemapper": "filmic"}, "tonemapper"),
])
def test_bad_parameters_are_refused_before_flip(kwargs, message, impl, no_flip_call):
    ref = np.full((8, 8, 3), 0.5)
    with pytest.raises(MetricInputError, match=message):
        metrics.flip_hdr(ref, ref, implementation=impl, **kwargs)


@pytest.mark.parametrize("fn", [metrics.flip_hdr, metrics.flip_ldr, metrics.flip_hdr_map, metrics.flip_ldr_map])
def test_unknown_implementation_is_refused(fn, no_flip_call):
    ref = np.full((8, 8, 3), 0.5)
    with pytest.raises(MetricInputError, match=r"FLIP implementation 'cuda' is not one of \('numpy', 'flip-evaluator'\)"):
        fn(ref, ref, implementation="cuda")
