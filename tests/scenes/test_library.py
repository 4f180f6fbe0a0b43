"""Every built-in scene loads, and SceneData agrees with what Mitsuba loaded."""
from __future__ import annotations

import numpy as np
import pytest

import scenes
from renderer import registry as method_registry
from scenes import assets, registry
from scenes.mitsuba_variant import mitsuba

NAMES = registry.names()


@pytest.fixture(scope="module", params=NAMES)
def loaded(request):
    return scenes.load(request.param, resolution=(48, 32))


def test_library_has_the_twelve_phenomena():
    expected = {"cornell", "corner-bleed", "far-wall", "hidden-panel", "mirror-floor",
                "glossy-ramp", "normal-mapped", "offscreen-pan", "thin-poles", "grazing",
                "furnace", "ao-corner"}
    assert expected <= set(NAMES)
    for info in registry.SCENES:
        assert info.path.is_file(), info.path
        assert set(info.methods) <= set(method_registry.names())
        assert info.tags and info.description


def test_series_parameters_are_declared_defaults():
    for info in registry.SCENES:
        declared = scenes.source.declared_defaults(info.path)
        for name, values in info.series.items():
            assert name in declared, (info.name, name)
            assert len(values) >= 2


def test_triangle_counts_match_mitsuba(loaded):
    mi = mitsuba()
    for mesh, shape in zip(loaded.data.meshes, loaded.mitsuba.shapes()):
        if shape.is_mesh():
            assert mesh.triangle_count == shape.face_count(), mesh.name
        else:  # analytic shapes are tessellated: finely enough for the parity tolerance
            assert mesh.triangle_count >= 1000, mesh.name
    assert len(loaded.data.meshes) == len(loaded.mitsuba.shapes())
    del mi


def test_bounding_boxes_match_mitsuba(loaded):
    for mesh, shape in zip(loaded.data.meshes, loaded.mitsuba.shapes()):
        bb = shape.bbox()
        lo, hi = np.array(bb.min).ravel(), np.array(bb.max).ravel()
        extent = max(float(np.max(hi - lo)), 1e-6)
        # Tessellation stays inside the true surface; 1 - cos(pi / 64) of the radius at most.
        tol = 2e-3 * extent if mesh.source_plugin in ("sphere", "disk") else 1e-5 * extent
        mlo, mhi = mesh.bbox()
        np.testing.assert_allclose(mlo, lo, atol=tol, err_msg=mesh.name)
        np.testing.assert_allclose(mhi, hi, atol=tol, err_msg=mesh.name)


def test_normals_are_unit_and_finite(loaded):
    for mesh in loaded.data.meshes:
        assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
        np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
        assert mesh.indices.max() < mesh.positions.shape[0]


def test_camera_matrices_project_like_mitsuba(loaded):
    """Project world points with our view/projection, then ask Mitsuba's sensor for the ray
    through that film position: the ray must pass through the point."""
    mi = mitsuba()
    cam = loaded.data.camera
    sensor = loaded.mitsuba.sensors()[0]
    params = mi.traverse(sensor)
    np.testing.assert_allclose(cam.to_world, np.array(params["to_world"].matrix).reshape(4, 4))
    assert cam.x_fov == pytest.approx(float(np.ravel(params["x_fov"])[0]))
    assert (cam.width, cam.height) == tuple(int(v) for v in sensor.film().size())

    # Random points inside the view frustum, placed through our matrices.
    rng = np.random.default_rng(7)
    ndc = np.c_[rng.uniform(-0.98, 0.98, (64, 2)), rng.uniform(-0.9, 0.99, 64), np.ones(64)]
    world = (np.linalg.inv(cam.projection_matrix() @ cam.view_matrix()) @ ndc.T).T
    pts = world[:, :3] / world[:, 3:4]
    # NDC (GL: +y up) -> Mitsuba film coordinates in [0, 1]^2 (origin top-left).
    film = np.c_[(ndc[:, 0] + 1) / 2, (1 - ndc[:, 1]) / 2]
    ray, _ = sensor.sample_ray(0.0, 0.0, mi.Point2f(film[:, 0], film[:, 1]), mi.Point2f(0.5, 0.5))
    o = np.array(ray.o).reshape(3, -1).T
    d = np.array(ray.d).reshape(3, -1).T
    to_p = pts - o
    t = np.sum(to_p * d, axis=1)
    miss = np.linalg.norm(to_p - t[:, None] * d, axis=1) / np.linalg.norm(to_p, axis=1)
    # In pixels: Mitsuba builds its rays in float32 (the 1e6 near/far ratio of `grazing` costs
    # it ~1e-4 rad); a hundredth of a pixel is far below anything a G-buffer comparison sees.
    # Points a hair beyond a 1e-4 near plane (hard-depth-range) also see the float32 rounding
    # of the ray origin (|o| * 2^-24 at distance |p - o|), allowed on top.
    pixel_angle = 2 * np.tan(np.radians(cam.x_fov) / 2) / cam.width
    origin_rounding = (4 * np.finfo(np.float32).eps * np.linalg.norm(o, axis=1)
                       / np.linalg.norm(to_p, axis=1))
    assert (miss / (0.01 * pixel_angle + origin_rounding)).max() < 1.0


def test_view_matrix_of_the_documented_lookat():
    """DESIGN.md: look_at from (0,0,5) to the origin gives diag(-1, 1, -1) and world -x on
    the image's left; GL view space then has the camera at the origin looking down -z."""
    to_world = np.array([[-1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 5], [0, 0, 0, 1]])
    cam = scenes.Camera(to_world=to_world, x_fov=40, near=0.1, far=10, width=8, height=8)
    origin_view = cam.view_matrix() @ np.array([0, 0, 0, 1.0])
    np.testing.assert_allclose(origin_view[:3], [0, 0, -5], atol=1e-12)
    left_view = cam.view_matrix() @ np.array([-1.0, 0, 0, 1])
    assert left_view[0] < 0  # world -x is on the image's left


def test_resolution_override_keeps_horizontal_fov():
    a = scenes.load("cornell", resolution=(64, 64)).data.camera
    b = scenes.load("cornell", resolution=(96, 48)).data.camera
    assert (b.width, b.height) == (96, 48)
    assert a.x_fov == pytest.approx(b.x_fov)


def test_series_parameter_changes_the_geometry_and_the_hash():
    near = scenes.load("far-wall", parameters={"d": "0.25"})
    far = scenes.load("far-wall", parameters={"d": "2"})
    wall = {m.name: m for m in near.data.meshes}["green_wall"]
    wall_far = {m.name: m for m in far.data.meshes}["green_wall"]
    assert wall.positions[:, 0].max() == pytest.approx(-0.25, abs=1e-6)
    assert wall_far.positions[:, 0].max() == pytest.approx(-2.0, abs=1e-6)
    assert near.content_hash != far.content_hash


def test_materials_translate_to_mitsuba_parameters():
    ramp = scenes.load("glossy-ramp").data
    floor = ramp.materials[ramp.meshes[0].material]
    assert floor.kind == "roughconductor"
    alpha = floor.params["alpha"]
    assert isinstance(alpha, scenes.Texture)
    np.testing.assert_allclose(alpha.data[0, :, 0], assets.roughness_ramp()[0, :, 0], rtol=1e-6)
    mirror = scenes.load("mirror-floor").data
    m = mirror.materials[mirror.meshes[0].material]
    assert m.kind == "conductor"  # a bare conductor is a perfect mirror: eta 0, k 1
    assert m.params["eta"] == (0.0, 0.0, 0.0) and m.params["k"] == (1.0, 1.0, 1.0)
    bumpy = scenes.load("normal-mapped").data
    assert bumpy.materials[bumpy.meshes[0].material].normal_map is not None


def test_committed_textures_are_what_the_generator_makes():
    for name, make in assets.GENERATORS.items():
        np.testing.assert_array_equal(assets.read_exr(assets.TEXTURE_DIR / name), make())


def test_emitters_translate():
    cornell = scenes.load("cornell").data
    (light,) = cornell.emitters
    assert light.kind == "point"
    np.testing.assert_allclose(light.intensity, [3.0, 3.0, 3.0])
    spot = scenes.load("hidden-panel").data.emitters[0]
    assert spot.kind == "spot" and spot.cutoff_angle == pytest.approx(50.0)
    env = scenes.load("furnace").data.emitters[0]
    assert env.kind == "constant"
