"""The generated real scenes (scenes/generate): the committed files are what the code makes,
and the scenes are what they claim (light only through the windows, a sun where the map puts
it, closed meshes, hundreds of shapes)."""
from __future__ import annotations

import re
import time

import numpy as np
import pytest

from scenes import assets, generate, registry
from scenes.generate import files, interior, materials, meshes, sky
from scenes.mitsuba_variant import mitsuba

ARTEFACTS = {a.path: a for a in generate.artefacts()}


@pytest.mark.parametrize("path", sorted(ARTEFACTS))
def test_committed_file_is_what_the_generator_makes(path):
    """`python -m scenes.generate` rewrites these; images by pixel and meshes by value (within a
    last-bit difference of another machine's libm), the XML by text."""
    made, committed = ARTEFACTS[path], generate.BUILTIN_DIR / path
    assert committed.is_file(), f"{committed} is missing: run python -m scenes.generate"
    if made.kind == "text":
        assert committed.read_text() == made.content, "stale: run python -m scenes.generate"
    elif made.kind == "ply":
        got_v, got_f = files.read_ply(committed.read_bytes())
        want_v, want_f = files.read_ply(made.content)
        np.testing.assert_array_equal(got_f, want_f)
        np.testing.assert_allclose(got_v, want_v, atol=1e-6)
    else:
        np.testing.assert_allclose(assets.read_exr(committed), made.content, rtol=2e-3, atol=1e-4)


def test_generation_is_deterministic():
    again = {a.path: a for a in generate.artefacts()}
    for path, a in ARTEFACTS.items():
        if a.kind == "exr":
            np.testing.assert_array_equal(again[path].content, a.content)
        else:
            assert again[path].content == a.content, path


def test_writing_twice_gives_the_same_bytes(tmp_path):
    """No timestamp or other state in the files: regenerating leaves git clean."""
    exr = next(a for a in ARTEFACTS.values() if a.kind == "exr")
    first = exr.write(tmp_path / "a").read_bytes()
    time.sleep(1.1)  # a time stamp has one-second resolution
    assert exr.write(tmp_path / "b").read_bytes() == first


def test_committed_assets_stay_small():
    total = sum((generate.BUILTIN_DIR / p).stat().st_size for p in ARTEFACTS)
    assert total < 1.5e6, total


def test_registered_with_their_generated_film():
    for name, module in (("env-sky", generate.env_sky), ("env-interior", interior)):
        info = registry.get(name)
        assert info is not None and info.path.is_file()
        assert info.resolution == module.FILM
        assert {"environment", "real-scene"} <= set(info.tags)


def test_interior_has_hundreds_of_shapes_as_its_description_says():
    xml = ARTEFACTS["env-interior.xml"].content
    count = xml.count("<shape ")
    assert count >= 400
    assert f"{count} shapes" in registry.get("env-interior").description


@pytest.mark.parametrize("model", materials.MODELS)
def test_every_material_model_loads_in_mitsuba(model):
    mi = mitsuba()
    scene = mi.load_file(str(registry.get("env-interior").path), parallel=False, optimize=False,
                         materials=model)
    kinds = {s.bsdf().class_name() for s in scene.shapes()}
    want = {"principled": {"Principled"}, "roughplastic": {"RoughPlastic", "RoughConductor"},
            "diffuse": {"SmoothDiffuse"}}[model]
    assert kinds == want


def test_sky_sun_to_sky_ratio():
    sun, sky_part = sky.horizontal_irradiance(files.as_half(sky.sky_map()))
    lum = np.array([0.2126, 0.7152, 0.0722])
    # The circumsolar glow next to the disk counts as sun here: a few percent above the target.
    assert sky.SUN_TO_SKY <= (sun @ lum) / (sky_part @ lum) <= 1.1 * sky.SUN_TO_SKY


@pytest.mark.parametrize("name, rotation", [("env-sky", generate.env_sky.SKY_ROTATION),
                                            ("env-interior", interior.SKY_ROTATION)])
def test_the_sun_is_where_the_map_says(name, rotation):
    """Mitsuba's envmap is brightest in the sun direction turned by the scene's rotation."""
    import drjit as dr

    mi = mitsuba()
    scene = mi.load_file(str(registry.get(name).path), parallel=False, optimize=False)
    env = scene.environment()
    t = np.radians(rotation)
    rot = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    want = rot @ sky.sun_direction()
    d = np.random.default_rng(3).normal(size=(20000, 3))
    d = np.concatenate([d / np.linalg.norm(d, axis=1, keepdims=True), want[None]])
    si = dr.zeros(mi.SurfaceInteraction3f, d.shape[0])
    si.wi = mi.Vector3f(*(-d.T.astype(np.float32)))
    rgb = np.array(env.eval(si))
    value = (rgb.T if rgb.shape[0] == 3 else rgb).sum(axis=1)
    brightest = d[np.argmax(value)]
    assert np.degrees(np.arccos(min(1.0, brightest @ want))) < 2 * sky.SUN_RADIUS_DEG
    assert value[-1] > 1000 * np.median(value)


def test_interior_light_enters_only_through_the_windows():
    """Rays from points inside the room that escape cross its boundary inside an opening."""
    mi = mitsuba()
    scene = mi.load_file(str(registry.get("env-interior").path), parallel=False, optimize=False)
    rng = np.random.default_rng(5)
    hx, hy, hz = interior.ROOM
    n = 20000
    o = np.c_[rng.uniform(-hx + 0.3, hx - 0.3, n), rng.uniform(0.2, hy - 0.2, n),
              rng.uniform(-hz + 0.3, hz - 0.3, n)]
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ray = mi.Ray3f(mi.Point3f(*o.T.astype(np.float32)), mi.Vector3f(*d.T.astype(np.float32)))
    escaped = ~np.array(scene.ray_intersect_preliminary(ray).is_valid(), bool)
    assert escaped.sum() > 100  # the windows are there
    o, d = o[escaped], d[escaped]
    # Where each escaping ray leaves the room's inner box.
    with np.errstate(divide="ignore"):
        t = np.min(np.stack([np.where(d[:, 0] != 0, (np.sign(d[:, 0]) * hx - o[:, 0]) / d[:, 0], np.inf),
                             np.where(d[:, 1] != 0, (np.where(d[:, 1] > 0, hy, 0) - o[:, 1]) / d[:, 1], np.inf),
                             np.where(d[:, 2] != 0, (np.sign(d[:, 2]) * hz - o[:, 2]) / d[:, 2], np.inf)]), axis=0)
    p = o + t[:, None] * d
    inside = np.zeros(len(p), bool)
    for wall, a, b, sill, head in interior.WINDOWS:
        on = np.isclose(p[:, 0], -hx, atol=1e-4) if wall == "left" else np.isclose(p[:, 2], -hz, atol=1e-4)
        along = p[:, 2] if wall == "left" else p[:, 0]
        inside |= on & (along > a - 1e-3) & (along < b + 1e-3) & (p[:, 1] > sill - 1e-3) & (p[:, 1] < head + 1e-3)
    assert inside.all(), p[~inside][:5]


@pytest.mark.parametrize("make", [meshes.vase, meshes.bowl, meshes.floor_lamp, meshes.pot,
                                  lambda: meshes.blob(seed=7)], ids=["vase", "bowl", "lamp", "pot", "blob"])
def test_meshes_are_closed_and_face_outwards(make):
    pos, nrm, faces = make()
    # Weld the seam and crease duplicates, then every edge must have exactly two faces.
    _, weld = np.unique(np.round(pos, 6), axis=0, return_inverse=True)
    f = weld.ravel()[faces]
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()
    tri = pos[faces]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    assert volume > 0
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-6)
    assert pos[:, 1].min() == pytest.approx(0.0, abs=1e-9)


def test_description_numbers_come_from_the_generator():
    text = registry.get("env-sky").description
    assert re.search(r"(\d+)-degree sun", text).group(1) == f"{2 * sky.SUN_RADIUS_DEG:g}"
    assert re.search(r"(\d+):1 sun to sky", text).group(1) == f"{sky.SUN_TO_SKY:g}"
