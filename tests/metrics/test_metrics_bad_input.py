"""Every refused input raises MetricInputError with a message that states the rule and echoes the value."""

import numpy as np
import pytest

import metrics
from metrics import MetricInputError

POINTWISE = [metrics.mse, metrics.rmse, metrics.relmse, metrics.psnr, metrics.mean_bias,
             metrics.mean_difference, metrics.ssim, metrics.flip_hdr]


def test_error_class_is_a_value_error():
    assert issubclass(MetricInputError, ValueError)


@pytest.mark.parametrize("fn", POINTWISE)
def test_mismatched_shapes(fn):
    with pytest.raises(MetricInputError,
                       match=r"reference shape \(4, 5, 3\) != test shape \(4, 6, 3\); metrics compare images of equal shape"):
        fn(np.ones((4, 5, 3)), np.ones((4, 6, 3)))


@pytest.mark.parametrize("fn", POINTWISE)
def test_mismatched_channel_counts(fn):
    with pytest.raises(MetricInputError, match=r"reference has 3 channel\(s\) != test 1"):
        fn(np.ones((8, 8, 3)), np.ones((8, 8)))


@pytest.mark.parametrize("fn", POINTWISE)
def test_non_finite_pixels_are_counted(fn):
    test = np.ones((8, 8, 3))
    test[0, 0, 0] = np.nan
    test[1, 2, :] = np.inf
    test[3, 3, 2] = -np.inf
    with pytest.raises(MetricInputError,
                       match=r"test has 3 non-finite pixels \(NaN/Inf\); metrics refuse non-finite input"):
        fn(np.ones((8, 8, 3)), test)
    with pytest.raises(MetricInputError, match=r"reference has 3 non-finite pixels"):
        fn(test, np.ones((8, 8, 3)))


@pytest.mark.parametrize("fn", POINTWISE)
def test_empty_mask(fn):
    img = np.ones((8, 8, 3))
    with pytest.raises(MetricInputError, match=r"mask selects 0 of 64 pixels"):
        fn(img, img, mask=np.zeros((8, 8), bool))


def test_mask_dtype_and_shape():
    img = np.ones((4, 4))
    with pytest.raises(MetricInputError, match=r"mask dtype int64 is not bool"):
        metrics.rmse(img, img, mask=np.ones((4, 4), np.int64))
    with pytest.raises(MetricInputError, match=r"mask shape \(4, 3\) != image shape \(4, 4\)"):
        metrics.rmse(img, img, mask=np.ones((4, 3), bool))


@pytest.mark.parametrize("bad", [np.ones((2, 2, 2)), np.ones((2, 2, 4)), np.ones(5), np.ones((2, 2, 3, 1)),
                                 np.ones((0, 3)), np.ones((2, 2), complex), np.ones((2, 2), bool),
                                 np.array([["a", "b"]])])
def test_not_an_image(bad):
    with pytest.raises(MetricInputError, match="reference"):
        metrics.rmse(bad, bad)


def test_integer_and_float32_images_are_accepted():
    assert metrics.rmse(np.zeros((2, 2), np.uint8), np.full((2, 2), 3, np.int32)) == 3.0
    assert metrics.rmse(np.zeros((2, 2), np.float32), np.full((2, 2), 0.5, np.float16)) == 0.5


def test_nonpositive_parameters():
    img = np.ones((8, 8))
    with pytest.raises(MetricInputError, match=r"relMSE eps = 0"):
        metrics.relmse(img, img, eps=0)
    with pytest.raises(MetricInputError, match=r"PSNR peak = -1"):
        metrics.psnr(img, img, peak=-1)
    # float(True) is 1.0: a flag passed where a number belongs had given relMSE eps 1, 0 dB
    with pytest.raises(MetricInputError, match=r"relMSE eps = True is not a number"):
        metrics.relmse(img, img, eps=True)
    with pytest.raises(MetricInputError, match=r"PSNR peak = True is not a number"):
        metrics.psnr(img, img, peak=True)
    with pytest.raises(MetricInputError, match=r"PSNR peak defaults to the reference maximum, which is 0"):
        metrics.psnr(np.zeros((2, 2)), np.ones((2, 2)))
    with pytest.raises(MetricInputError, match=r"mean_bias .* needs a reference mean > 0"):
        metrics.mean_bias(np.zeros((2, 2)), np.ones((2, 2)))


def test_ssim_size_and_range_rules():
    with pytest.raises(MetricInputError, match=r"SSIM needs images at least 7x7 \(win_size\); got 1x9"):
        metrics.ssim(np.ones((1, 9)), np.ones((1, 9)))
    with pytest.raises(MetricInputError, match=r"SSIM needs images at least 11x11"):
        metrics.ssim(np.ones((9, 9)), np.ones((9, 9)), gaussian_weights=True)
    with pytest.raises(MetricInputError, match=r"constant reference"):
        metrics.ssim(np.ones((8, 8)), np.ones((8, 8)))
    with pytest.raises(MetricInputError, match=r"win_size = 4"):
        metrics.ssim(np.eye(8), np.eye(8), win_size=4)
    border = np.zeros((8, 8), bool)
    border[0, 0] = True
    with pytest.raises(MetricInputError, match=r"SSIM border"):
        metrics.ssim(np.eye(8), np.eye(8), mask=border)


def test_difference_overflow_is_refused():
    big = np.finfo(np.float64).max
    with pytest.raises(MetricInputError, match="overflows float64"):
        metrics.rmse(np.full((2, 2), big), np.full((2, 2), -big))
    with pytest.raises(MetricInputError, match="MSE overflows float64"):
        metrics.mse(np.zeros((2, 2)), np.full((2, 2), 1e200))


def test_variance_layer_rules():
    ref = np.ones((4, 4, 3))
    with pytest.raises(MetricInputError, match=r"reference variance has 1 pixel with negative values"):
        v = np.zeros((4, 4, 3))
        v[0, 0, 0] = -1e-3
        metrics.noise_floor("rmse", ref, v)
    with pytest.raises(MetricInputError, match=r"reference variance shape \(4, 4\) does not match image shape \(4, 4, 3\)"):
        metrics.noise_floor("rmse", ref, np.zeros((4, 4)))
    with pytest.raises(MetricInputError, match=r"reference variance has 1 non-finite pixel "):
        v = np.zeros((4, 4, 3))
        v[1, 1, 1] = np.nan
        metrics.noise_floor("rmse", ref, v)
