"""Sums that give the same bits for the same values, wherever the array sits in memory.

numpy's SIMD reductions along a contiguous axis add in an order that depends on the buffer's
alignment, so the same image loaded twice can give a mean that differs in the last bit, and
reports would not be byte-stable. ``math.fsum`` is exactly rounded, hence independent of order,
but it walks a Python list (5 ms for a 128x128 RGB image, 10 s of a report).

Long arrays are therefore laid out as rows of COLUMNS values and summed down the columns
first: a reduction across rows adds each column's values one row after another, the same order
whatever the alignment (SIMD lanes only run columns side by side), and ``math.fsum`` adds the
COLUMNS partial sums. Up to EXACT_UP_TO values the whole sum is ``math.fsum``'s.
"""
from __future__ import annotations

import math

import numpy as np

EXACT_UP_TO = 4096
COLUMNS = 1024


def stable_sum(x) -> float:
    a = np.asarray(x, dtype=np.float64).ravel()
    try:
        with np.errstate(over="ignore"):  # an overflowing column sum is handled below
            total = _sum(a)
    except OverflowError:  # fsum's partial sums went past float64
        total = math.nan
    if math.isfinite(total) or not np.isfinite(a).all():
        return total
    # Finite values whose partial sums overflow (1e308 + 1e308 - 1e308), where fsum raised:
    # scaled by a power of two (exact, but for values 2^1074 below the largest) no sum of them
    # can overflow; the total is scaled back, to inf only where the whole is beyond float64.
    exponent = int(np.frexp(np.max(np.abs(a)))[1])
    total = _sum(np.ldexp(a, -exponent))
    try:
        return math.ldexp(total, exponent)
    except OverflowError:
        return math.copysign(math.inf, total)


def _sum(a: np.ndarray) -> float:
    if a.size <= EXACT_UP_TO:
        return math.fsum(a.tolist())
    if a.size % COLUMNS:  # padded with zeros to whole rows (a 128x128 RGB image needs none)
        grid = np.zeros(-(-a.size // COLUMNS) * COLUMNS)
        grid[:a.size] = a
        a = grid
    return math.fsum(a.reshape(-1, COLUMNS).sum(axis=0).tolist())


def stable_mean(x) -> float:
    a = np.asarray(x, dtype=np.float64)
    return stable_sum(a) / a.size if a.size else float("nan")
