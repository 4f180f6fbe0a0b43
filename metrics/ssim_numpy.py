"""The SSIM map as scikit-image's ``structural_similarity`` computes it, in NumPy alone.

scikit-image brings SciPy's ``ndimage`` for its window filters, and importing the two took
about 0.55 s of every ``ssgi compare`` and ``ssgi report`` process here (0.5-0.7 s beside
NumPy's own, on a quiet machine). The windows are separable, so two passes of weighted shifts
over a symmetric padding (SciPy's ``reflect`` mode) give the same local means; only the order
of the additions differs. :mod:`tests.metrics.test_ssim_numpy` holds the map and its
mean to scikit-image's within 1e-12 (uniform and Gaussian windows, one and three channels).

The constants are scikit-image's defaults: K1 = 0.01, K2 = 0.03, the sample covariance
(``NP / (NP - 1)``), and for the Gaussian window sigma = 1.5 truncated at 3.5 sigma.
"""
from __future__ import annotations

import numpy as np

K1, K2 = 0.01, 0.03
GAUSSIAN_SIGMA = 1.5
GAUSSIAN_TRUNCATE = 3.5


def gaussian_radius() -> int:
    """The Gaussian window's radius as SciPy's ``gaussian_filter`` rounds it."""
    return int(GAUSSIAN_TRUNCATE * GAUSSIAN_SIGMA + 0.5)


def _weights(win_size: int, gaussian: bool) -> np.ndarray:
    """The 1-D window. scikit-image's Gaussian filter takes its radius from sigma and the
    truncation alone: ``win_size`` then sets only the covariance's NP and the border."""
    if not gaussian:
        return np.full(win_size, 1.0 / win_size)
    r = gaussian_radius()
    x = np.arange(-r, r + 1, dtype=np.float64)
    w = np.exp(-0.5 * (x / GAUSSIAN_SIGMA) ** 2)
    return w / w.sum()


def _taps(src: np.ndarray, weights: np.ndarray, axis: int, n: int,
          uniform: bool) -> np.ndarray:
    """``n`` outputs along ``axis`` (0 or 1) of the sum over k of ``weights[k]`` times ``src``
    shifted by k; uniform weights are left out (the caller scales once)."""
    def shifted(k):
        return src[k:k + n] if axis == 0 else src[:, k:k + n]

    out = shifted(0).copy() if uniform else np.multiply(shifted(0), weights[0])
    tmp = None if uniform else np.empty_like(out)
    for k in range(1, len(weights)):
        np.add(out, shifted(k) if uniform else np.multiply(shifted(k), weights[k], out=tmp),
               out=out)
    return out


def _local_mean(plane: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The (H, W, C) ``plane`` filtered by ``weights`` along H, then along W.

    In place, one tap at a time: a temporary per tap had made it 3x slower than SciPy's
    filters and 6x heavier. Uniform weights are summed and scaled once."""
    r = len(weights) // 2
    h, w = plane.shape[:2]
    p = np.pad(plane, [(r, r), (r, r), (0, 0)], mode="symmetric")
    uniform = bool(np.all(weights == weights[0]))
    out = _taps(_taps(p, weights, 0, h, uniform), weights, 1, w, uniform)
    if uniform:
        out *= weights[0] * weights[0]  # both passes
    return out


def ssim_map(x: np.ndarray, y: np.ndarray, *, win_size: int, data_range: float,
             gaussian: bool) -> np.ndarray:
    """The (H, W, C) SSIM map of float64 images ``x`` and ``y`` (H, W, C), per channel.

    The caller checks what scikit-image checks (equal shapes, an odd window no larger than
    either side, a positive finite range): this is the arithmetic only."""
    np_ = win_size ** 2  # the window's pixel count: scikit-image's NP for a 2-D image
    cov_norm = np_ / (np_ - 1)
    weights = _weights(win_size, gaussian)
    ux, uy = _local_mean(x, weights), _local_mean(y, weights)
    uxx, uyy, uxy = (_local_mean(v, weights) for v in (x * x, y * y, x * y))
    vx = cov_norm * (uxx - ux * ux)
    vy = cov_norm * (uyy - uy * uy)
    vxy = cov_norm * (uxy - ux * uy)
    c1 = (K1 * data_range) ** 2
    c2 = (K2 * data_range) ** 2
    a1, a2 = 2 * ux * uy + c1, 2 * vxy + c2
    b1, b2 = ux ** 2 + uy ** 2 + c1, vx + vy + c2
    return (a1 * a2) / (b1 * b2)


def mean_ssim(smap: np.ndarray, win_size: int) -> float:
    """The map's mean as scikit-image takes it: without a border of ``(win_size - 1) // 2``
    pixels, per channel, then over the channels."""
    pad = (win_size - 1) // 2
    h, w = smap.shape[:2]
    inner = smap[pad:h - pad, pad:w - pad]
    return float(np.mean([inner[..., c].mean(dtype=np.float64) for c in range(smap.shape[2])]))
