"""The renderer's unshadowed diffuse environment term against the reference's, per material.

Where SSAO finds nothing within r, AO x IBL divided by the AO is the renderer's environment
irradiance times its diffuse reflectance (bsdf.glsl's ``diffuse_albedo``), and the reference's
``env.diffuse.unshadowed`` is the same quantity, path-traced. env-interior holds a room of each
material kind (``materials`` = principled, roughplastic, diffuse). Two defects hid here: the
reference counted principled's specular as diffuse (Mitsuba's principled ignores the lobe
mask: 2.2x the renderer's, see groundtruth/integrators.py), and the renderer's roughplastic
reflectance took the smooth Fresnel for the rough interface's transmittance (+41 %).
Measured at 192x192 and 256 spp after both: principled +2.2 % (the albedo table and the
irradiance map), roughplastic +0.1 %, diffuse 0.01 %. The bound, 5 %: that plus this smaller
film's noise (96x96, 128 spp: under 1 % on the mean of some 1,700 pixels)."""
from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("materials", ["principled", "roughplastic", "diffuse"])
def test_the_unshadowed_environment_term_matches_the_reference(materials, tmp_path):
    import groundtruth
    import scenes
    from renderer import pipeline

    loaded = scenes.load("env-interior", resolution=(96, 96), parameters={"materials": materials})
    res = pipeline.render(loaded.data, "ssao-ibl", {}, lighting=False)
    ao, ibl = res.outputs["ao"], res.outputs["ao_ibl"]
    ao = ao[..., 0] if ao.ndim == 3 else ao
    ref = groundtruth.get_reference(loaded, "env", spp=128, footprint="centre",
                                    cache_dir=tmp_path)
    open_ = ao > 0.98
    assert open_.sum() > 500
    renderer = (ibl[open_] / ao[open_][:, None]).mean(axis=0)
    reference = ref.layer("env.diffuse.unshadowed")[open_].mean(axis=0)
    assert np.all(np.abs(renderer / reference - 1.0) < 0.05), (renderer, reference)
