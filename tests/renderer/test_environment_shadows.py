"""Shadowed environment light: the equal-energy regions, and direct parity under a sky with a
sun on a scene that shadows itself (a sphere and a box on the ground), through the product."""
from pathlib import Path

import numpy as np
import pytest

from renderer import environment
from reports.compare import compare
from tests.helpers import SKY_SUN as SUN
from tests.helpers import write_sky_scene

RES = 64
#: measured relMSE at 64x64 (pixel-centre reference, 256 spp, noise floor 0.0012): 16 lights
#: 0.0080, 64 lights 0.0026, 256 lights 0.0019, unshadowed 1.23. The issue's bound for the
#: product is 0.01; 64 lights (the default) sit at a quarter of it.
PARITY_BOUND = 0.01


class _Constant:
    """What light_samples reads of an Environment, for a constant one."""
    kind, constant = environment.ENV_CONSTANT, np.array([1.0, 0.5, 0.25])
    image, to_world, scale = None, np.eye(4), 1.0


@pytest.mark.parametrize("count", [1, 7, 64, 256])
def test_regions_hold_the_whole_environment(count):
    s = environment.light_samples(_Constant(), count)
    assert s.count == count
    np.testing.assert_allclose(s.irradiance.sum(axis=0), 4 * np.pi * _Constant.constant,
                               rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(s.directions, axis=1), 1.0, rtol=1e-9)
    if count >= 64:  # equal energy: the most energetic split first, each at its median
        e = s.irradiance[:, 0]
        assert e.max() / e.min() < 1.6, (e.min(), e.max())


def test_more_regions_follow_the_cosine_better():
    errs = [environment.light_samples(_Constant(), n).cosine_error for n in (16, 64, 256)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.01, errs  # measured 0.0033 at 256


def test_a_sun_is_one_region_of_its_own(sky_scene):
    env = environment.Environment(sky_scene.data)
    s = environment.light_samples(env, 64)
    sun = s.directions[np.argmax(s.irradiance[:, 1])]
    assert np.degrees(np.arccos(np.clip(sun @ np.asarray(SUN), -1, 1))) < 3.0  # within the 4-degree disk


@pytest.fixture(scope="module")
def sky_scene(tmp_path_factory):
    import scenes

    return scenes.load(write_sky_scene(tmp_path_factory.mktemp("sky")))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("gt-sky")


def _relmse(sky_scene, cache, n):
    c = compare(sky_scene.source.path, "direct", settings={"env_lights": n}, cache_dir=cache,
                repeats=1, warmup=0, null_outputs=False, budget_footprint=False,
                metric_names=("relmse",), loaded=sky_scene)
    assert c.record["reference"]["footprint"] == "centre"
    m = c.record["metrics"][0]
    return m["value"], m["noise_floor"]


def test_direct_parity_under_a_sun(ctx, sky_scene, cache):
    err, floor = _relmse(sky_scene, cache, 64)
    print(f"sky direct relMSE at 64 lights {err:.4f} (floor {floor:.4f})")
    assert floor < PARITY_BOUND / 3
    assert err <= PARITY_BOUND


def test_the_bound_fails_an_unshadowed_environment(ctx, sky_scene, cache):
    err, _ = _relmse(sky_scene, cache, 0)
    assert err > 10 * PARITY_BOUND  # measured 1.23: the shadows are the whole difference


#: A sealed room's inside receives no direct light at all, so anything above zero is a leak.
#: Measured 0 at every pixel (receiver-plane bias, no normal offset). With the delta lights'
#: normal offset and slope bias the region lookups leaked 0.011; a constant bias of 16 texels
#: leaks 0.15, of 4 texels 7e-4. The bound sits far below what one open region gives
#: (its irradiance / pi, ~0.02).
SEALED_LEAK_BOUND = 1e-3


def test_a_sealed_room_under_the_sky_stays_dark(ctx):
    import scenes
    from renderer.pipeline import Renderer

    L = scenes.load(Path(__file__).parent / "xml" / "sealed-room.xml")
    r = Renderer(L.data)
    direct = r.render("direct").outputs["direct"]
    assert direct.max() <= SEALED_LEAK_BOUND, float(direct.max())
    open_room = r.render("direct", {"env_lights": 0}).outputs["direct"]
    assert open_room.min() > 0.5  # unshadowed, every wall sees the sky: the test can fail
