"""Environment light: Mitsuba's envmap lookup reproduced exactly, and a diffuse sphere under an
envmap (unoccluded, so the unshadowed irradiance is exact) against Mitsuba's ``direct``."""
import numpy as np
import pytest

import groundtruth
import metrics
from renderer import environment
from renderer.pipeline import render

RES, SS = 64, 4


def _write_env(path):
    from scenes.assets import write_exr

    h, w = 24, 48
    y, x = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.float32)
    img[..., 0] = 0.2 + x / w
    img[..., 1] = 0.3 + 0.8 * np.sin(np.pi * y / h) ** 2
    img[..., 2] = 0.4
    img[3:7, 10:16] = (8.0, 6.0, 2.0)  # a bright patch: irradiance with structure
    write_exr(path, img)


XML = """<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 0.5, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
      <rfilter type="box"/></film></sensor>
  <shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf></shape>
  <emitter type="envmap"><string name="filename" value="env.exr"/>
    <transform name="to_world"><rotate y="1" angle="30"/><rotate x="1" angle="10"/></transform>
    <float name="scale" value="1.5"/></emitter>
</scene>"""


@pytest.fixture(scope="module")
def env_scene(tmp_path_factory):
    import scenes

    d = tmp_path_factory.mktemp("envmap")
    _write_env(d / "env.exr")
    (d / "scene.xml").write_text(XML)
    return scenes.load(d / "scene.xml", resolution=(RES, RES))


def test_lookup_is_mitsubas(env_scene):
    import drjit as dr
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    e = env_scene.data.emitters_of("envmap")[0]
    image = environment.strip_padding(e.data)
    assert image.shape[:2] == (24, 48)
    d = np.random.default_rng(5).normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    si = dr.zeros(mi.SurfaceInteraction3f, d.shape[0])
    si.wi = mi.Vector3f(*(-d.T.astype(np.float32)))
    ref = np.array(env_scene.mitsuba.emitters()[0].eval(si))
    ref = ref.T if ref.shape[0] == 3 else ref
    ours = environment.lookup(image, e.to_world, e.scale, d)
    assert np.abs(ours - ref).max() <= 1e-4 * ref.max()


def test_irradiance_integrates_a_constant_exactly():
    img = np.full((8, 16, 3), 0.25, np.float32)
    e = environment.irradiance_map(img, np.eye(4), 2.0)
    np.testing.assert_allclose(e, np.pi * 0.5, rtol=2e-3)


@pytest.mark.parametrize("rows", ["poles", "centres"])
def test_the_fourier_irradiance_is_the_direct_sum(rows):
    # A rotated log-normal map with a sun: the azimuthal convolution must give the direct sum
    # over every cell, at both row layouts it serves (the map's, the cut's cosine check).
    rng = np.random.default_rng(3)
    img = rng.lognormal(0.0, 2.0, (64, 128, 3)).astype(np.float32)
    img[10:12, 40:42] = 5e4
    to_world = np.eye(4)
    c, s = np.cos(0.7), np.sin(0.7)
    to_world[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    dirs, d_omega = environment.latlong_directions(*environment.INTEGRATION_SIZE)
    flux = environment.lookup(img, to_world, 1.5, dirs) * d_omega[:, None]
    w, h = environment.IRRADIANCE_SIZE
    if rows == "poles":
        thetas, normals = np.pi * np.arange(h) / (h - 1), environment.irradiance_normals()
    else:
        thetas, normals = np.pi * (np.arange(h) + 0.5) / h, environment.latlong_directions(w, h)[0]
    iw, ih = environment.INTEGRATION_SIZE
    fast = environment.latlong_irradiance(flux.reshape(ih, iw, 3), thetas, w)
    dense = environment.irradiance_from(flux, dirs, normals).reshape(h, w, 3)
    # float64 FFT round-off; measured 1.7e-15 of the largest value
    assert np.abs(fast - dense).max() <= 1e-12 * dense.max()


def test_the_fourier_irradiance_is_never_negative():
    # A few bright cells and black elsewhere: normals that see none of them sum to exactly 0,
    # which the transform's round-off put at -7e-15 before it was clamped.
    rng = np.random.default_rng(5)
    for _ in range(5):
        img = np.zeros((64, 128, 3), np.float32)
        img.reshape(-1, 3)[rng.integers(0, 64 * 128, 5)] = rng.lognormal(5.0, 2.0, (5, 3))
        assert environment.irradiance_map(img, np.eye(4), 1.0).min() >= 0.0


def test_sphere_under_envmap_matches_mitsuba(ctx, env_scene, tmp_path_factory):
    ref = groundtruth.get_reference(env_scene, "direct", spp=1024,
                                    cache_dir=tmp_path_factory.mktemp("gt-env"))
    gt, var = ref.layer("direct"), ref.variance("direct")
    res = render(env_scene.data, "all", width=RES * SS, height=RES * SS)
    assert "shadows" in res.passes  # the environment's lights: a convex sphere shadows nothing
    out = res.outputs["direct"].reshape(RES, SS, RES, SS, 3).mean(axis=(1, 3))
    floor = float(np.mean(var / (gt ** 2 + metrics.RELMSE_EPSILON)))
    err = metrics.relmse(gt, out)
    assert floor < 1e-3
    print(f"envmap sphere direct relMSE {err:.2e} (reference noise floor {floor:.2e})")
    assert err <= 2.5e-4, (err, floor)  # measured 8.4e-5 with a floor of 6.6e-5: + 2.5 floors
    # a convex sphere: SSDO sees no occluder, so its environment term is the direct one
    ind = res.outputs["indirect_diffuse"]
    assert np.abs(ind).max() < 1e-3 * np.abs(out).max()
