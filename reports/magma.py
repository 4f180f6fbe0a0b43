"""Matplotlib's ``magma`` colour map (FLIP's own), as the 8-bit colours a heat map is written
with: the map's 256 entries, each ``round(255 * c)`` (``int(255 * c + 0.5)``), R G B.

Importing matplotlib for this table had cost about 0.2 s of each ``ssgi compare`` and
``ssgi report`` process. :func:`rgb8` indexes it as matplotlib's ``Colormap.__call__`` does a
float in [0, 1] (``int(v * 256)``, 1.0 the last entry); ``tests/reports/test_magma.py``
holds it to matplotlib's for every entry and between them.
"""
from __future__ import annotations

import numpy as np

#: 256 x (R, G, B), from index 0 (black) to 255 (pale yellow)
_MAGMA_HEX = (
    "00000401000501010601010802010902020b02020d03030f03031204041405041606051806051a07061c"
    "08071e0907200a08220b09240c09260d0a290e0b2b100b2d110c2f120d31130d34140e36150e38160f3b"
    "180f3d19103f1a10421c10441d11471e114920114b21114e22115024125325125527125829115a2a115c"
    "2c115f2d11612f116331116533106734106936106b38106c390f6e3b0f703d0f713f0f72400f74420f75"
    "440f764510774710784910784a10794c117a4e117b4f127b51127c52137c54137d56147d57157e59157e"
    "5a167e5c167f5d177f5f187f601880621980641a80651a80671b80681c816a1c816b1d816d1d816e1e81"
    "701f81721f817320817521817621817822817922827b23827c23827e2482802582812581832681842681"
    "8627818827818928818b29818c29818e2a81902a81912b81932b80942c80962c80982d80992d809b2e7f"
    "9c2e7f9e2f7fa02f7fa1307ea3307ea5317ea6317da8327daa337dab337cad347cae347bb0357bb2357b"
    "b3367ab5367ab73779b83779ba3878bc3978bd3977bf3a77c03a76c23b75c43c75c53c74c73d73c83e73"
    "ca3e72cc3f71cd4071cf4070d0416fd2426fd3436ed5446dd6456cd8456cd9466bdb476adc4869de4968"
    "df4a68e04c67e24d66e34e65e44f64e55064e75263e85362e95462ea5661eb5760ec5860ed5a5fee5b5e"
    "ef5d5ef05f5ef1605df2625df2645cf3655cf4675cf4695cf56b5cf66c5cf66e5cf7705cf7725cf8745c"
    "f8765cf9785df9795df97b5dfa7d5efa7f5efa815ffb835ffb8560fb8761fc8961fc8a62fc8c63fc8e64"
    "fc9065fd9266fd9467fd9668fd9869fd9a6afd9b6bfe9d6cfe9f6dfea16efea36ffea571fea772fea973"
    "feaa74feac76feae77feb078feb27afeb47bfeb67cfeb77efeb97ffebb81febd82febf84fec185fec287"
    "fec488fec68afec88cfeca8dfecc8ffecd90fecf92fed194fed395fed597fed799fed89afdda9cfddc9e"
    "fddea0fde0a1fde2a3fde3a5fde5a7fde7a9fde9aafdebacfcecaefceeb0fcf0b2fcf2b4fcf4b6fcf6b8"
    "fcf7b9fcf9bbfcfbbdfcfdbf"
)
MAGMA_RGB8 = np.frombuffer(bytes.fromhex("".join(_MAGMA_HEX)), np.uint8).reshape(256, 3)
N = len(MAGMA_RGB8)


def rgb8(v: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 colours of values ``v`` in [0, 1] (the caller clips; NaN is refused)."""
    v = np.asarray(v, np.float64)
    if not np.isfinite(v).all() or v.min(initial=0.0) < 0.0 or v.max(initial=0.0) > 1.0:
        raise ValueError("colour map values must be finite and in [0, 1]")
    return MAGMA_RGB8[np.minimum((v * N).astype(np.intp), N - 1)]
