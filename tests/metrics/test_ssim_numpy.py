"""metrics.ssim_numpy against scikit-image, the implementation it replaces (an independent one:
SciPy's running-sum and Gaussian filters, not our shifted sums)."""
from __future__ import annotations

import numpy as np
import pytest
from skimage.metrics import structural_similarity

import metrics
from metrics import ssim_numpy

# Uniform windows (7: the default) and Gaussian ones (11: the default; any other win_size
# changes only the covariance's NP and the border, as in scikit-image)
WINDOWS = [(7, False), (3, False), (5, False), (11, True), (3, True), (7, True)]
SHAPES = [(16, 16, 3), (7, 9, 1), (5, 6, 3), (33, 20, 3), (128, 128, 3)]


def _skimage(x, y, win, gaussian):
    kw = dict(win_size=win, data_range=1.0, gaussian_weights=gaussian, full=True)
    if x.shape[2] == 1:
        m, s = structural_similarity(x[..., 0], y[..., 0], **kw)
        return m, s[..., None]
    return structural_similarity(x, y, channel_axis=-1, **kw)


# A window larger than the image is refused before the arithmetic (metrics.ssim)
CASES = [(shape, win, g) for shape in SHAPES for win, g in WINDOWS if win <= min(shape[:2])]


@pytest.mark.parametrize("shape,win,gaussian", CASES,
                         ids=[f"{'x'.join(map(str, s))}-{w}{'g' if g else 'u'}"
                              for s, w, g in CASES])
def test_the_map_and_its_mean_are_scikit_images(shape, win, gaussian):
    rng = np.random.default_rng(sum(shape) * 31 + win)
    x = rng.random(shape)
    y = np.clip(x + rng.normal(0.0, 0.1, shape), 0.0, None)
    want, want_map = _skimage(x, y, win, gaussian)
    got_map = ssim_numpy.ssim_map(x, y, win_size=win, data_range=1.0, gaussian=gaussian)
    # Only the order of the additions differs: rounding, some 1e-13 at most here
    np.testing.assert_allclose(got_map, want_map, rtol=0, atol=1e-12)
    assert ssim_numpy.mean_ssim(got_map, win) == pytest.approx(want, abs=1e-12)


def test_a_large_offset_loses_digits_as_scikit_images_does():
    """uxx - ux^2 cancels: with values 1000 times the range, either implementation keeps about
    8 digits of the map (measured: 2.6e-8 apart; the means 1.0e-10). A comparison's images are
    divided by their own range and start near 0, where the two agree to 1e-13."""
    rng = np.random.default_rng(7)
    x = 1000.0 + rng.random((64, 64, 3))
    y = x + rng.normal(0.0, 0.05, x.shape)
    want, want_map = _skimage(x, y, 7, False)
    got_map = ssim_numpy.ssim_map(x, y, win_size=7, data_range=1.0, gaussian=False)
    np.testing.assert_allclose(got_map, want_map, rtol=0, atol=1e-6)
    assert ssim_numpy.mean_ssim(got_map, 7) == pytest.approx(want, abs=1e-8)


def test_the_metric_is_scikit_images_on_a_rendered_pair():
    """Through metrics.ssim as a comparison calls it (its own data range, HDR values)."""
    rng = np.random.default_rng(3)
    ref = rng.gamma(0.6, 2.0, (48, 40, 3))
    test = ref * rng.uniform(0.7, 1.2, ref.shape)
    dr = ref.max() - ref.min()
    want = structural_similarity(ref / dr, test / dr, data_range=1.0, channel_axis=-1)
    assert metrics.ssim(ref, test) == pytest.approx(want, abs=1e-12)
    assert metrics.ssim(ref, ref) == 1.0


def test_a_comparison_imports_neither_scikit_image_nor_matplotlib():
    """They had cost about 0.75 s of each `ssgi compare` and `ssgi report` process."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\nimport metrics\nfrom reports import images\n"
            "x = np.random.default_rng(0).random((16, 16, 3))\n"
            "metrics.ssim(x, x * 0.9)\nimages.heatmap(x[..., 0])\n"
            "print(sorted(m for m in ('skimage', 'scipy', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
