"""A pixel-centre reference agrees across machines within its noise, edges through centres too.

cornell's ceiling and floor corners project onto the image's diagonals, through pixel centres
at any square size: a ray through such a centre hits one wall or the other by rounding alone.
Its direct light (a point light, a pinhole camera) has no sampling noise off those edges, so two
variants that round differently (llvm_ad_rgb's packets, scalar_rgb's one sample at a time) must
give the same image there up to float32 rounding, and on the edges the same mixture of the two
walls within its sampling noise, which the passes' variance states. While every centre ray went
through the exact centre, each variant hit one wall there with no variance at all, and not the
same one (39 pixels at 128x128 on an AVX-512 machine, by up to 0.46).
"""
from __future__ import annotations

import json

import numpy as np

from groundtruth import exr
from groundtruth.reference import META_FIELDS

from ..helpers import run_ssgi

SIZE = 32
#: Off the edges the two variants differ by float32 rounding of the same light, ~1e-6 of its
#: 0.03-1.4; a pixel that took the other wall differs by 0.03 or more (red against white).
ROUNDING = 1e-4
#: On them, by their sampling noise: this many standard deviations of the difference.
Z = 5.0


def _render(variant: str, cache) -> dict:
    env = {"SSGI_CACHE_DIR": str(cache), "SSGI_VARIANT": variant}
    r = run_ssgi("reference", "cornell", "--component", "direct", "--res", str(SIZE),
                 "--spp", "64", "--footprint", "centre", "--json", env=env)
    assert r.code == 0, r.stderr
    (summary,) = json.loads(r.stdout)["references"]
    means, variances, meta = exr.read(summary["path"], META_FIELDS)
    return {"variant": meta["variant"], "image": means["direct"].astype(np.float64),
            "variance": variances["direct"].astype(np.float64)}


def test_the_centre_reference_does_not_depend_on_the_variant(tmp_path):
    jit = _render("llvm_ad_rgb", tmp_path / "jit")
    scalar = _render("scalar_rgb", tmp_path / "scalar")
    assert (jit["variant"], scalar["variant"]) == ("llvm_ad_rgb", "scalar_rgb")
    # from the image's top-left corner to the back wall's (a fifth of the way down), the main
    # diagonal is where the red wall meets the white ceiling: its left neighbours are red, its
    # right ones are not (so the test looks at an edge)
    img, rows = jit["image"], np.arange(2, SIZE // 5)
    redness = img[..., 0] - img[..., 1]
    assert (redness[rows, rows - 1] > 0.1).all() and (redness[rows, rows + 1] < 0.01).all()
    diff = np.abs(jit["image"] - scalar["image"])
    allowed = ROUNDING + Z * np.sqrt(jit["variance"] + scalar["variance"])
    ys, xs = np.nonzero((diff > allowed).any(axis=-1))
    assert not len(ys), [(int(y), int(x), float(diff[y, x].max())) for y, x in zip(ys, xs)]
    # the edge's pixels are mixtures of the walls, with their noise (0.007-0.016 here), and the
    # pixels beside it are not (~1e-6: the square's own spread of a smooth light)
    std = np.sqrt(jit["variance"].max(axis=-1))
    assert (std[rows, rows] > 1e-3).all() and (std[rows, rows + 2] < 1e-4).all()
