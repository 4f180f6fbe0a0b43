"""The ground truth's ``env`` component: environment light of the diffuse lobes by what blocks
it. Its layers against each other (exact identities and orderings), the truth against Mitsuba's
own ``direct`` on a diffuse scene lit only by the environment, and the unshadowed layer against
the rasterizer's exact unshadowed term."""
import numpy as np
import pytest

import groundtruth
from tests.helpers import write_sky_scene

SPP = 256


@pytest.fixture(scope="module")
def sky(tmp_path_factory):
    import scenes

    loaded = scenes.load(write_sky_scene(tmp_path_factory.mktemp("sky"), res=48))
    cache = tmp_path_factory.mktemp("gt-env")
    env = groundtruth.get_reference(loaded, "env", spp=SPP, cache_dir=cache, footprint="centre")
    return loaded, env, cache


def _mean(ref, name):
    return ref.layer(name).astype(np.float64), ref.variance(name).astype(np.float64)


def test_layers_fit_together(sky):
    _, ref, _ = sky
    L = {n: _mean(ref, n)[0] for n in ref.meta["layers"]}
    # one sample's parts are exact sums of each other: their means are too (float32 storage)
    np.testing.assert_allclose(
        L["env.diffuse.visible.near"],
        L["env.diffuse.near"] - L["env.diffuse.offscreen.near"] - L["env.diffuse.hidden.near"],
        atol=1e-5 * L["env.diffuse.unshadowed"].max())
    # per sample: arrives <= open within r <= seen open within r <= everything
    order = ["env.diffuse", "env.diffuse.near", "env.diffuse.visible.near",
             "env.diffuse.unshadowed"]
    for a, b in zip(order, order[1:]):
        assert (L[a] <= L[b] + 1e-5 * L[b].max()).all(), (a, b)
    assert (L["env.diffuse.offscreen.near"] <= 0).all() and (L["env.diffuse.hidden.near"] <= 0).all()
    # the scene shadows itself: the sphere's and box's contact shadows on the ground
    assert L["env.diffuse"].mean() < 0.95 * L["env.diffuse.unshadowed"].mean()


def test_truth_is_mitsubas_direct_light(sky):
    loaded, ref, cache = sky
    direct = groundtruth.get_reference(loaded, "direct", spp=SPP, cache_dir=cache,
                                       footprint="centre")
    a, va = _mean(ref, "env.diffuse")
    b, vb = _mean(direct, "direct")
    data = loaded.data  # diffuse, lit by the environment only: direct = env.diffuse there
    assert data.emitters_of("envmap") and not data.has_shadow_casting_lights
    geometry = a.sum(axis=2) > 0
    n = int(geometry.sum())
    diff = (a - b)[geometry].mean(axis=0)
    stderr = np.sqrt((va + vb)[geometry].sum(axis=0)) / n
    z = diff / stderr
    print(f"env.diffuse - direct: {diff} ({z} standard errors)")
    # the image means agree within 4 standard errors of their difference
    assert (np.abs(z) < 4).all(), z


def test_unshadowed_is_the_rasterizers_open_term(sky):
    from renderer.pipeline import Renderer

    loaded, ref, _ = sky
    r = Renderer(loaded.data)
    r.render("direct")
    ours = r.frame().read("environment_open")[..., :3].astype(np.float64)
    gt, var = _mean(ref, "env.diffuse.unshadowed")
    geometry = gt.sum(axis=2) > 0
    rel = np.abs(ours - gt)[geometry].sum() / gt[geometry].sum()
    floor = np.sqrt(var[geometry]).sum() / gt[geometry].sum()
    print(f"unshadowed: mean relative difference {rel:.4f} (noise {floor:.4f})")
    assert rel < 0.02 + 2 * floor
