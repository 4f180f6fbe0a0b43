"""HDR-FLIP and LDR-FLIP in numpy, equal to NVIDIA's ``flip-evaluator`` within 1e-4.

The same pipeline as the official package (Andersson et al. 2020, 2021): per exposure, tone
map, clamp, linear RGB to YCxCz, the CSF filters (one Gaussian for Y and Cx, a sum of two for
Cz), back to linear RGB clamped to [0, 1], CIELab with the Hunt adjustment, HyAB, the colour
remap; the edge and point detectors on the normalised Y; ``colour ** (1 - feature)``; the
maximum over exposures. Borders clamp to the edge, as the package does.

What makes it fast is how the separable filters run: every 1-D pass is a product with the
filter's band matrix (the clamped border folded into its first and last columns), taken in
row blocks so that each product reads only the rows the block's band touches, and all
exposures of a group and every filter of a channel go through one BLAS call per block. Rows
run in strips of whole blocks (with the rows their bands read) and exposures in groups, both
about CHUNK_ELEMENTS elements per plane, so that a strip's planes stay in the cache; groups
run on a thread each.
Everything is float32, as in the package; the sums run in another order, so results agree to
rounding, not bit for bit (``tests/metrics/test_metrics_flip_numpy.py`` holds the figures).

Inputs are not validated here: :mod:`metrics.flip` checks them before calling either
implementation.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

F32 = np.float32

# FLIP's constants (the paper's names): colour exponent, the colour remap's knee (fraction of
# the maximum distance and the value it maps to), the feature filter's width in degrees and
# the feature exponent.
GQC, GPC, GPT, GW, GQF = 0.7, 0.4, 0.95, 0.082, 0.5
# The CSF Gaussians a * sqrt(pi / b) * exp(-pi^2 x^2 / b) for Y, Cx, Cz; Cz's is a sum of two.
_A1, _B1 = (1.0, 1.0, 34.1), (0.0047, 0.0053, 0.04)
_A2, _B2 = (0.0, 0.0, 13.5), (1e-5, 1e-5, 0.025)
# D65 white, linear sRGB <-> XYZ.
_WHITE = np.array([0.950428545, 1.0, 1.088900371])
_RGB2XYZ = np.array([[10135552 / 24577794, 8788810 / 24577794, 4435075 / 24577794],
                     [2613072 / 12288897, 8788810 / 12288897, 887015 / 12288897],
                     [1425312 / 73733382, 8788810 / 73733382, 70074185 / 73733382]])
_XYZ2RGB = np.array([[3.241003275, -1.537398934, -0.498615861],
                     [-0.969224334, 1.875930071, 0.041554224],
                     [0.055639423, -0.204011202, 1.057148933]])
# Tone mappers as (c0 x^2 + c1 x + c2) / (c3 x^2 + c4 x + c5); ACES carries the 0.6 pre-exposure.
TONEMAP_COEFFICIENTS = {
    "aces": (0.6 * 0.6 * 2.51, 0.6 * 0.03, 0.0, 0.6 * 0.6 * 2.43, 0.6 * 0.59, 0.14),
    "hable": (0.231683, 0.013791, 0.0, 0.18, 0.3, 0.018),
}
#: Output rows (or columns) per BLAS product: each reads BLOCK + 2 * radius inputs.
BLOCK = 48
#: Elements per plane stack of an exposure group, and per strip of rows within it.
CHUNK_ELEMENTS = 1 << 16


def _lab_f(t):
    d = 6.0 / 29.0
    return np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4.0 / 29.0)


def _hunt_lab(rgb):
    lab = _lab_f((_RGB2XYZ @ rgb) / _WHITE[:, None])
    ell = 116 * lab[1] - 16
    return np.array([ell, 0.01 * ell * 500 * (lab[0] - lab[1]), 0.01 * ell * 200 * (lab[1] - lab[2])])


@functools.lru_cache(maxsize=None)
def colour_limits() -> tuple[float, float]:
    """``cmax`` (HyAB between green and blue, Hunt-adjusted, to the power ``GQC``) and the
    remap's knee ``GPC * cmax``."""
    green, blue = _hunt_lab(np.eye(3)[:, 1:2]), _hunt_lab(np.eye(3)[:, 2:3])
    d = green - blue
    cmax = float((abs(d[0, 0]) + np.hypot(d[1, 0], d[2, 0])) ** GQC)
    return cmax, GPC * cmax


def spatial_filters(ppd: float) -> tuple[np.ndarray, ...]:
    """The 1-D CSF taps (Y, Cx, Cz first Gaussian, Cz second Gaussian), each of 2r + 1 taps
    with r = ceil(3 sqrt(max b / (2 pi^2)) ppd); Y and Cx sum to 1, Cz's pair to a 2-D sum 1."""
    radius = int(np.ceil(3.0 * np.sqrt(max(_B1 + _B2) / (2 * np.pi ** 2)) * ppd))
    x2 = ((np.arange(-radius, radius + 1) / ppd) ** 2)

    def gauss(a, b, root=False):
        scale = a * np.sqrt(np.pi / b)
        return (np.sqrt(scale) if root else scale) * np.exp(-np.pi ** 2 * x2 / b)

    g_y, g_cx = gauss(_A1[0], _B1[0]), gauss(_A1[1], _B1[1])
    g_cz1, g_cz2 = gauss(_A1[2], _B1[2], True), gauss(_A2[2], _B2[2], True)
    cz_norm = np.hypot(g_cz1.sum(), g_cz2.sum())
    return g_y / g_y.sum(), g_cx / g_cx.sum(), g_cz1 / cz_norm, g_cz2 / cz_norm


def feature_filters(ppd: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gaussian (sum 1), first and second derivative (positive taps sum to 1, negative to -1)
    of standard deviation ``GW / 2 * ppd`` pixels, radius ceil(3 sigma)."""
    sigma = 0.5 * GW * ppd
    radius = int(np.ceil(3.0 * sigma))
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-x * x / (2 * sigma * sigma))
    dg, ddg = -x * g, (x * x / (sigma * sigma) - 1.0) * g

    def signed_unit(w):
        pos, neg = w[w > 0].sum(), -w[w < 0].sum()
        return np.where(w > 0, w / pos, w / neg)

    return g / g.sum(), signed_unit(dg), signed_unit(ddg)


def band_matrix(n: int, taps: np.ndarray, rows: slice = slice(None), cols: slice = slice(None)) -> np.ndarray:
    """The (n, n) matrix M with (M @ x)[i] = sum_k taps[k] x[clamp(i + k - r, 0, n - 1)] (the
    correlation with `taps`, radius r, under clamp-to-edge borders), or its block
    ``M[rows, cols]``, which must hold every tap of its rows."""
    r = len(taps) // 2
    i = np.arange(n)[rows]
    lo = range(n)[cols].start if n else 0
    width = len(range(n)[cols])
    m = np.zeros((len(i), width))
    at = np.clip(i[:, None] + np.arange(-r, r + 1)[None, :], 0, n - 1) - lo
    if at.size and (at.min() < 0 or at.max() >= width):
        raise ValueError(f"block {rows}, {cols} of a {n}x{n} band of radius {r} misses taps")
    np.add.at(m, (np.repeat(np.arange(len(i)), len(taps)), at.ravel()), np.tile(taps, len(i)))
    return m


def _blocks(n: int, radius: int):
    """(b0, b1, lo, hi): BLOCK outputs and the inputs their band of `radius` reads."""
    for b0 in range(0, n, BLOCK):
        b1 = min(n, b0 + BLOCK)
        yield b0, b1, max(0, b0 - radius), min(n, b1 + radius)


@functools.lru_cache(maxsize=8)
def _filters(ppd: float, h: int, w: int):
    """Per filter, spatial (Y, Cx, Cz1, Cz2) then feature (g, dg, ddg), the blocks of its band
    matrix (only the blocks: the matrix itself would be n^2): along the height as
    (b1 - b0, hi - lo) row operators, along the width transposed, as (hi - lo, b1 - b0) right
    operators; and both axes' blocks as (index, b0, b1, lo, hi)."""
    taps = spatial_filters(ppd) + feature_filters(ppd)
    radius = max(len(t) // 2 for t in taps)

    def blocks(n, transpose):
        where = [(k, *b) for k, b in enumerate(_blocks(n, radius))]
        mats = tuple([np.ascontiguousarray(m.T if transpose else m, dtype=F32)
                      for m in (band_matrix(n, t, slice(b0, b1), slice(lo, hi))
                                for _, b0, b1, lo, hi in where)] for t in taps)
        return mats, where

    (vert, vblocks), (horiz, hblocks) = blocks(h, False), blocks(w, True)
    return vert, horiz, vblocks, hblocks


def _filter_rows(x: np.ndarray, mats, outs, blocks, x_first: int = 0, out_first: int = 0) -> None:
    """outs[i] = M_i @ x along axis 0, for the output rows of `blocks`; row 0 of `x` is the
    image's row `x_first`, row 0 of each output its row `out_first`."""
    for k, b0, b1, lo, hi in blocks:
        src = x[lo - x_first:hi - x_first]
        for m, out in zip(mats, outs):
            np.matmul(m[k], src, out=out[b0 - out_first:b1 - out_first])


def _filter_cols(x: np.ndarray, mats_t, outs, blocks) -> None:
    """outs[i] = x @ M_i^T along axis 1 (the transposed blocks of each band matrix)."""
    for k, b0, b1, lo, hi in blocks:
        src = x[:, lo:hi]
        for mt, out in zip(mats_t, outs):
            np.matmul(src, mt[k], out=out[:, b0:b1])


def _colour_matrices():
    """Affine maps, composed in float64: linear RGB -> (y/Yw, Y, Cx, Cz) before the filters
    (y/Yw is the feature detectors' normalised Y), filtered (Y, Cx, Cz) -> linear RGB after
    them, and linear RGB -> XYZ over the white point (CIELab's input)."""
    to_white = _RGB2XYZ / _WHITE[:, None]
    ycc = np.array([[0, 116, 0], [500, -500, 0], [0, 200, -200]]) @ to_white
    before = np.vstack([to_white[1], ycc]), np.array([0.0, -16.0, 0.0, 0.0])
    # (Y, Cx, Cz) -> (X, Y, Z): y = (Y + 16) / 116, X = Xw (y + Cx / 500), Z = Zw (y - Cz / 200).
    to_xyz = np.array([[_WHITE[0] / 116, _WHITE[0] / 500, 0], [1 / 116, 0, 0],
                       [_WHITE[2] / 116, 0, -_WHITE[2] / 200]])
    after = _XYZ2RGB @ to_xyz, _XYZ2RGB @ (np.array([_WHITE[0], 1.0, _WHITE[2]]) * 16 / 116)
    lab = np.array([[0, 116, 0], [500, -500, 0], [0, 200, -200]])
    return before, after, to_white, lab


_BEFORE, _AFTER, _TO_WHITE, _LAB = _colour_matrices()


def _affine(m, offset, x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = m @ x + offset over the leading axis of (3, ...) arrays."""
    o2 = out.reshape(len(m), -1)
    np.matmul(m.astype(F32), x.reshape(x.shape[0], -1), out=o2)
    for i, c in enumerate(offset):
        if c:
            o2[i] += F32(c)
    return out


def _norm(a, b, out):
    """sqrt(a^2 + b^2) (np.hypot is several times slower)."""
    np.multiply(a, a, out=out)
    tmp = b * b
    out += tmp
    return np.sqrt(out, out=out)


def _perceived(rgb: np.ndarray, filters, strip, first: int):
    """One image's side of LDR-FLIP on a strip of rows. `rgb` (3, n, P, W) float32 linear RGB
    in [0, 1] holds the image's rows from `first` on, as many as the strip's blocks (`strip`,
    the vertical blocks of its output rows) read; returns, for the strip's rows, the
    Hunt-adjusted CIELab of the CSF-filtered colours (3, m, P, W) and the edge and point
    magnitudes (m, P, W). Both images go through the same products and loops of the same
    shapes, so pixels whose neighbourhoods are equal in both get bit-equal values (and an
    error of exactly 0, as in the package)."""
    vert, horiz, _, hblocks = filters
    _, n, p, w = rgb.shape
    s0, s1 = strip[0][1], strip[-1][2]
    m = s1 - s0
    pre = _affine(*_BEFORE, rgb, np.empty((4, n, p, w), F32))  # y/Yw, Y, Cx, Cz
    planes = np.empty((7, m, p, w), F32)
    rows = [a.reshape(m, -1) for a in planes]
    # Vertical passes, every plane of a channel in one product per block: Y, Cx, both Cz
    # Gaussians, and the feature Gaussian and its derivatives on y/Yw.
    for src, filt in ((1, slice(0, 1)), (2, slice(1, 2)), (3, slice(2, 4)), (0, slice(4, 7))):
        _filter_rows(pre[src].reshape(n, -1), vert[filt], rows[filt], strip, first, s0)
    # Horizontal passes: the filtered (Y, Cx, Cz) into `ycc`, the derivatives into `pre`.
    cols = [a.reshape(-1, w) for a in planes]
    ycc = np.empty((3, m, p, w), F32)
    ycc_c = [a.reshape(-1, w) for a in ycc]
    free = pre[:, :m]  # the strip's first m rows of the pre-filter planes, free now
    free_c = [a.reshape(-1, w) for a in free]
    _filter_cols(cols[0], horiz[0:1], ycc_c[0:1], hblocks)
    _filter_cols(cols[1], horiz[1:2], ycc_c[1:2], hblocks)
    _filter_cols(cols[2], horiz[2:3], ycc_c[2:3], hblocks)
    _filter_cols(cols[3], horiz[3:4], free_c[1:2], hblocks)  # the second Cz Gaussian
    ycc[2] += free[1]
    dx, dy, ddx, ddy = free
    _filter_cols(cols[4], (horiz[5], horiz[6]), (free_c[0], free_c[2]), hblocks)
    _filter_cols(cols[5], horiz[4:5], free_c[1:2], hblocks)
    _filter_cols(cols[6], horiz[4:5], free_c[3:4], hblocks)
    edge, point = _norm(dx, dy, planes[0]), _norm(ddx, ddy, planes[1])
    # Back to linear RGB clamped to [0, 1], then CIELab: cbrt above (6/29)^3, its tangent
    # below (written without a branch), and the Hunt adjustment.
    lin_rgb = _affine(*_AFTER, ycc, planes[2:5])
    np.clip(lin_rgb, F32(0), F32(1), out=lin_rgb)
    t = _affine(_TO_WHITE, (0, 0, 0), lin_rgb, ycc)
    d3 = F32((6 / 29) ** 3)
    tangent = np.minimum(t, d3, out=planes[2:5])
    tangent -= d3
    tangent *= F32(1 / (3 * (6 / 29) ** 2))
    np.maximum(t, d3, out=t)
    np.cbrt(t, out=t)
    t += tangent
    lab = _affine(_LAB, (-16.0, 0, 0), t, planes[2:5])
    lab[1] *= lab[0]
    lab[2] *= lab[0]
    lab[1:] *= F32(0.01)
    return lab, edge, point


def ldr_flip_planes(ref_rgb: np.ndarray, test_rgb: np.ndarray, ppd: float) -> np.ndarray:
    """LDR-FLIP of plane pairs: `ref_rgb` and `test_rgb` are (3, H, P, W) float32 linear RGB
    in [0, 1]; returns the (H, P, W) float32 error. The rows run in strips of whole filter
    blocks of about CHUNK_ELEMENTS elements per plane stack, so that a strip's planes stay
    in the cache."""
    _, h, p, w = ref_rgb.shape
    filters = _filters(float(ppd), h, w)
    vblocks = filters[2]
    per_strip = max(1, CHUNK_ELEMENTS // (BLOCK * p * w))
    out = np.empty((h, p, w), F32)
    cmax, knee = colour_limits()
    for i in range(0, len(vblocks), per_strip):
        strip = vblocks[i:i + per_strip]
        lo, hi = strip[0][3], strip[-1][4]
        lab, edge, point = _perceived(ref_rgb[:, lo:hi], filters, strip, lo)
        lab_t, edge_t, point_t = _perceived(test_rgb[:, lo:hi], filters, strip, lo)
        # Colour: HyAB, to the power GQC, then the remap, which is continuous and concave:
        # the lower of its two lines.
        diff = np.subtract(lab, lab_t, out=lab)
        colour = _norm(diff[1], diff[2], lab_t[1])
        colour += np.abs(diff[0], out=diff[0])
        np.power(colour, F32(GQC), out=colour)
        steep = np.multiply(colour, F32(GPT / knee), out=lab_t[2])
        colour -= F32(knee)
        colour *= F32((1 - GPT) / (cmax - knee))
        colour += F32(GPT)
        np.minimum(colour, steep, out=colour)
        # Features: the larger of the edge and point differences, to the power GQF.
        feature = np.abs(np.subtract(edge, edge_t, out=edge), out=edge)
        np.maximum(feature, np.abs(np.subtract(point, point_t, out=point), out=point), out=feature)
        feature *= F32(1 / np.sqrt(2))
        np.power(feature, F32(GQF), out=feature)
        np.subtract(F32(1), feature, out=feature)
        np.power(colour, feature, out=out[strip[0][1]:strip[-1][2]])
    return out


def _tonemap(x: np.ndarray, tonemapper: str) -> np.ndarray:
    """Tone-map (3, ...) linear RGB in place and clamp it to [0, 1]."""
    if tonemapper == "reinhard":
        lum = x[0] * F32(0.2126)
        lum += x[1] * F32(0.7152)
        lum += x[2] * F32(0.0722)
        lum += F32(1)
        x /= lum
    else:
        c0, c1, c2, c3, c4, c5 = (F32(c) for c in TONEMAP_COEFFICIENTS[tonemapper])
        den = x * c3
        den += c4
        den *= x
        den += c5
        num = x * c0
        num += c1
        num *= x
        if c2:
            num += c2
        np.divide(num, den, out=x)
    return np.clip(x, F32(0), F32(1), out=x)


def exposures(start: float, stop: float, count: int) -> np.ndarray:
    """The exposures (stops) HDR-FLIP visits: start + i (stop - start) / (count - 1), float32."""
    step = (F32(stop) - F32(start)) / F32(count - 1)
    return F32(start) + np.arange(count, dtype=F32) * step


def workers() -> int:
    """Threads HDR-FLIP runs its exposure groups on: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def exposure_groups(levels: np.ndarray, h: int, w: int) -> list[np.ndarray]:
    """The exposure groups, each one product per filter block: at most CHUNK_ELEMENTS plane
    elements and at most half of the exposures (so two threads have work). The grouping
    depends on the image size only, never on the thread count, so a result is the same
    whichever machine's thread count ran it (the products' rounding follows the groups)."""
    per_group = max(1, min(CHUNK_ELEMENTS // (2 * h * w), -(-len(levels) // 2)))
    return [levels[i:i + per_group] for i in range(0, len(levels), per_group)]


def _exposure_runs(reference, test, levels, ppd: float, tonemapper: str, per_exposure: bool):
    """LDR-FLIP of the tone-mapped exposures, group by group on :func:`workers` threads with
    one BLAS thread each (numpy releases the GIL in both): per group, the (H, P, W) maps or,
    without `per_exposure`, their (H, W) maximum."""
    h, w, _ = reference.shape
    ref, tst = (np.ascontiguousarray(np.moveaxis(np.asarray(img, F32), 2, 0))[:, :, None, :]
                for img in (reference, test))

    def run(group):
        scale = np.exp2(group).astype(F32)[None, None, :, None]
        with single_blas_thread():
            err = ldr_flip_planes(*(_tonemap(img * scale, tonemapper) for img in (ref, tst)), ppd)
        return err if per_exposure else err.max(axis=1)

    groups = exposure_groups(np.asarray(levels, F32), h, w)
    n_threads = min(workers(), len(groups))
    with single_blas_thread():  # held over the pool: the groups' own entries never toggle it
        if n_threads == 1:
            return [run(g) for g in groups]
        with ThreadPoolExecutor(n_threads) as pool:
            return list(pool.map(run, groups))


def hdr_flip_map(reference: np.ndarray, test: np.ndarray, *, ppd: float, start_exposure: float,
                 stop_exposure: float, num_exposures: int, tonemapper: str) -> np.ndarray:
    """(H, W) float32 HDR-FLIP map of two (H, W, 3) non-negative linear-RGB images: the
    maximum over the exposures of their LDR-FLIP maps."""
    levels = exposures(start_exposure, stop_exposure, num_exposures)
    result = np.zeros(reference.shape[:2], F32)
    for m in _exposure_runs(reference, test, levels, float(ppd), tonemapper, False):
        np.maximum(result, m, out=result)
    return result


def exposure_maps(reference: np.ndarray, test: np.ndarray, levels, *, ppd: float,
                  tonemapper: str) -> np.ndarray:
    """(len(levels), H, W) float32 LDR-FLIP maps of each exposure (stops) of the pair; their
    maximum over ``exposures(start, stop, n)`` is :func:`hdr_flip_map`."""
    runs = _exposure_runs(reference, test, levels, float(ppd), tonemapper, True)
    return np.concatenate([np.moveaxis(r, 1, 0) for r in runs])


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, F32)
    return np.where(x <= F32(0.04045), x / F32(12.92), np.power((x + F32(0.055)) / F32(1.055), F32(2.4)))


def ldr_flip_map(reference: np.ndarray, test: np.ndarray, *, ppd: float, inputs_srgb: bool) -> np.ndarray:
    """(H, W) float32 LDR-FLIP map of two (H, W, 3) images in [0, 1]."""
    planes = []
    for img in (reference, test):
        img = np.asarray(img, F32)
        if inputs_srgb:
            img = srgb_to_linear(img)
        planes.append(np.ascontiguousarray(np.moveaxis(np.clip(img, F32(0), F32(1)), 2, 0))[:, :, None, :])
    with single_blas_thread():
        return ldr_flip_planes(planes[0], planes[1], ppd)[:, 0, :]


# OpenBLAS's process-wide thread count, by the names its builds export (plain; numpy's and
# scipy's wheels prefix them). The per-calling-thread setter (openblas_set_num_threads_local)
# was tried first: with it, 1 in 5 runs of `ssgi compare cornell --method ssdo` still changed
# HDR-FLIP in the 10th digit (a product split over threads rounds otherwise), none of 8 with
# OPENBLAS_NUM_THREADS=1.
_BLAS_THREADS = (("openblas_set_num_threads", "openblas_get_num_threads"),
                 ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
                 ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"))
_blas_lock = threading.Lock()
_blas_users = 0
_blas_saved: list = []


@functools.lru_cache(maxsize=1)
def _blas_thread_controls() -> tuple:
    """(set, get) of the thread count of every OpenBLAS this process has loaded; empty where
    there is none (another BLAS, or not Linux): the products then run with that BLAS's own
    threading."""
    controls = []
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({ln.split()[-1] for ln in maps if "openblas" in ln.lower()
                            and ln.split()[-1].startswith("/")})
    except OSError:
        return ()
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _BLAS_THREADS:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                set_fn, get_fn = getattr(lib, set_name), getattr(lib, get_name)
                set_fn.restype, set_fn.argtypes = None, [ctypes.c_int]
                get_fn.restype, get_fn.argtypes = ctypes.c_int, []
                controls.append((set_fn, get_fn))
                break
    return tuple(controls)


@contextlib.contextmanager
def single_blas_thread():
    """One BLAS thread while any caller is inside (the count is the process's: the first to
    enter sets it, the last to leave restores it). The products here are many and mid-sized,
    where OpenBLAS's own threads cost more than they give (on a loaded 2-core machine, 4x more),
    the exposure groups already run on a thread each, and a product split over threads may
    round differently from one run to the next: with one thread HDR-FLIP is the same to the
    bit in every process."""
    global _blas_users
    controls = _blas_thread_controls()
    with _blas_lock:
        if _blas_users == 0:
            _blas_saved[:] = [get() for _, get in controls]
            for set_fn, _ in controls:
                set_fn(1)
        _blas_users += 1
    try:
        yield
    finally:
        with _blas_lock:
            _blas_users -= 1
            if _blas_users == 0:
                for (set_fn, _), n in zip(controls, _blas_saved):
                    set_fn(n)
