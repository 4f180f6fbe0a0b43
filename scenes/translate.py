"""Loaded Mitsuba scene -> :class:`SceneData`.

Every value comes from the loaded Mitsuba objects (``mi.traverse`` and, for the few settings that
are not traversable such as the microfacet distribution, the object's description), so the
rasterizer sees what Mitsuba path-traces. A plugin or parameter that is not understood is a
:class:`SceneError` naming the plugin, the parameter and the file, never an approximation.
BSDFs are translated by :mod:`scenes.bsdfs`, parameters read by :mod:`scenes.params`.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from . import tessellate
from .bsdfs import material as _material
from .errors import SceneError
from .model import (FLOAT32_MAX, AreaLight, Camera, ConstantEnvironment, DirectionalLight,
                    EnvironmentMap, Material, Mesh, PointLight, SceneData, SpotLight, Texture)
from .params import Params as _Params
from .params import description_field as _description_field

SHAPE_PLUGINS = {"Mesh": "mesh", "OBJMesh": "obj", "PLYMesh": "ply", "SerializedMesh": "serialized",
                 "Rectangle": "rectangle", "Cube": "cube", "Sphere": "sphere", "Disk": "disk"}
EMITTER_PLUGINS = {"PointLight": "point", "SpotLight": "spot", "DirectionalEmitter": "directional",
                   "AreaLight": "area", "ConstantBackgroundEmitter": "constant",
                   "EnvironmentMapEmitter": "envmap"}


def _mesh_arrays(shape, plugin: str, source: Path, name: str):
    """(positions, normals, uvs, indices) in world space for any supported shape."""
    import mitsuba as mi

    params = mi.traverse(shape)
    if shape.is_mesh():
        pos = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
        idx = np.array(shape.faces_buffer(), dtype=np.int64).reshape(-1, 3)
        if shape.vertex_count() == 0 or shape.face_count() == 0:
            raise SceneError(f"{source}: plugin '{plugin}' has no triangles")
        if not shape.has_vertex_texcoords():
            # Mitsuba's uv on a mesh without texcoords is the hit's barycentrics (b1, b2) in
            # its triangle (a texture on it varies across each one): corners (0, 0), (1, 0),
            # (0, 1) of every triangle, which the rasterizer interpolates the same way. They
            # had all been (0, 0): one texel for the whole mesh.
            nrm = (np.array(shape.vertex_normals_buffer(), dtype=np.float64).reshape(-1, 3)
                   if shape.has_vertex_normals() else None)
            p, n, i = tessellate.flat_normals(pos, idx)
            if nrm is not None:
                n = nrm[idx.ravel()]
            if shape.has_flipped_normals():
                n = -n
            return p, n, np.tile(BARYCENTRIC_UV, (len(idx), 1)), i
        uv = np.array(shape.vertex_texcoords_buffer(), dtype=np.float64).reshape(-1, 2)
        if shape.has_vertex_normals():
            nrm = np.array(shape.vertex_normals_buffer(), dtype=np.float64).reshape(-1, 3)
            if shape.has_flipped_normals():
                nrm = -nrm
            return pos, nrm, uv, idx
        # Mitsuba shades such meshes with face normals: give the rasterizer the same.
        p, n, i = tessellate.flat_normals(pos, idx)
        if shape.has_flipped_normals():
            n = -n
        return p, n, uv[idx.ravel()], i
    to_world = np.array(params["to_world"].matrix, dtype=np.float64).reshape(4, 4)
    where = f"{source}: shape '{name}' (plugin '{plugin}'), parameter 'to_world'"
    factors = scale_factors(to_world, where)
    if factors.min() <= SINGULAR_RATIO * factors.max():
        raise SceneError(f"{where}: the transform "
                         "must be invertible (the normals transform by its inverse); got scale "
                         f"factors {_factors(factors)}")
    if plugin == "sphere":
        if factors.max() - factors.min() > LINEAR_TOLERANCE * factors.max():
            # Mitsuba only warns, and intersects something that is neither the ellipsoid nor
            # the sphere the tessellation would be (a review: relMSE 0.013, pixels off by 2x)
            raise SceneError(f"{where}: a sphere's transform must scale it uniformly (give "
                             f"'radius' and 'center', or use a mesh); got scale factors "
                             f"{_factors(factors)}")
        return tessellate.sphere(to_world, shape.has_flipped_normals())
    if plugin == "disk":
        return tessellate.disk(to_world, shape.has_flipped_normals())
    raise SceneError(f"{source}: shape plugin '{plugin}' is not supported")


def _emitter(emitter, source: Path):
    cls = emitter.class_name()
    if cls not in EMITTER_PLUGINS:
        raise SceneError(f"{source}: emitter plugin '{cls}' is not supported (supported: "
                         f"{', '.join(sorted(EMITTER_PLUGINS.values()))})")
    kind = EMITTER_PLUGINS[cls]
    p = _Params(emitter, kind, source)
    if kind == "point":
        e = PointLight(position=p.array("position").ravel()[:3],
                       intensity=np.array(p.value("intensity", "rgb")))
    elif kind == "spot":
        if _texture_is_not_constant(p):
            raise p.error("texture", "a projected spot texture is not supported")
        p.used.add("texture.value")
        to_world = _matrix(p.raw("to_world"))
        _check_linear(p, to_world, uniform_scale=True,
                      why="Mitsuba makes its cone elliptical under a non-uniform scale")
        e = SpotLight(to_world=to_world,
                      intensity=np.array(p.value("intensity", "rgb")),
                      cutoff_angle=float(np.ravel(p.array("cutoff_angle"))[0]),
                      beam_width=float(np.ravel(p.array("beam_width"))[0]))
    elif kind == "directional":
        m = _matrix(p.raw("to_world"))
        _check_linear(p, m, uniform_scale=False,
                      why="Mitsuba scales the light's irradiance with it")
        d = m[:3, 2] / np.linalg.norm(m[:3, 2])
        e = DirectionalLight(direction=d, irradiance=np.array(p.value("irradiance", "rgb")))
    elif kind == "constant":
        e = ConstantEnvironment(radiance=np.array(p.value("radiance", "rgb")))
    elif kind == "envmap":
        data = np.array(p.raw("data"), dtype=np.float32)
        to_world = _matrix(p.raw("to_world"))
        _check_linear(p, to_world, uniform_scale=False,
                      why="Mitsuba's lookup of the map changes under a scale")
        e = EnvironmentMap(data=data[..., :3], to_world=to_world,
                           scale=float(np.ravel(p.array("scale"))[0]))
    else:  # area lights are attached to their shapes by translate()
        e = AreaLight(mesh=-1, radiance=np.array(p.value("radiance", "rgb")))
    p.check_consumed()
    return e


#: Relative tolerance of an emitter transform's rotation (a look-at's float rounding passes),
#: and of a sphere's uniform scale.
LINEAR_TOLERANCE = 1e-5
#: The uv of a triangle's corners on a mesh without texcoords: Mitsuba's (b1, b2).
BARYCENTRIC_UV = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
#: A shape transform whose smallest scale factor is at most this share of its largest is singular.
SINGULAR_RATIO = 1e-9


def scale_factors(m: np.ndarray, where: str) -> np.ndarray:
    """The scale factors (singular values, largest first) of a 4x4 transform's linear part."""
    linear = m[:3, :3]
    if not np.isfinite(linear).all():
        raise SceneError(f"{where}: must be finite; got {linear.ravel().tolist()}")
    try:
        return np.linalg.svd(linear, compute_uv=False)
    except np.linalg.LinAlgError:  # finite values too large or too small to decompose
        raise SceneError(f"{where}: cannot be decomposed into scale factors; got "
                         f"{linear.ravel().tolist()}") from None


def _factors(s: np.ndarray) -> str:
    return ", ".join(f"{v:.6g}" for v in s)


def _check_linear(p: _Params, m: np.ndarray, *, uniform_scale: bool, why: str) -> None:
    """An emitter's to_world may rotate (and mirror), and a spot's may scale uniformly; any
    other scale changes the Mitsuba image in a way the rasterizer does not model (``why``)."""
    s = scale_factors(m, f"{p.source}: plugin '{p.plugin}', parameter 'to_world'")
    unit = s.max() if uniform_scale else 1.0
    if not unit > 0 or np.max(np.abs(s / unit - 1.0)) > LINEAR_TOLERANCE:
        rule = "rotate and scale uniformly" if uniform_scale else "rotate (and mirror)"
        raise p.error("to_world", f"the transform may only {rule}: {why}; got scale factors "
                                  f"{_factors(s)}")


def _texture_is_not_constant(p: _Params) -> bool:
    if "texture.value" not in p.items:
        return p.has("texture")
    return not np.allclose(np.array(p.items["texture.value"]), 1.0)


def _matrix(transform) -> np.ndarray:
    return np.array(transform.matrix, dtype=np.float64).reshape(4, 4)


class FilterWarning(UserWarning):
    """The scene's film filters with something else than the box the references assume."""


def _camera(sensor, source: Path) -> Camera:
    import mitsuba as mi

    if sensor.class_name() != "PerspectiveCamera":
        raise SceneError(f"{source}: sensor plugin '{sensor.class_name()}' is not supported "
                         "(supported: perspective)")
    p = mi.traverse(sensor)
    size = [int(v) for v in p["film.size"]]
    crop = [int(v) for v in p["film.crop_size"]]
    if crop != size:
        raise SceneError(f"{source}: plugin 'hdrfilm', parameter 'crop_width/crop_height': "
                         f"crop windows are not supported; got {crop} of {size}")
    for k in ("principal_point_offset_x", "principal_point_offset_y"):
        if abs(float(np.ravel(p[k])[0])) > 0:
            raise SceneError(f"{source}: plugin 'perspective', parameter '{k}': must be 0")
    rfilter = sensor.film().rfilter().class_name()
    if rfilter != "BoxFilter":
        # groundtruth/footprint.py: the centre sensor renders into a box-filtered film.
        warnings.warn(f"{source}: the film's reconstruction filter is '{rfilter}', not box: the "
                      "pixel-centre references (--footprint centre, the comparisons' default) "
                      "use a box film with every ray through its pixel's centre (within 1/256 "
                      "of a pixel), as the rasterizer samples; --footprint area keeps the "
                      f"'{rfilter}', which spreads each sample over neighbouring pixels",
                      FilterWarning, stacklevel=2)
    return Camera(to_world=_matrix(p["to_world"]), x_fov=float(np.ravel(p["x_fov"])[0]),
                  near=float(p["near_clip"]), far=float(p["far_clip"]),
                  width=size[0], height=size[1])


def translate(scene, source: Path, parameters: dict | None = None,
              content_hash: str = "") -> SceneData:
    """Build :class:`SceneData` from a scene loaded by Mitsuba from ``source``."""
    sensors = scene.sensors()
    if len(sensors) != 1:
        raise SceneError(f"{source}: exactly one sensor is needed; got {len(sensors)}")
    camera = _camera(sensors[0], source)

    materials: list[Material] = []
    material_index: dict[int, int] = {}
    meshes: list[Mesh] = []
    emitters: list = [_emitter(e, source) for e in scene.emitters()
                      if e.class_name() != "AreaLight"]
    for i, shape in enumerate(scene.shapes()):
        cls = shape.class_name()
        plugin = SHAPE_PLUGINS.get(cls)
        if plugin is None:
            raise SceneError(f"{source}: shape plugin '{cls}' is not supported (supported: "
                             f"{', '.join(sorted(set(SHAPE_PLUGINS.values())))})")
        bsdf = shape.bsdf()
        key = bsdf.ptr if hasattr(bsdf, "ptr") else id(bsdf)
        if key not in material_index:
            material_index[key] = len(materials)
            materials.append(_material(bsdf, len(materials), source))
        name = shape.id() or f"{plugin}{i}"
        pos, nrm, uv, idx = _mesh_arrays(shape, plugin, source, name)
        emitter_index = None
        if shape.emitter() is not None:
            _check_emitter_cannot_shadow_itself(pos, nrm, idx, f"{source}: shape '{name}'")
            area = _emitter(shape.emitter(), source)
            emitter_index = len(emitters)
            emitters.append(AreaLight(mesh=len(meshes), radiance=area.radiance))
        meshes.append(Mesh(name=name,
                           positions=np.ascontiguousarray(pos, dtype=np.float32),
                           normals=np.ascontiguousarray(nrm, dtype=np.float32),
                           uvs=np.ascontiguousarray(uv, dtype=np.float32),
                           indices=np.ascontiguousarray(idx, dtype=np.uint32),
                           material=material_index[key], emitter=emitter_index,
                           source_plugin=plugin))
    if not meshes:
        raise SceneError(f"{source}: the scene has no shapes")
    _check_no_media(sensors[0], scene, source)
    max_depth, hide_emitters = None, False
    if scene.integrator() is not None:
        # not in the integrator's description: read from the object (both renderers had shown
        # the emitters a hide_emitters scene hides)
        hide_emitters = bool(getattr(scene.integrator(), "hide_emitters", False))
        depth = _description_field(scene.integrator(), "max_depth")
        max_depth = int(depth) if depth is not None else None
        if max_depth is not None and max_depth >= 2**31:
            # Mitsuba keeps it unsigned and prints -1 (unlimited, its default) as 4294967295,
            # which the full reference had refused as out of bounds (exit 70)
            max_depth -= 2**32
    data = SceneData(source=source, parameters=dict(parameters or {}), meshes=tuple(meshes),
                     materials=tuple(materials), emitters=tuple(emitters), camera=camera,
                     max_depth=max_depth, content_hash=content_hash,
                     hide_emitters=hide_emitters)
    _check_finite(data, source)
    _check_ranges(data, source)
    return data


#: Float32 positions are off by up to 2^-24 of their size: 8 of those (of the mesh's largest
#: coordinate or its diagonal) make a plane's error, within which a vertex is on it.
ROUNDING = 8 * 2.0**-24
#: A vertex of an open mesh this far (of its diagonal) in front of a face's plane can shadow
#: the face's light: a CAD panel's noise below it shadows nothing but grazing light.
SELF_SHADOW_TOLERANCE = 1e-5
SELF_SHADOW_ENTRIES = 2**22  # vertices x faces in one product (32 MB)


def _check_emitter_cannot_shadow_itself(pos, nrm, idx, where: str) -> None:
    """The rasterizer's area-light samples leave their own mesh out of their shadow maps (a
    sample on the surface would shadow itself): right where no part of the emitter can stand
    in front of another, a flat or convex one facing out, and wrong otherwise (a lampshade's
    inner faces lit the whole floor through the outer ones, relMSE 0.08; a cube emitting
    inwards lit the room, relMSE 1.7). So every vertex must lie on or behind every face's
    plane, on the side the face does not emit to (its vertex normals' side).

    - A flat mesh passes at once.
    - A closed, connected surface is convex when it is at every edge (the face beyond an edge
      bends away), one test an edge; to within float32's rounding, so that a fine
      tessellation's small bends, which add up to a ring light's hole, are each seen.
    - Any other mesh is tested vertex against face, within SELF_SHADOW_TOLERANCE."""
    given = np.asarray(idx, np.int64).reshape(-1, 3)
    p = np.asarray(pos, np.float64).reshape(-1, 3)
    diag = max(float(np.linalg.norm(p.max(0) - p.min(0))), 1e-30)
    rounding = ROUNDING * max(float(np.abs(p).max()), diag)
    # seams split a surface's positions, and a tessellation's seam and poles differ by rounding
    _, first, welded = np.unique(np.round(p / rounding), axis=0, return_index=True,
                                 return_inverse=True)
    verts, tri = p[first], welded.reshape(-1)[given]
    a, b, c = verts[tri[:, 0]], verts[tri[:, 1]], verts[tri[:, 2]]
    face = np.cross(b - a, c - a)
    length = np.linalg.norm(face, axis=1)
    longest = np.max(np.linalg.norm(np.stack([b - a, c - b, a - c]), axis=2), axis=0)
    # a sliver's height is within rounding: its normal points anywhere (CAD exports leave
    # collinear triangles); it emits next to nothing, and its vertices are tested all the same
    keep = length > rounding * np.maximum(longest, 1e-300)
    tri, face, a = tri[keep], face[keep] / length[keep, None], a[keep]
    shading = np.asarray(nrm, np.float64).reshape(-1, 3)[given[keep]].sum(axis=1)
    face *= np.where(np.einsum("ij,ij->i", face, shading) < 0, -1.0, 1.0)[:, None]
    offset = np.einsum("ij,ij->i", a, face)
    if not len(face):
        return

    def refuse(ahead: float, which: int):
        raise SceneError(
            f"{where}: an area emitter whose surface can shadow its own light is not "
            f"supported (the rasterizer's light samples ignore their own mesh): its faces must "
            f"be coplanar or form a convex surface emitting outwards (a mesh of several such "
            f"parts can be split into shapes of its own); a vertex lies {ahead:.3g} in front of "
            f"face {which} (of {len(given)})")

    if np.all(face @ face[0] > 1 - 1e-9) and np.all(np.abs(verts @ face[0] - offset[0]) <= rounding):
        return  # flat, facing one way
    pairs = _closed_surface_neighbours(tri)
    if pairs is not None:
        f, g, opposite = pairs
        ahead = np.einsum("ij,ij->i", verts[opposite], face[f]) - offset[f]
        worst = int(np.argmax(ahead))
        if ahead[worst] > rounding:
            refuse(float(ahead[worst]), int(np.flatnonzero(keep)[f[worst]]))
        return
    tol = max(SELF_SHADOW_TOLERANCE * diag, rounding)
    step = max(1, SELF_SHADOW_ENTRIES // len(verts))
    for start in range(0, len(face), step):
        ahead = (verts @ face[start:start + step].T).max(axis=0) - offset[start:start + step]
        worst = int(np.argmax(ahead))
        if ahead[worst] > tol:
            refuse(float(ahead[worst]), int(np.flatnonzero(keep)[start + worst]))


def _closed_surface_neighbours(tri: np.ndarray):
    """For a closed, connected surface (every edge shared by exactly two faces): (face, its
    neighbour across an edge, that neighbour's vertex off the edge), one row per face and
    edge; None for any other mesh."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(tri)
    corner = np.arange(3)
    ends = np.sort(np.stack([tri[:, corner], tri[:, (corner + 1) % 3]], axis=2), axis=2)
    ends = ends.reshape(-1, 2)  # face k's edges at rows 3k, 3k + 1, 3k + 2
    off = tri[:, (corner + 2) % 3].reshape(-1)  # each edge's own face's third vertex
    edges, inverse, counts = np.unique(ends, axis=0, return_inverse=True, return_counts=True)
    if n == 0 or not np.all(counts == 2):
        return None
    order = np.argsort(inverse.reshape(-1), kind="stable")
    first, second = order[0::2], order[1::2]  # the two rows of each edge
    f, g = first // 3, second // 3
    graph = coo_matrix((np.ones(len(f)), (f, g)), shape=(n, n))
    if connected_components(graph, directed=False)[0] != 1:
        return None
    return (np.concatenate([f, g]), np.concatenate([g, f]),
            np.concatenate([off[second], off[first]]))


def _check_no_media(sensor, scene, source: Path) -> None:
    """Participating media are refused: neither renderer models them (nor do the references'
    integrators), so a foggy scene had been compared as the same scene in clear air."""
    holders = [("the sensor", sensor.get_medium())]
    holders += [(f"emitter '{e.class_name()}'", e.get_medium()) for e in scene.emitters()]
    for shape in scene.shapes():
        if shape.is_medium_transition():
            name = shape.id() or shape.class_name()
            holders += [(f"shape '{name}' (inside)", shape.interior_medium()),
                        (f"shape '{name}' (outside)", shape.exterior_medium())]
    for where, medium in holders:
        if medium is not None:
            raise SceneError(f"{source}: participating media are not supported ({where} is "
                             f"inside a {medium.class_name()}); remove the medium and its refs")


def _check_finite(data: SceneData, source: Path) -> None:
    """Every number the renderer receives must be finite: Mitsuba accepts a NaN or Inf in a
    file (``<float name="radius" value="nan"/>``) and both renderers would then draw garbage.
    The error names the object and the field."""
    def bad(value) -> bool:
        if isinstance(value, Texture):
            return bad(value.data) or bad(value.to_uv)
        if isinstance(value, (int, float, np.ndarray, tuple, list)):
            arr = np.asarray(value, dtype=np.float64)
            return arr.size > 0 and not np.isfinite(arr).all()
        return False

    objects = ([(f"shape '{m.name}'", m) for m in data.meshes]
               + [(f"bsdf '{m.name}'", m) for m in _all_materials(data)]
               + [(f"emitter {i} ({e.kind})", e) for i, e in enumerate(data.emitters)]
               + [("sensor", data.camera)])
    for label, obj in objects:
        fields = dict(vars(obj))
        fields.update(fields.pop("params", None) or {})
        fields.pop("children", None)  # checked as materials of their own
        for name, value in fields.items():
            if bad(value):
                raise SceneError(f"{source}: {label}, parameter '{name}': must be finite; "
                                 f"got {_non_finite(value)}")


def _non_finite(value) -> str:
    """The first value that is not finite, as Mitsuba holds it: a number beyond float32's range
    in the file (1e300) reads as inf there, so the file's own text cannot be echoed."""
    if isinstance(value, Texture):
        arr = np.asarray(value.data, dtype=np.float64)
        where = "a texel of "
        if arr.size == 0 or np.isfinite(arr).all():
            arr, where = np.asarray(value.to_uv, dtype=np.float64), "its to_uv "
    else:
        arr, where = np.asarray(value, dtype=np.float64), ""
    v = float(arr.ravel()[~np.isfinite(arr.ravel())][0])
    if math.isnan(v):
        return f"{where}nan"
    return (f"{where}{v} (written so, or a number beyond float32's +-{FLOAT32_MAX:.4g}, such "
            f"as 1e300, which Mitsuba reads as {v})")


#: The most light any emitter may give (intensity, radiance, irradiance, an envmap texel times
#: its scale). A reference's variance is the square of its values in float32 (at most 3.4e38)
#: and one pixel may see a light 1e4 times brighter than it emits at unit distance: 1e9 keeps
#: both renderers and the statistics well inside float32.
MAX_EMISSION = 1e9
#: Coordinates: the rasterizer works in float32 and squares distances.
MAX_COORDINATE = 1e15
#: The camera's far/near ratio (the G-buffer's logarithmic depth is exact to 1e8).
MAX_DEPTH_RATIO = 1e8
#: Mitsuba starts every ray (1 + max|p|) x 8.94e-5 (math.RayEpsilon of its float variants) off
#: the surface it leaves, whatever the scene's size: a scene must be large beside that push at
#: its farthest point. Measured on a 1-unit scene (a box on a floor), its reference's one-bounce
#: glossy light against the scene at the origin (push / bounding diagonal 6e-5): 100 units out
#: (1.1e-3) 0.2 % low, 1,000 out (1.1e-2) 1.5 %, 10,000 out (0.11) 26 %, its AO 0.5 % high; a
#: scene of 1e-4 units is the last case; one of 1e-6 has a black one-bounce reference. Cornell
#: scaled by 1e-3 (2.6e-2) lit 0.8 % of its direct values that are shadowed at scale 1, by 1e-2
#: (2.6e-3) none beyond 4 sigma. The library's scenes lie within 3e-5 to 8e-5.
MAX_RAY_PUSH = 5e-3
#: The indices of refraction a BSDF may take, and conductors' eta and k.
MAX_IOR = 100.0
#: A smooth plastic's int_ior / ext_ior, at most: Mitsuba's fit of its internal diffuse Fresnel
#: reflectance (renderer.materials.fresnel_diffuse_reflectance) reaches 1 at 3.8469, and beyond
#: it Mitsuba's plastic is negative (its reference was refused for negative pixels, blaming
#: the reference) and the renderer's 1 / (1 - fdr) a gain of up to 1e6 (a mean of 3247 at 4).
MAX_PLASTIC_ETA = 3.84

_EMISSION = {"point": ("intensity",), "spot": ("intensity",), "directional": ("irradiance",),
             "constant": ("radiance",), "area": ("radiance",)}
_UNIT = {"reflectance", "diffuse_reflectance", "specular_reflectance", "alpha", "base_color",
         "roughness", "metallic", "spec_tint", "weight", "opacity"}


_DIELECTRIC_ETA = ("plastic", "roughplastic", "principled")


def _all_materials(data: SceneData) -> list[Material]:
    """The scene's materials and the nested BSDFs of its blends."""
    return [x for m in data.materials for x in (m, *m.children)]


def _values(value) -> np.ndarray:
    if isinstance(value, Texture):
        return np.asarray(value.data, dtype=np.float64)
    return np.asarray(value, dtype=np.float64)


def _range_error(source: Path, label: str, name: str, allowed: str, got) -> SceneError:
    return SceneError(f"{source}: {label}, parameter '{name}': must be in {allowed}; got {got:.6g}")


def _check_ray_push(data: SceneData, source: Path) -> None:
    """Refuse a scene too small, or too far from the origin, for Mitsuba's ray offsets
    (:data:`MAX_RAY_PUSH`): its references would lose the light near every surface, silently."""
    points = [m.positions.reshape(-1, 3) for m in data.meshes if m.positions.size]
    if not points:
        return
    lo = np.min([p.min(axis=0) for p in points], axis=0).astype(np.float64)
    hi = np.max([p.max(axis=0) for p in points], axis=0).astype(np.float64)
    import mitsuba as mi

    epsilon = float(mi.math.RayEpsilon)
    far = float(np.max(np.abs(np.concatenate([lo, hi]))))
    diagonal = float(np.linalg.norm(hi - lo))
    push = (1.0 + far) * epsilon
    if not push <= MAX_RAY_PUSH * diagonal:
        # far out, scaling about the origin keeps (1 + far) / diagonal: only moving it helps
        fix = ("move the scene to the origin" if far > 2.0 * diagonal else
               "scale the scene up (units of a metre or more)")
        raise SceneError(
            f"{source}: the scene's geometry spans {diagonal:.3g} units, {far:.3g} from the "
            f"origin at its farthest; Mitsuba pushes each ray (1 + {far:.3g}) x "
            f"{epsilon:.3g} = {push:.3g} off its surface, more than "
            f"{MAX_RAY_PUSH:g} of the scene's size, and the references would lose the light near "
            f"every surface: {fix}")


def _check_ranges(data: SceneData, source: Path) -> None:
    """Every number the translator hands on lies in the range both renderers handle: no
    negative light, reflectances in [0, 1], roughness in [0, 1], a camera with 0 < near < far.
    A value outside is refused at load, before any reference is rendered or cached; the error
    names the plugin, the parameter, the file and the allowed range."""
    for i, e in enumerate(data.emitters):
        label = f"emitter {i} ('{e.kind}')"
        for name in _EMISSION.get(e.kind, ()):
            v = _values(getattr(e, name))
            if v.size and (v.min() < 0 or v.max() > MAX_EMISSION):
                bad = v.min() if v.min() < 0 else v.max()
                raise _range_error(source, label, name, f"[0, {MAX_EMISSION:g}]", bad)
        if e.kind == "envmap":
            if not 0 <= e.scale <= MAX_EMISSION:
                raise _range_error(source, label, "scale", f"[0, {MAX_EMISSION:g}]", e.scale)
            v = _values(e.data)
            if v.size and (v.min() < 0 or v.max() * e.scale > MAX_EMISSION):
                bad = v.min() if v.min() < 0 else v.max() * e.scale
                raise _range_error(source, label, "data (texels x scale)",
                                   f"[0, {MAX_EMISSION:g}]", bad)
        if e.kind == "spot":
            if not 0 < e.cutoff_angle <= 90:
                raise _range_error(source, label, "cutoff_angle", "(0, 90] degrees",
                                   e.cutoff_angle)
            if not 0 < e.beam_width <= e.cutoff_angle:
                raise _range_error(source, label, "beam_width",
                                   f"(0, cutoff_angle = {e.cutoff_angle:g}] degrees", e.beam_width)
        if e.kind == "point" and np.abs(e.position).max() > MAX_COORDINATE:
            raise _range_error(source, label, "position", f"[-{MAX_COORDINATE:g}, "
                               f"{MAX_COORDINATE:g}]", float(np.abs(e.position).max()))
    for m in _all_materials(data):
        label = f"bsdf '{m.name}' ('{m.kind}')"
        params = dict(m.params)
        if m.opacity is not None:
            params["opacity"] = m.opacity
        for name, value in params.items():
            if isinstance(value, bool) or value is None:
                continue
            v = _values(value)
            if not v.size:
                continue
            if name in _UNIT and (v.min() < 0 or v.max() > 1):
                raise _range_error(source, label, name, "[0, 1]", v.min() if v.min() < 0 else v.max())
            if name in ("eta", "k") and (v.min() < 0 or v.max() > MAX_IOR
                                         or (name == "eta" and v.min() <= 0
                                             and m.kind in _DIELECTRIC_ETA)):
                lo = "(0" if m.kind in _DIELECTRIC_ETA and name == "eta" else "[0"
                raise _range_error(source, label, name, f"{lo}, {MAX_IOR:g}]",
                                   v.min() if v.min() <= 0 else v.max())
            if name == "eta" and m.kind == "plastic" and v.max() > MAX_PLASTIC_ETA:
                raise _range_error(source, label, "int_ior / ext_ior",
                                   f"(0, {MAX_PLASTIC_ETA:g}] (Mitsuba's diffuse Fresnel fit "
                                   "reaches 1 above it)", v.max())
    c = data.camera
    if not 0 < c.x_fov < 180:
        raise _range_error(source, "sensor ('perspective')", "fov", "(0, 180) degrees", c.x_fov)
    if not 0 < c.near < c.far:
        raise SceneError(f"{source}: sensor ('perspective'), parameters 'near_clip'/'far_clip': "
                         f"must satisfy 0 < near_clip < far_clip; got {c.near:.6g} and {c.far:.6g}")
    if c.far / c.near > MAX_DEPTH_RATIO * (1 + 1e-6):
        raise SceneError(f"{source}: sensor ('perspective'), parameters 'near_clip'/'far_clip': "
                         f"far_clip / near_clip must be at most {MAX_DEPTH_RATIO:g}; got "
                         f"{c.far / c.near:.6g}")
    if np.abs(c.to_world).max() > MAX_COORDINATE:
        raise _range_error(source, "sensor ('perspective')", "to_world",
                           f"[-{MAX_COORDINATE:g}, {MAX_COORDINATE:g}]",
                           float(np.abs(c.to_world).max()))
    for mesh in data.meshes:
        if mesh.positions.size and np.abs(mesh.positions).max() > MAX_COORDINATE:
            raise _range_error(source, f"shape '{mesh.name}' ('{mesh.source_plugin}')",
                               "vertex positions (to_world)",
                               f"[-{MAX_COORDINATE:g}, {MAX_COORDINATE:g}]",
                               float(np.abs(mesh.positions).max()))
    _check_ray_push(data, source)  # after the coordinates: one beyond them is told as such
