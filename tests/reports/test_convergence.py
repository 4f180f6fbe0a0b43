"""Convergence of the algorithm term: the proof that a method and its screen-bound layer define
the same quantity. Where the depth buffer is an exact shell (no ray passes behind a surface),
SSDO's error against ``indirect1.diffuse.screen.near`` must fall to the reference's own noise
as its sampling is refined. Measured through the product's comparison at the library's own film
and reference spp, on the cache ``make test``'s report has just filled.

Two built-in scenes are such shells, and converge (noise floors at 16, 64 and 256 samples, 64
march steps, no blur): corner-bleed (two walls meeting at a corner) 7.05, 2.96, 1.61 and
ao-corner (two perpendicular planes) 7.12, 2.92, 1.66. The others do not, for named reasons:
cornell and far-wall have boxes that rays pass behind (6-7 floors left: the thickness model),
mirror-floor's stride-1 mirror SSR keeps 61 % of its squared error in the 8 % of pixels whose
senders are hidden or off-screen, and the rest at pixel-sampled sender radiance.
"""
from __future__ import annotations

import pytest

from reports.compare import compare

FINE = {"steps": 64, "blur": 0}


def _algorithm(scene: str, samples: int) -> dict:
    c = compare(scene, "ssdo", settings={**FINE, "samples": samples}, repeats=1,
                warmup=0, budget_footprint=False, metric_names=("rmse",), null_outputs=False)
    return c.record["budget"]["terms"][-1]


@pytest.mark.parametrize("scene", ["corner-bleed", "ao-corner"])
def test_ssdo_algorithm_term_converges_to_the_noise_floor(scene):
    coarse, fine = _algorithm(scene, 16), _algorithm(scene, 256)
    assert coarse["noise_floor"] == fine["noise_floor"] > 0  # one reference
    # The refined method is within 2 noise floors of the screen-bound layer; the coarse one is
    # not, so the bound is earned by the refinement, not by a noisy reference.
    assert fine["rmse"] <= 2.0 * fine["noise_floor"], fine
    assert coarse["rmse"] > 4.0 * coarse["noise_floor"], coarse
