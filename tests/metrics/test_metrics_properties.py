"""Property-based checks (hypothesis): symmetry, scaling, monotonicity and numerical stability."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import metrics
from metrics import MetricInputError

# Few examples, no deadline: SSIM/FLIP calls vary in time, and the suite must stay fast on 2 cores.
FAST = settings(max_examples=40, deadline=None)
SLOW = settings(max_examples=10, deadline=None)

shapes = st.tuples(st.integers(1, 9), st.integers(1, 9), st.sampled_from([1, 3]))
values = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def image_pairs(draw, elements=values, shape=shapes):
    h, w, c = draw(shape)
    a = draw(arrays(np.float64, (h, w, c), elements=elements))
    b = draw(arrays(np.float64, (h, w, c), elements=elements))
    return a, b


@st.composite
def masks_for(draw, shape):
    m = draw(arrays(np.bool_, shape[:2]))
    if not m.any():
        m.flat[draw(st.integers(0, m.size - 1))] = True
    return m


@FAST
@given(image_pairs())
def test_rmse_is_symmetric_and_nonnegative(pair):
    a, b = pair
    assert metrics.rmse(a, b) == pytest.approx(metrics.rmse(b, a), rel=1e-12)  # rounding of the rescale
    assert metrics.rmse(a, b) >= 0.0


@FAST
@given(image_pairs(), st.floats(1e-3, 1e3))
def test_rmse_scales_linearly(pair, scale):
    a, b = pair
    assert metrics.rmse(scale * a, scale * b) == pytest.approx(scale * metrics.rmse(a, b), rel=1e-9, abs=1e-300)


@FAST
@given(image_pairs(elements=st.floats(0, 100)), st.floats(0.01, 10), st.floats(1.01, 4))
def test_more_error_gives_larger_rmse_and_relmse_and_lower_psnr(pair, offset, factor):
    ref, _ = pair
    small = ref + offset
    large = ref + offset * factor
    assert metrics.rmse(ref, large) > metrics.rmse(ref, small)
    assert metrics.relmse(ref, large) > metrics.relmse(ref, small)
    assert metrics.psnr(ref, large, peak=1.0) < metrics.psnr(ref, small, peak=1.0)


@FAST
@given(image_pairs(), st.data())
def test_masked_rmse_equals_rmse_of_the_selected_pixels(pair, data):
    a, b = pair
    m = data.draw(masks_for(a.shape))
    expected = metrics.rmse(a[m][None], b[m][None])
    assert metrics.rmse(a, b, mask=m) == pytest.approx(expected, rel=1e-12)


@FAST
@given(image_pairs(elements=st.floats(0, 10)))
def test_zeros_in_the_reference_keep_relmse_finite(pair):
    ref, test = pair
    ref[..., 0] = 0.0
    v = metrics.relmse(ref, test)
    assert math.isfinite(v) and v >= 0
    assert np.isfinite(metrics.relative_squared_error_map(ref, test)).all()


@FAST
@given(image_pairs(elements=st.floats(1e25, 1e30)))
def test_huge_hdr_values_stay_finite(pair):
    a, b = pair
    for fn in (metrics.rmse, metrics.mse, metrics.relmse, metrics.psnr, metrics.mean_difference, metrics.mean_bias):
        assert math.isfinite(fn(a, b)) or (fn is metrics.psnr and np.array_equal(a, b))


@FAST
@given(image_pairs(elements=st.floats(1e160, 1e300)))
def test_beyond_float64_squares_rmse_is_finite_or_mse_refused(pair):
    a, b = pair
    assert math.isfinite(metrics.rmse(a, b))
    try:
        assert math.isfinite(metrics.mse(a, b))
    except MetricInputError as e:
        assert "overflows float64" in str(e)


@FAST
@given(st.integers(1, 12), st.floats(0, 10), st.floats(0, 10))
def test_one_pixel_mask_and_one_row_images(n, x, y):
    ref = np.full((1, n, 3), x)
    test = np.full((1, n, 3), y)
    m = np.zeros((1, n), bool)
    m[0, n - 1] = True
    assert metrics.rmse(ref, test, mask=m) == pytest.approx(abs(x - y), rel=1e-12, abs=1e-300)


@SLOW
@given(image_pairs(elements=st.floats(0, 50), shape=st.tuples(st.integers(1, 12), st.integers(1, 12), st.just(3))))
def test_flip_is_bounded_and_small_images_follow_the_stated_rule(pair):
    a, b = pair
    v = metrics.flip_hdr(a, b)
    assert 0.0 <= v <= 1.0
    h, w = a.shape[:2]
    if min(h, w) < metrics.SSIM_WIN_SIZE:
        with pytest.raises(MetricInputError, match="SSIM needs images at least 7x7"):
            metrics.ssim(a, b, data_range=50.0)
    else:
        assert -1.0 <= metrics.ssim(a, b, data_range=50.0) <= 1.0


@SLOW
@given(image_pairs(elements=st.floats(0, 1), shape=st.tuples(st.integers(7, 16), st.integers(7, 16), st.just(3))))
def test_ssim_and_flip_of_identical_images(pair):
    a, _ = pair
    assert metrics.flip_hdr(a, a) == 0.0
    assert metrics.flip_ldr(a, a) == 0.0
    assert metrics.ssim(a, a, data_range=1.0) == pytest.approx(1.0, abs=1e-9)  # rounding only


def test_bound_problem_names_bounds_a_black_output_passes():
    """What the bound ranges claim holds for a real image: black's relmse < 1, |bias| = 1."""
    ref = np.random.default_rng(3).random((8, 8, 3)) * 100
    black = np.zeros_like(ref)
    assert metrics.relmse(ref, black) < 1.0 and metrics.mean_bias(ref, black) == -1.0
    assert metrics.bound_problem("relmse", "max", 1.0) and not metrics.bound_problem("relmse", "max", 0.99)
    assert metrics.bound_problem("mean_bias", "max", 1.0) and not metrics.bound_problem("mean_bias", "max", 0.99)
    assert metrics.bound_problem("flip_hdr", "max", 1.0)
    assert metrics.bound_problem("rmse", "max", -1e-9) and not metrics.bound_problem("rmse", "max", 1e9)
    assert metrics.bound_problem("ssim", "min", 0.0) and not metrics.bound_problem("ssim", "min", 1.0)


@pytest.mark.parametrize("size", [7, 4096, 4097, 128 * 128 * 3])
def test_stable_sum_gives_the_same_bits_wherever_the_array_sits(size):
    import math

    from metrics.reduce import stable_sum

    x = np.random.default_rng(size).lognormal(0.0, 3.0, size)
    sums = set()
    for offset in range(0, 17):  # aligned and misaligned float64 views of the same values
        raw = np.empty(x.size * 8 + 32, np.uint8)
        view = np.ndarray(x.shape, np.float64, buffer=raw, offset=offset)
        view[:] = x
        sums.add(stable_sum(view))
    assert len(sums) == 1, sums
    exact = math.fsum(x.tolist())
    assert abs(sums.pop() - exact) <= 4 * np.spacing(exact)  # column sums then fsum: a few ulp


def test_stable_sum_of_finite_values_whose_partial_sums_overflow():
    """math.fsum raised OverflowError (out of the metrics' own error type) for finite values
    whose running sum passes float64's range, whatever the whole."""
    from metrics.reduce import stable_sum

    assert stable_sum([1e308, 1e308, -1e308]) == 1e308
    assert stable_sum(np.full(5000, 1e308)) == np.inf
    assert stable_sum(np.r_[np.full(3000, 1e308), np.full(3000, -1e308)]) == 0.0
    with np.errstate(over="ignore"):  # numpy's own reduction of the variances says so
        assert metrics.noise_floor("mse", np.zeros((4, 4, 3)), np.full((4, 4, 3), 1e308)) == np.inf


def test_psnr_is_undefined_against_a_black_reference_as_ssim_and_mean_bias_are():
    from metrics.evaluate import defined_metrics

    names, undefined = defined_metrics(("rmse", "relmse", "psnr", "ssim", "mean_bias"),
                                       np.zeros((16, 16, 3)))
    assert names == ("rmse", "relmse") and set(undefined) == {"psnr", "ssim", "mean_bias"}
    assert "its default peak (the maximum) is 0" in undefined["psnr"]
    # so the pipeline's evaluation of what is defined runs, where it had raised for psnr
    assert len(metrics.evaluate(np.zeros((16, 16, 3)), None, np.full((16, 16, 3), 0.1),
                                metrics=names)) == 2
