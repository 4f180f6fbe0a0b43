"""Sums that give the same bits for the same values, wherever the array sits in memory.

numpy's SIMD reductions add in an order that depends on the buffer's alignment, so the same
image loaded twice can give a mean that differs in the last bit, and reports would not be
byte-stable. ``math.fsum`` is exactly rounded, hence independent of order.
"""
from __future__ import annotations

import math

import numpy as np


def stable_sum(x) -> float:
    a = np.asarray(x, dtype=np.float64).ravel()
    return math.fsum(a.tolist())


def stable_mean(x) -> float:
    a = np.asarray(x, dtype=np.float64)
    return stable_sum(a) / a.size if a.size else float("nan")
