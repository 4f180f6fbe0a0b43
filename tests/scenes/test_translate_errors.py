"""Scenes the translator must refuse, by name of plugin, parameter and file."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

import scenes
from scenes.errors import SceneError

CAMERA = """
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
            <rfilter type="box"/></film>
    </sensor>"""


def write_scene(tmp_path, body: str, name: str = "scene.xml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(f"""<scene version="3.0.0">{CAMERA}{body}</scene>"""))
    return path


@pytest.mark.parametrize("body, fragments", [
    ('<shape type="sphere"><bsdf type="dielectric"/></shape>', ["SmoothDielectric", "not supported"]),
    ('<shape type="sphere"><bsdf type="roughconductor"/></shape>', ["roughconductor", "distribution", "beckmann"]),
    ('<shape type="sphere"><bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.3"/></bsdf></shape>',
     ["alpha_u", "anisotropic"]),
    ('<shape type="cylinder"/>', ["Cylinder", "not supported"]),
    ('<shape type="sphere"><bsdf type="diffuse"><texture type="checkerboard" name="reflectance"/>'
     '</bsdf></shape>', ["diffuse", "reflectance", "bitmap"]),
    ('<shape type="sphere"/><emitter type="projector"><float name="fov" value="30"/></emitter>',
     ["Projector", "not supported"]),
    # Mitsuba only warns; what it intersects is no ellipsoid (a review: pixels off by 2x)
    ('<shape type="sphere"><transform name="to_world"><scale x="0.5" y="0.3" z="0.4"/>'
     '</transform></shape>',
     ["parameter 'to_world'", "a sphere's transform must scale it uniformly",
      "got scale factors 0.5, 0.4, 0.3"]),
    # Neither renderer models participating media: a foggy scene had been compared as the
    # same scene in clear air (its Mitsuba volpath mean 0.31 against 0.12 without the fog)
    ('<medium type="homogeneous" id="fog"><float name="scale" value="0.5"/></medium>'
     '<shape type="sphere"><ref name="interior" id="fog"/></shape>',
     ["participating media are not supported", "shape", "(inside) is inside a HomogeneousMedium"]),
])
@pytest.mark.filterwarnings("ignore:.*shouldn't contain non-uniform scaling")  # Mitsuba's own
def test_unsupported_content_is_refused_by_name(tmp_path, body, fragments):
    path = write_scene(tmp_path, body)
    with pytest.raises(SceneError) as err:
        scenes.load(path)
    message = str(err.value)
    assert str(path) in message or path.name in message
    for f in fragments:
        assert f in message, (f, message)


def test_scene_parameters_are_checked(tmp_path):
    with pytest.raises(SceneError, match="no scene parameter 'bogus'"):
        scenes.load("far-wall", parameters={"bogus": "1"})
    with pytest.raises(SceneError, match="must be finite"):
        scenes.load("far-wall", parameters={"d": "nan"})
    with pytest.raises(SceneError, match="must be finite"):
        scenes.load("far-wall", parameters={"d": "inf"})


@pytest.mark.parametrize("text", ["0", "-4", "4x0", "20000", "12xx3", "abc"])
def test_bad_resolutions(text):
    with pytest.raises(SceneError, match="resolution"):
        scenes.parse_resolution(text)


def test_any_xml_path_is_a_scene(tmp_path):
    path = write_scene(tmp_path, '<shape type="sphere"/><emitter type="constant"/>', "mine.xml")
    loaded = scenes.load(str(path))
    assert loaded.name == "mine"
    assert loaded.data.meshes[0].source_plugin == "sphere"


def test_content_hash_follows_included_files(tmp_path):
    """Editing a file the scene only <include>s must change the hash (else stale references)."""
    part = tmp_path / "part.xml"
    part.write_text('<scene version="3.0.0"><shape type="sphere"/></scene>')
    path = write_scene(tmp_path, '<include filename="part.xml"/><emitter type="constant"/>')
    before = scenes.load(path).content_hash
    part.write_text('<scene version="3.0.0"><shape type="sphere"><float name="radius" '
                    'value="2"/></shape></scene>')
    after = scenes.load(path).content_hash
    assert before != after


LOOK = '<lookat origin="0,3,0" target="0,0,0" up="0,0,1"/>'


@pytest.mark.parametrize("emitter, accepted", [
    # Mitsuba scales a directional light's irradiance with its transform's scale
    (f'<emitter type="directional"><transform name="to_world"><scale value="2"/>{LOOK}'
     '</transform></emitter>', False),
    (f'<emitter type="directional"><transform name="to_world">{LOOK}</transform></emitter>',
     True),
    # a spot's cone turns elliptical under a non-uniform scale; a uniform one changes nothing
    (f'<emitter type="spot"><transform name="to_world"><scale x="2" y="1" z="1"/>{LOOK}'
     '</transform></emitter>', False),
    (f'<emitter type="spot"><transform name="to_world"><scale value="3"/>{LOOK}</transform>'
     '</emitter>', True),
    # and an environment map's lookup changes under any scale; a mirror is a rotation's kin
    ('<emitter type="envmap"><string name="filename" value="sky.exr"/>'
     '<transform name="to_world"><scale value="2"/></transform></emitter>', False),
    ('<emitter type="envmap"><string name="filename" value="sky.exr"/>'
     '<transform name="to_world"><scale x="-1" y="1" z="1"/><rotate y="1" angle="30"/>'
     '</transform></emitter>', True),
])
def test_an_emitter_transform_that_scales_its_light_is_refused(tmp_path, emitter, accepted):
    """Mitsuba renders these scales (measured by a review: 2x the light of a directional
    scaled by 2, 1.5x an environment's, an elliptical spot) where the rasterizer normalised
    them away, silently; they are refused, by plugin, parameter and the scale factors."""
    from scenes.assets import write_exr

    write_exr(tmp_path / "sky.exr", np.full((8, 16, 3), 0.5, np.float32))
    path = write_scene(tmp_path, f'<shape type="sphere"/>{emitter}')
    if accepted:
        scenes.load(path)
        return
    with pytest.raises(SceneError) as err:
        scenes.load(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message
    for f in ("to_world", "the transform may only rotate", "scale factors"):
        assert f in message, (f, message)


def test_a_sensor_inside_a_medium_is_refused(tmp_path):
    path = tmp_path / "fog.xml"
    path.write_text(write_scene(tmp_path, '<shape type="sphere"/>').read_text().replace(
        '<sensor type="perspective">',
        '<medium type="homogeneous" id="fog"/><sensor type="perspective"><ref id="fog"/>'))
    with pytest.raises(SceneError, match=r"participating media are not supported \(the sensor "
                                         r"is inside a HomogeneousMedium\)"):
        scenes.load(path)


@pytest.mark.parametrize("integrator", ['<integrator type="path"/>',
                                        '<integrator type="path"><integer name="max_depth" '
                                        'value="-1"/></integrator>'])
def test_an_unlimited_path_depth_is_minus_one(tmp_path, integrator):
    """Mitsuba prints its default, -1 (unlimited), as 4294967295: the full reference had
    refused that as out of bounds, an internal error (exit 70)."""
    from groundtruth.render import component_params

    loaded = scenes.load(write_scene(tmp_path, integrator + '<shape type="sphere"/>'))
    assert loaded.data.max_depth == -1
    assert component_params(loaded, "full") == {"max_depth": -1}


# An open box (a lampshade), its faces wound to emit outwards; SHADE_INWARDS emits into it
# and down through its open bottom
LAMPSHADE_OBJ = """v -0.3 0.5 -0.3
v 0.3 0.5 -0.3
v 0.3 0.5 0.3
v -0.3 0.5 0.3
v -0.3 1 -0.3
v 0.3 1 -0.3
v 0.3 1 0.3
v -0.3 1 0.3
f 1 5 6
f 1 6 2
f 2 6 7
f 2 7 3
f 3 7 8
f 3 8 4
f 4 8 5
f 4 5 1
f 5 8 7
f 5 7 6
"""
SHADE_INWARDS = "".join(
    "f " + " ".join(reversed(line.split()[1:])) + "\n" if line.startswith("f ") else line + "\n"
    for line in LAMPSHADE_OBJ.splitlines())
EMITTING = '<emitter type="area"><rgb name="radiance" value="3"/></emitter>'


@pytest.mark.parametrize("shape, refused", [
    ('<shape type="rectangle">' + EMITTING + '</shape>', False),
    ('<shape type="rectangle"><boolean name="flip_normals" value="true"/>' + EMITTING
     + '</shape>', False),
    ('<shape type="disk">' + EMITTING + '</shape>', False),
    ('<shape type="sphere"><float name="radius" value="0.3"/>' + EMITTING + '</shape>', False),
    ('<shape type="cube"><transform name="to_world"><scale value="0.3"/></transform>'
     + EMITTING + '</shape>', False),
    # emitting inwards: the reference keeps the light inside, the rasterizer lit the room
    ('<shape type="cube"><boolean name="flip_normals" value="true"/>' + EMITTING + '</shape>',
     True),
    ('<shape type="sphere"><boolean name="flip_normals" value="true"/>' + EMITTING + '</shape>',
     True),
    ('<shape type="obj"><string name="filename" value="shade.obj"/>' + EMITTING + '</shape>',
     False),  # open, but convex and emitting outwards: no face stands in front of another
    ('<shape type="obj"><string name="filename" value="inwards.obj"/>' + EMITTING + '</shape>',
     True),
], ids=["rectangle", "rectangle-flipped", "disk", "sphere", "cube", "cube-inwards",
        "sphere-inwards", "lampshade-outwards", "lampshade-inwards"])
def test_an_area_emitter_that_can_shadow_its_own_light_is_refused(tmp_path, shape, refused):
    """The rasterizer's area-light samples leave their own mesh out of their shadow maps: a
    lampshade's inner faces lit the whole floor through the outer ones (relMSE 0.08)."""
    (tmp_path / "shade.obj").write_text(LAMPSHADE_OBJ)
    (tmp_path / "inwards.obj").write_text(SHADE_INWARDS)
    path = write_scene(tmp_path, '<shape type="rectangle"><transform name="to_world">'
                       '<rotate x="1" angle="-90"/><scale value="3"/></transform></shape>' + shape)
    if not refused:
        assert any(e.mesh >= 0 for e in scenes.load(path).data.emitters
                   if type(e).__name__ == "AreaLight")
        return
    with pytest.raises(SceneError, match="an area emitter whose surface can shadow its own "
                                         "light is not supported .* a vertex lies [0-9.e-]+ "
                                         r"in front of face \d+ \(of \d+\)"):
        scenes.load(path)


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q


def _flat(points, tris, rot, origin):
    """float32 positions of ``points`` (rows) turned by ``rot`` and moved to ``origin``, the
    normals those of the faces' plane."""
    pos = (np.asarray(points, float) @ rot.T + origin).astype(np.float32)
    nrm = np.tile((np.array([0.0, 0.0, 1.0]) @ rot.T).astype(np.float32), (len(points), 1))
    return pos, nrm, np.asarray(tris, np.uint32)


@pytest.mark.parametrize("seed", range(20))
def test_a_flat_panel_is_an_emitter_anywhere_and_with_a_sliver(seed):
    """A 1 m panel 1000 units out, and one with a collinear sliver (as CAD exports leave), in
    any orientation: float32's rounding had put a vertex "in front" of the other triangle, or
    the sliver's normal anywhere (a review: refused in 15 and 31 of 50 orientations)."""
    from scenes.translate import _check_emitter_cannot_shadow_itself as check

    rot = _rotation(seed)
    quad = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    check(*_flat(quad, [(0, 1, 2), (0, 2, 3)], rot, np.full(3, 1000.0)), "far panel")
    sliver = quad + [(0.5, 0, 0)]  # on the edge 0-1: the triangle 0, 4, 1 has no area
    check(*_flat(sliver, [(0, 4, 2), (4, 1, 2), (0, 2, 3), (0, 4, 1)], rot, np.zeros(3)),
          "sliver")


def _torus(major: int, minor: int, radii=(1.0, 0.3)):
    u, v = np.meshgrid(np.arange(major) * 2 * np.pi / major, np.arange(minor) * 2 * np.pi / minor,
                       indexing="ij")
    big, small = radii
    centre = np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], -1)
    normal = centre * np.cos(v)[..., None] + np.array([0.0, 0.0, 1.0]) * np.sin(v)[..., None]
    pos = (centre * big + normal * small).reshape(-1, 3).astype(np.float32)
    i, j = np.meshgrid(np.arange(major), np.arange(minor), indexing="ij")
    a, b = i * minor + j, ((i + 1) % major) * minor + j
    c, d = ((i + 1) % major) * minor + (j + 1) % minor, i * minor + (j + 1) % minor
    tris = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return pos, normal.reshape(-1, 3).astype(np.float32), tris.astype(np.uint32)


@pytest.mark.parametrize("major", [256, 2048])
def test_a_ring_light_is_refused_however_fine(major):
    """Its inner faces light each other across the hole. Tested edge by edge with a fixed
    tolerance of the mesh's size, a fine tessellation's bends (each below it) had passed."""
    from scenes.translate import _check_emitter_cannot_shadow_itself as check

    with pytest.raises(SceneError, match="can shadow its own light"):
        check(*_torus(major, 12), "torus")


@pytest.mark.parametrize("transform, refused", [
    # the push over this scene's diagonal (5.7), and what MAX_RAY_PUSH's measurements found there
    ("", False),  # 4.7e-5
    ('<translate x="100"/>', False),  # 1.6e-3: one-bounce light 0.2 % low
    ('<scale value="1e-2"/>', False),  # 1.6e-3: cornell so scaled has no value 4 sigma off
    ('<translate x="1000"/>', True),  # 1.6e-2: 1.5 % of the glossy one-bounce light lost
    ('<translate x="10000"/>', True),  # 0.16: 26 % lost
    ('<scale value="1e-3"/>', True),  # 1.6e-2: cornell so scaled lit 0.8 % of its direct values
])
def test_a_scene_too_small_or_too_far_out_for_mitsubas_ray_offsets_is_refused(tmp_path,
                                                                             transform, refused):
    """Mitsuba starts each ray (1 + max|p|) x 8.9e-5 off its surface: a 1-unit scene 10,000
    units from the origin had lost a quarter of its one-bounce light in the reference, and one
    of 1e-6 units had a black one, each judged as a number (exit 0)."""
    body = (f'<shape type="rectangle"><transform name="to_world"><scale value="2"/>'
            f'<rotate x="1" angle="-90"/>{transform}</transform></shape>'
            f'<shape type="sphere"><transform name="to_world"><translate y="0.5"/>{transform}'
            f'</transform><float name="radius" value="0.5"/></shape>'
            '<emitter type="point"><point name="position" x="0" y="3" z="0"/></emitter>')
    path = write_scene(tmp_path, body)
    if not refused:
        scenes.load(path)
        return
    fix = "scale the scene up" if "scale" in transform else "move the scene to the origin"
    with pytest.raises(SceneError, match=r"Mitsuba pushes each ray .* off its surface, more "
                                         r"than 0.005 of the scene's size.*: " + fix):
        scenes.load(path)


@pytest.mark.parametrize("int_ior, refused", [(3.8, False), (3.9, True), (4.0, True)])
def test_a_plastic_beyond_mitsubas_diffuse_fresnel_fit_is_refused(tmp_path, int_ior, refused):
    """Mitsuba's fit of a plastic's internal diffuse Fresnel reflectance passes 1 at eta
    3.8469 and its plastic turns negative: such a scene had rendered a mean of 3247 (1 / (1 -
    fdr) clamped at 1e6) while its reference was refused for negative pixels."""
    from renderer.materials import fresnel_diffuse_reflectance
    from scenes.translate import MAX_PLASTIC_ETA

    assert fresnel_diffuse_reflectance(1 / MAX_PLASTIC_ETA) < 1.0  # the limit is the fit's
    assert fresnel_diffuse_reflectance(1 / (MAX_PLASTIC_ETA + 0.01)) >= 1.0
    path = write_scene(tmp_path, f"""
        <shape type="sphere"><bsdf type="plastic"><float name="int_ior" value="{int_ior}"/>
            <float name="ext_ior" value="1.0"/></bsdf></shape>
        <emitter type="point"><point name="position" x="0" y="0" z="4"/></emitter>""")
    if not refused:
        scenes.load(path)
        return
    with pytest.raises(SceneError) as err:
        scenes.load(path)
    assert ("bsdf 'bsdf0' ('plastic'), parameter 'int_ior / ext_ior': must be in (0, 3.84]"
            in str(err.value)), str(err.value)
    assert f"got {int_ior:.6g}" in str(err.value)
