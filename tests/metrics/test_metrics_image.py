"""Known values of the pointwise metrics and SSIM, checked by hand or against scikit-image."""

import math

import numpy as np
import pytest
from skimage.metrics import structural_similarity

import metrics

# Hand-computed case: differences 1, 0, 0, 2 at reference values 0, 1, 2, 3.
REF = np.array([[0.0, 1.0], [2.0, 3.0]])
TEST = np.array([[1.0, 1.0], [2.0, 5.0]])


def test_identical_images_give_zero_error_infinite_psnr_unit_ssim(rgb_pair):
    ref, _ = rgb_pair
    assert metrics.rmse(ref, ref) == 0.0
    assert metrics.mse(ref, ref) == 0.0
    assert metrics.relmse(ref, ref) == 0.0
    assert metrics.psnr(ref, ref) == math.inf
    assert metrics.ssim(ref, ref) == pytest.approx(1.0, abs=1e-12)  # rounding only
    assert metrics.mean_bias(ref, ref) == 0.0
    assert metrics.mean_difference(ref, ref) == 0.0


def test_hand_computed_small_arrays():
    assert metrics.mse(REF, TEST) == pytest.approx(5.0 / 4.0, rel=1e-15)
    assert metrics.rmse(REF, TEST) == pytest.approx(math.sqrt(5.0 / 4.0), rel=1e-15)
    # relMSE with eps = 1e-2: (1/(0+0.01) + 0 + 0 + 4/(9+0.01)) / 4.
    assert metrics.relmse(REF, TEST) == pytest.approx((100.0 + 4.0 / 9.01) / 4.0, rel=1e-14)
    assert metrics.relmse(REF, TEST, eps=1.0) == pytest.approx((1.0 + 4.0 / 10.0) / 4.0, rel=1e-14)
    # PSNR with the default peak = reference max = 3.
    assert metrics.psnr(REF, TEST) == pytest.approx(10 * math.log10(9.0 / 1.25), rel=1e-14)
    assert metrics.psnr(REF, TEST, peak=1.0) == pytest.approx(10 * math.log10(1.0 / 1.25), rel=1e-14)
    # Means 1.5 and 2.25.
    assert metrics.mean_difference(REF, TEST) == pytest.approx(0.75, rel=1e-15)
    assert metrics.mean_bias(REF, TEST) == pytest.approx(2.25 / 1.5 - 1.0, rel=1e-14)


def test_mask_selects_pixels():
    mask = np.array([[False, False], [True, True]])
    # Only differences 0 and 2 remain.
    assert metrics.mse(REF, TEST, mask=mask) == pytest.approx(2.0, rel=1e-15)
    assert metrics.psnr(REF, TEST, mask=mask) == pytest.approx(10 * math.log10(9.0 / 2.0), rel=1e-14)
    one = np.array([[True, False], [False, False]])
    assert metrics.rmse(REF, TEST, mask=one) == pytest.approx(1.0, rel=1e-15)


def test_channels_are_averaged_and_grey_shapes_are_equivalent():
    ref = np.zeros((2, 2, 3))
    test = ref.copy()
    test[0, 0] = [3.0, 0.0, 0.0]
    assert metrics.mse(ref, test) == pytest.approx(9.0 / 12.0, rel=1e-15)
    grey = np.arange(6.0).reshape(2, 3)
    assert metrics.rmse(grey, grey[:, :, None] + 1.0) == pytest.approx(1.0, rel=1e-15)


def test_error_maps_average_to_the_metrics(rgb_pair):
    ref, test = rgb_pair
    se = metrics.squared_error_map(ref, test)
    rse = metrics.relative_squared_error_map(ref, test)
    assert se.shape == ref.shape[:2] and rse.shape == ref.shape[:2]
    assert se.mean() == pytest.approx(metrics.mse(ref, test), rel=1e-12)  # summation order only
    assert rse.mean() == pytest.approx(metrics.relmse(ref, test), rel=1e-12)
    np.testing.assert_allclose(se, np.mean((test - ref) ** 2, axis=2), rtol=1e-15)
    mask = np.zeros(ref.shape[:2], bool)
    mask[3:9, 2:5] = True
    masked_map = metrics.squared_error_map(ref, test, mask=mask)
    assert np.all(masked_map[~mask] == 0.0)
    assert masked_map[mask].mean() == pytest.approx(metrics.mse(ref, test, mask=mask), rel=1e-12)


def test_ssim_agrees_with_scikit_image(rgb_pair):
    ref, test = rgb_pair
    dr = ref.max() - ref.min()
    expected = structural_similarity(ref, test, data_range=dr, channel_axis=-1)
    # Dividing by data_range before calling changes only rounding.
    assert metrics.ssim(ref, test) == pytest.approx(expected, rel=1e-9)
    expected_g = structural_similarity(ref, test, data_range=4.0, channel_axis=-1, gaussian_weights=True)
    assert metrics.ssim(ref, test, data_range=4.0, gaussian_weights=True) == pytest.approx(expected_g, rel=1e-9)
    grey_expected = structural_similarity(ref[:, :, 1], test[:, :, 1], data_range=2.0)
    assert metrics.ssim(ref[:, :, 1], test[:, :, 1], data_range=2.0) == pytest.approx(grey_expected, rel=1e-9)


def test_ssim_mask_averages_the_library_map_inside_the_border(rgb_pair):
    ref, test = rgb_pair
    _, smap = structural_similarity(ref, test, data_range=2.0, channel_axis=-1, full=True)
    smap = smap.mean(axis=2)
    mask = np.zeros(ref.shape[:2], bool)
    mask[5:12, 4:15] = True  # entirely interior: 3-pixel border for win_size 7
    assert metrics.ssim(ref, test, data_range=2.0, mask=mask) == pytest.approx(smap[mask].mean(), rel=1e-9)
    # A full mask reproduces the library's cropped mean.
    full = np.ones(ref.shape[:2], bool)
    assert metrics.ssim(ref, test, data_range=2.0, mask=full) == pytest.approx(
        metrics.ssim(ref, test, data_range=2.0), rel=1e-12)


def test_relmse_zero_reference_is_finite():
    ref = np.zeros((3, 3))
    test = np.full((3, 3), 0.1)
    assert metrics.relmse(ref, test) == pytest.approx(0.01 / 0.01, rel=1e-14)


def test_huge_hdr_values_do_not_overflow():
    ref = np.full((8, 8, 3), 1e30)
    test = ref * 1.5
    assert metrics.rmse(ref, test) == pytest.approx(0.5e30, rel=1e-14)
    assert metrics.mse(ref, test) == pytest.approx(0.25e60, rel=1e-14)
    assert metrics.relmse(ref, test) == pytest.approx(0.25, rel=1e-12)
    assert metrics.psnr(ref, test) == pytest.approx(20 * math.log10(1e30 / 0.5e30), rel=1e-12)
    # Values whose squares overflow float64 still give a finite RMSE and relMSE.
    big = np.full((2, 2), 1e200)
    assert metrics.rmse(big, 2 * big) == pytest.approx(1e200, rel=1e-14)
    assert metrics.relmse(big, 2 * big) == pytest.approx(1.0, rel=1e-12)
    near_max = np.full((8, 8), 1e307)
    assert metrics.mean_difference(near_max, 1.5 * near_max) == pytest.approx(0.5e307, rel=1e-14)
    assert metrics.mean_bias(near_max, 1.5 * near_max) == pytest.approx(0.5, rel=1e-14)
    ramp = np.linspace(0, 1e200, 64).reshape(8, 8)
    assert metrics.ssim(ramp, ramp) == pytest.approx(1.0, abs=1e-12)  # rounding only


def test_one_pixel_and_one_row_images():
    assert metrics.rmse([[2.0]], [[5.0]]) == pytest.approx(3.0, rel=1e-15)
    row_r, row_t = np.zeros((1, 5)), np.array([[0.0, 0.0, 0.0, 0.0, 5.0]])
    assert metrics.mse(row_r, row_t) == pytest.approx(5.0, rel=1e-15)
