"""``ssgi scenes SCENE --camera``: the view another engine must render, in GL and D3D terms.

Every check projects world points through the *exported* matrices, the way the JSON's
conventions say a user's engine does (GL: ``P @ V @ p``, D3D: ``p @ V @ P``), and compares the
pixel with an independent derivation: a look-at built here from the scene XML's own
origin/target/up/fov, and rays Mitsuba's sensor generates for given film positions.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import scenes
from scenes import registry
from scenes.camera_export import describe
from tests.helpers import REPO, SSGI, CliResult, assert_bad_input

PIXEL_TOL = 1e-4


def _ssgi(*args: str) -> CliResult:
    """The real installed entry point (``.venv/bin/ssgi``), in a subprocess."""
    script = Path(sys.executable).with_name("ssgi")
    cmd = [str(script)] if script.exists() else SSGI
    proc = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300, cwd=REPO)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture(scope="module", params=[("cornell", None, {}), ("cornell", (96, 64), {}),
                                        ("grazing", (80, 48), {"camera_height": "1"})],
                ids=["cornell", "cornell-96x64", "grazing-80x48"])
def case(request):
    name, res, params = request.param
    loaded = scenes.load(name, resolution=res, parameters=params)
    return loaded, describe(loaded.data.camera), params


def _gl_project(d: dict, p: np.ndarray):
    """(x px, y px, ndc z, clip w) the OpenGL way: column vectors, p_clip = P @ V @ p."""
    v, proj = np.array(d["opengl"]["view"]), np.array(d["opengl"]["projection"])
    clip = proj @ v @ np.append(p, 1.0)
    ndc = clip[:3] / clip[3]
    w, h = d["film"]["width"], d["film"]["height"]
    return (ndc[0] + 1) / 2 * w, (1 - ndc[1]) / 2 * h, ndc[2], clip[3]


def _d3d_project(d: dict, p: np.ndarray):
    """(x px, y px, ndc z, clip w) the Direct3D way: row vectors, p_clip = p @ V @ P."""
    v, proj = np.array(d["direct3d"]["view"]), np.array(d["direct3d"]["projection"])
    clip = np.append(p, 1.0) @ v @ proj
    ndc = clip[:3] / clip[3]
    w, h = d["film"]["width"], d["film"]["height"]
    return (ndc[0] + 1) / 2 * w, (1 - ndc[1]) / 2 * h, ndc[2], clip[3]


def _lookat(name: str, params: dict):
    """origin, target, up, horizontal fov (degrees) read from the scene XML itself."""
    root = ET.parse(registry.get(name).path).getroot()
    defaults = {e.get("name"): e.get("value") for e in root.iter("default")} | params
    sensor = root.find("sensor")
    assert sensor.get("type") == "perspective"
    fov_axis = sensor.find("string[@name='fov_axis']")
    assert fov_axis is None or fov_axis.get("value") == "x"
    look = sensor.find("transform/lookat")

    def vec(attr):
        text = look.get(attr)
        for k, v in defaults.items():
            text = text.replace(f"${k}", v)
        return np.array([float(t) for t in text.split(",")])

    return vec("origin"), vec("target"), vec("up"), float(sensor.find("float[@name='fov']").get("value"))


def _hand_projection(origin, target, up, x_fov, width, height, p):
    """A pinhole look-at, derived from scratch: pixel (x, y), top-left origin, and depth."""
    f = (target - origin) / np.linalg.norm(target - origin)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    q = p - origin
    depth = q @ f
    tan_x = math.tan(math.radians(x_fov) / 2)
    tan_y = tan_x * height / width
    return (width / 2 * (1 + (q @ r) / (depth * tan_x)),
            height / 2 * (1 - (q @ u) / (depth * tan_y)), depth)


def _test_points(loaded, d) -> list[np.ndarray]:
    """The look-at target and every mesh vertex in front of the camera, between near and far."""
    name = loaded.name
    _, target, _, _ = _lookat(name, loaded.parameters)
    cam = d["camera"]
    pos, fwd = np.array(cam["position"]), np.array(cam["forward"])
    pts = [target]
    for mesh in loaded.data.meshes:
        for v in mesh.positions.astype(np.float64):
            if cam["near"] * 1.01 < (v - pos) @ fwd < cam["far"] * 0.99:
                pts.append(v)
    assert len(pts) > 8
    return pts


def test_gl_matrices_are_the_rasterizers_own(case):
    loaded, d, _ = case
    cam = loaded.data.camera
    assert np.array_equal(np.array(d["opengl"]["view"]), cam.view_matrix())
    assert np.array_equal(np.array(d["opengl"]["projection"]), cam.projection_matrix())
    assert (d["film"]["width"], d["film"]["height"]) == loaded.resolution


def test_both_conventions_and_a_hand_derivation_give_the_same_pixel(case):
    loaded, d, params = case
    origin, target, up, fov = _lookat(loaded.name, params)
    w, h = d["film"]["width"], d["film"]["height"]
    for p in _test_points(loaded, d):
        gx, gy, _, _ = _gl_project(d, p)
        dx, dy, _, _ = _d3d_project(d, p)
        hx, hy, _ = _hand_projection(origin, target, up, fov, w, h, p)
        assert abs(gx - dx) < PIXEL_TOL and abs(gy - dy) < PIXEL_TOL, (p, gx, gy, dx, dy)
        # Mitsuba keeps the camera in float32: the hand derivation is float64 from the XML.
        assert abs(gx - hx) < PIXEL_TOL and abs(gy - hy) < PIXEL_TOL, (p, gx, gy, hx, hy)
    # The look-at target is the image centre.
    gx, gy, _, _ = _gl_project(d, target)
    assert abs(gx - w / 2) < PIXEL_TOL and abs(gy - h / 2) < PIXEL_TOL


def test_pixels_match_mitsubas_own_camera_rays(case):
    """A point on the ray Mitsuba traces through film position (u, v) (v = 0 the top row)
    lands on pixel (u * width, v * height) in both conventions."""
    loaded, d, _ = case
    mi = scenes.mitsuba_variant.mitsuba()
    sensor = loaded.mitsuba.sensors()[0]
    w, h = d["film"]["width"], d["film"]["height"]
    for u, v in [(0.5, 0.5), (0.1, 0.2), (0.9, 0.15), (0.3, 0.85), (0.5 / w, 0.5 / h)]:
        ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5, 0.5))
        o = np.array(ray.o, dtype=np.float64).ravel()
        dirn = np.array(ray.d, dtype=np.float64).ravel()
        p = o + 2.0 * dirn
        for project in (_gl_project, _d3d_project):
            x, y, _, _ = project(d, p)
            # Mitsuba's rays are float32: ~1e-6 relative, well under 1e-3 px at these sizes.
            assert abs(x - u * w) < 1e-3 and abs(y - v * h) < 1e-3, (project.__name__, u, v, x, y)


def test_depth_ranges_and_monotone_in_view_depth(case):
    loaded, d, _ = case
    cam = d["camera"]
    pos, fwd = np.array(cam["position"]), np.array(cam["forward"])
    n, f = cam["near"], cam["far"]
    # Points at exact view depths t, slightly off-axis: placed in GL view space and taken back
    # to world space (float64), so the float32 camera frame adds no depth error near 1e-3.
    to_world = np.linalg.inv(np.array(d["opengl"]["view"]))
    depths = np.geomspace(n, f, 41)
    gl, dx = [], []
    for t in depths:
        p = (to_world @ np.array([0.05 * t, -0.03 * t, -t, 1.0]))[:3]
        _, _, gz, gw = _gl_project(d, p)
        _, _, dz, dw = _d3d_project(d, p)
        assert gw == pytest.approx(t, rel=1e-9) and dw == pytest.approx(t, rel=1e-9)
        assert (p - pos) @ fwd == pytest.approx(t, rel=1e-6)
        gl.append(gz)
        dx.append(dz)
    gl, dx = np.array(gl), np.array(dx)
    assert gl[0] == pytest.approx(-1.0, abs=1e-9) and gl[-1] == pytest.approx(1.0, abs=1e-9)
    assert dx[0] == pytest.approx(0.0, abs=1e-9) and dx[-1] == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.diff(gl) > 0) and np.all(np.diff(dx) > 0)
    assert np.all((gl >= -1 - 1e-9) & (gl <= 1 + 1e-9))
    assert np.all((dx >= -1e-9) & (dx <= 1 + 1e-9))
    # The same depth buffer up to the range: d3d z = (gl z + 1) / 2.
    np.testing.assert_allclose(dx, (gl + 1) / 2, atol=1e-9)
    for p in _test_points(loaded, d):
        _, _, gz, _ = _gl_project(d, p)
        _, _, dz, _ = _d3d_project(d, p)
        assert -1 <= gz <= 1 and 0 <= dz <= 1
        assert dz == pytest.approx((gz + 1) / 2, abs=1e-9)


def test_camera_fields_agree_with_the_matrices(case):
    loaded, d, _ = case
    cam = d["camera"]
    w, h = d["film"]["width"], d["film"]["height"]
    assert cam["aspect"] == pytest.approx(w / h)
    # The vertical fov: the top edge's centre is at y = 0 for a point tan(y_fov/2) above axis.
    pos, fwd, up = (np.array(cam[k]) for k in ("position", "forward", "up"))
    top = pos + fwd + math.tan(math.radians(cam["y_fov_deg"]) / 2) * up
    x, y, _, _ = _gl_project(d, top)
    assert abs(x - w / 2) < PIXEL_TOL and abs(y) < PIXEL_TOL
    assert np.cross(fwd, up) == pytest.approx(np.array(cam["right"]), abs=1e-7)
    for k in ("forward", "up", "right"):
        assert np.linalg.norm(cam[k]) == pytest.approx(1.0)
    assert set(d["conventions"]) == {"image", "opengl", "direct3d"}


def test_cli_prints_the_camera_json():
    r = _ssgi("scenes", "cornell", "--camera")
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["scene"] == "cornell" and d["film"] == {"width": 128, "height": 128}
    cam = scenes.load("cornell").data.camera
    assert np.array_equal(np.array(d["opengl"]["view"]), cam.view_matrix())
    assert np.array_equal(np.array(d["opengl"]["projection"]), cam.projection_matrix())
    assert np.array(d["direct3d"]["view"]).shape == (4, 4)
    assert "row 0 is the top row" in d["conventions"]["image"].lower()
    assert "-z" in d["conventions"]["opengl"] and "[-1, 1]" in d["conventions"]["opengl"]
    assert "+z" in d["conventions"]["direct3d"] and "[0, 1]" in d["conventions"]["direct3d"]
    gx, gy, _, _ = _gl_project(d, np.array([0.0, 1.0, 0.0]))
    assert abs(gx - 64) < PIXEL_TOL and abs(gy - 64) < PIXEL_TOL


def test_cli_res_and_set_reach_the_camera():
    r = _ssgi("scenes", "grazing", "--camera", "--res", "80x48", "--set", "camera_height=1")
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["film"] == {"width": 80, "height": 48} and d["parameters"] == {"camera_height": "1"}
    assert d["camera"]["position"][1] == pytest.approx(1.0)


@pytest.mark.parametrize("args, fragments", [
    (("scenes", "no-such-scene", "--camera"), ("unknown scene 'no-such-scene'",)),
    (("scenes", "--camera"), ("--camera", "exactly one SCENE", "got 0")),
    (("scenes", "cornell", "furnace", "--camera"), ("exactly one SCENE", "got 2")),
    (("scenes", "cornell", "--camera", "--res", "0x4"), ("resolution", "0x4")),
    (("scenes", "--res", "64"), ("--res", "SCENE")),
    (("scenes", "cornell", "--camera", "--set", "spp"), ("KEY=VALUE", "'spp'")),
], ids=["unknown-scene", "no-scene", "two-scenes", "bad-res", "res-without-scene", "bad-set"])
def test_cli_bad_input(args, fragments):
    assert_bad_input(_ssgi(*args), *fragments)
