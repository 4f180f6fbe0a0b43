"""SSR against Mitsuba's one-bounce glossy light (small, so it stays a quick regression check).

The screen-space limit (off-screen and hidden secondary vertices) is not SSR's error: against
``indirect1.glossy.visible`` the mirror floor must be close; against ``indirect1.glossy`` SSR
must fall short by about the off-screen + hidden share.
"""
import numpy as np
import pytest

import scenes
from metrics import image as M

RES = 96


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    import groundtruth

    loaded = scenes.load("mirror-floor", resolution=(RES, RES))
    ref = groundtruth.get_reference(loaded, "indirect1", spp=256,
                                    cache_dir=tmp_path_factory.mktemp("gt"))
    return loaded, ref


def test_mirror_floor_matches_the_visible_glossy_light(reference):
    from renderer.pipeline import render

    loaded, ref = reference
    glossy, visible = ref.layer("indirect1.glossy"), ref.layer("indirect1.glossy.visible")
    for method in ("ssr-hiz", "ssr-linear"):
        spec = render(loaded.data, method, {"rays": 1}).outputs["specular_indirect"]
        assert np.isfinite(spec).all()
        mask = (glossy.sum(-1) > 0) | (spec.sum(-1) > 0)
        bias_visible = M.mean_bias(visible, spec, mask=mask)
        bias_total = M.mean_bias(glossy, spec, mask=mask)
        lost = 1.0 - visible[mask].sum() / glossy[mask].sum()  # off-screen + hidden share
        assert abs(bias_visible) < 0.15, (method, bias_visible)
        assert bias_total < -0.5 * lost, (method, bias_total, lost)
        assert M.rmse(visible, spec, mask=mask) < M.rmse(glossy, spec, mask=mask)
