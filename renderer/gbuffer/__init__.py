"""The G-buffer pass: every mesh rasterised once into the textures of :mod:`renderer.frame`.

Per-pixel material values are resolved here exactly as Mitsuba does at a hit: bitmap textures
with Mitsuba's uv convention (v = 0 at the file's top row, bilinear or nearest, repeat wrap,
``to_uv``), the ``normalmap`` frame (interpolated normal, dp/du Gram-Schmidt-orthogonalised
against it), the ``bumpmap`` normal (bumpmap.cpp: dp/du and dp/dv of the triangle moved along
the interpolated normal by the height's uv gradient, bitmap.cpp's ``eval_1_grad``, their cross
product turned to the face normal's side), GGX alpha from a texture where the material has one,
principled's base colour, roughness and metallic, a blend's weight. A ``mask`` is alpha-tested:
a pixel whose opacity is below MASK_THRESHOLD is discarded (renderer/materials.py).

What the frame's channels hold per kind (renderer/frame.py): ``albedo.rgb`` is Mitsuba's
``eval_diffuse_reflectance`` (the aov integrator's ``albedo``: reflectance, diffuse_reflectance,
base_color; a blend's two weighted by its weight; 0 for conductors); ``material.x`` the GGX alpha
(principled: ``principled_encode`` of its roughness; a blend: its glossy nested BSDF's constant
alpha, for SSR); ``material.w`` principled's metallic or a blend's weight (0 otherwise).
Normal and bump maps use the triangles' dp/du, dp/dv, also on the tessellated analytic
``sphere`` and ``disk``, whose Mitsuba tangents are analytic: there the mapped normal is close
to Mitsuba's, not exact. Meshes that tessellate Mitsuba's analytic ``sphere``
are corrected per pixel to the true sphere (position and normal), as Mitsuba intersects it.
The depth test runs on logarithmic depth, so any near/far ratio keeps ~1e-6 relative precision. Background pixels hold depth
``BACKGROUND_DEPTH_SCALE * far``, coverage 0 and material index -1.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes.model import SceneData, Texture

from .. import frame as frame_mod
from .. import glsl, materials
from ..context import check_debug

HERE = Path(__file__).parent
VERTEX_FORMAT = "3f 3f 2f 3f 3f 3f"
ATTRIBUTES = ("in_position", "in_normal", "in_uv", "in_dpdu", "in_dpdv", "in_face_normal")
TEXTURE_UNITS = {slot: unit for unit, slot in enumerate(materials.TEXTURE_SLOTS)}


def defines() -> dict:
    return {**materials.defines(), **frame_mod.defines()}


def triangle_dpdu(positions: np.ndarray, uvs: np.ndarray, indices: np.ndarray,
                  normals: np.ndarray) -> np.ndarray:
    """Mitsuba's per-triangle dp/du (mesh.h), (T, 3); a degenerate uv map gives a tangent of
    the coordinate system around the face normal, as Mitsuba's ``coordinate_system``."""
    return triangle_frame(positions, uvs, indices, normals)[0]


def triangle_frame(positions: np.ndarray, uvs: np.ndarray, indices: np.ndarray,
                   normals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dp/du, dp/dv, face normal), each (T, 3), as Mitsuba's mesh computes them at a hit; the
    face normal is turned to the side of the triangle's first vertex normal."""
    p0, p1, p2 = (positions[indices[:, i]].astype(np.float64) for i in range(3))
    t0, t1, t2 = (uvs[indices[:, i]].astype(np.float64) for i in range(3))
    dp0, dp1 = p1 - p0, p2 - p0
    duv0, duv1 = t1 - t0, t2 - t0
    det = duv0[:, 0] * duv1[:, 1] - duv0[:, 1] * duv1[:, 0]
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    dpdu = (duv1[:, 1:2] * dp0 - duv0[:, 1:2] * dp1) * inv
    dpdv = (duv0[:, 0:1] * dp1 - duv1[:, 0:1] * dp0) * inv
    if not ok.all():
        n = normals[indices[:, 0]].astype(np.float64)
        s = np.where(n[:, 2:3] >= 0, 1.0, -1.0)
        a = -1.0 / (s + n[:, 2:3])
        b = n[:, 0:1] * n[:, 1:2] * a
        fallback = np.concatenate([1.0 + s * n[:, 0:1] ** 2 * a, s * b, -s * n[:, 0:1]], axis=1)
        fallback_v = np.concatenate([b, s + n[:, 1:2] ** 2 * a, -n[:, 1:2]], axis=1)
        dpdu = np.where(ok[:, None], dpdu, fallback)
        dpdv = np.where(ok[:, None], dpdv, fallback_v)
    ng = np.cross(dp0, dp1)
    ng /= np.maximum(np.linalg.norm(ng, axis=1, keepdims=True), 1e-300)
    side = np.sum(ng * normals[indices[:, 0]], axis=1, keepdims=True) < 0
    return dpdu, dpdv, np.where(side, -ng, ng)


def vertex_data(mesh, material) -> tuple[np.ndarray, np.ndarray]:
    """Interleaved (position, normal, uv, dp/du, dp/dv, face normal) float32 vertices and uint32
    indices.

    Normal- and bump-mapped meshes are un-shared per triangle so each corner carries its
    triangle's frame (Mitsuba's dp/du is per triangle); other meshes keep their shared vertices
    and zeros there.
    """
    if material.normal_map is not None or material.bump_map is not None:
        idx = mesh.indices
        frame = triangle_frame(mesh.positions, mesh.uvs, idx, mesh.normals)
        flat = idx.ravel()
        verts = np.concatenate([mesh.positions[flat], mesh.normals[flat], mesh.uvs[flat],
                                *(np.repeat(f, 3, axis=0) for f in frame)], axis=1)
        return verts.astype(np.float32), np.arange(flat.size, dtype=np.uint32)
    verts = np.concatenate([mesh.positions, mesh.normals, mesh.uvs,
                            np.zeros((mesh.positions.shape[0], 9))], axis=1)
    return verts.astype(np.float32), mesh.indices.astype(np.uint32).ravel()


def sphere_of(mesh) -> tuple[np.ndarray, float, float] | None:
    """(world centre, radius, side) when ``mesh`` tessellates Mitsuba's analytic ``sphere``
    (every vertex at one distance from the centre: not an ellipsoid from a non-uniform scale),
    else None. side is +1 when the normals point outwards."""
    if mesh.source_plugin != "sphere":
        return None
    p = mesh.positions.astype(np.float64)
    centre = 0.5 * (p.min(axis=0) + p.max(axis=0))
    r = np.linalg.norm(p - centre, axis=1)
    if r.max() - r.min() > 1e-5 * max(r.max(), 1e-30):
        return None
    side = float(np.sign(np.sum((p[0] - centre) * mesh.normals[0])) or 1.0)
    return centre, float(r.mean()), side


def upload_texture(ctx, tex: Texture):
    data = np.ascontiguousarray(tex.data, dtype=np.float32)
    h, w, c = data.shape
    if c == 2:  # GL has RG but Mitsuba treats 2 channels as unusual; keep them as they are
        pass
    t = ctx.texture((w, h), c, data.tobytes(), dtype="f4")
    t.filter = (ctx.NEAREST, ctx.NEAREST)  # filtering is done by hand (common/textures.glsl)
    t.repeat_x = t.repeat_y = True
    return t


class GBufferPass:
    """Owns the scene's vertex arrays and textures; ``run`` fills a :class:`Frame`."""

    name = "gbuffer"

    def __init__(self, ctx, scene: SceneData, material_buffer):
        self.ctx, self.scene, self.material_buffer = ctx, scene, material_buffer
        # Unguarded (renderer/loop_limit.py): no loops, and the probe's buffer write would
        # turn off a GPU's early depth test in this depth-tested pass
        self.program = glsl.program(ctx, HERE, vertex="gbuffer.vert", fragment="gbuffer.frag",
                                    defines=defines(), guard=False)
        self.background = glsl.program(ctx, HERE, fragment="background.frag", defines=defines(),
                                       guard=False)
        self.empty_vao = ctx.vertex_array(self.background, [])
        self.dummy = ctx.texture((1, 1), 4, np.zeros(4, np.float32).tobytes(), dtype="f4")
        self.draws = []
        self._textures = {}
        for mesh in scene.meshes:
            material = scene.materials[mesh.material]
            verts, idx = vertex_data(mesh, material)
            vbo = ctx.buffer(verts.tobytes())
            ibo = ctx.buffer(idx.tobytes())
            vao = ctx.vertex_array(self.program, [(vbo, VERTEX_FORMAT, *ATTRIBUTES)],
                                   index_buffer=ibo, index_element_size=4)
            self.draws.append((vao, self._uniforms(mesh, material), self._bind_list(material),
                               sphere_of(mesh)))
        check_debug(ctx, "gbuffer setup")

    def _texture(self, tex: Texture):
        key = id(tex)
        if key not in self._textures:
            self._textures[key] = (tex, upload_texture(self.ctx, tex))
        return self._textures[key][1]

    def _uniforms(self, mesh, material) -> dict:
        p = material.params
        alpha = material.roughness_alpha()
        emission = np.zeros(3)
        if mesh.emitter is not None:
            emission = np.asarray(self.scene.emitters[mesh.emitter].radiance, dtype=np.float64)
        flags = int(materials.pack(material)[2, 3])
        extra = p.get("metallic", p.get("weight", 0.0))
        opacity = 1.0 if material.opacity is None else material.opacity
        diffuse = materials.texture_of(material, "diffuse")
        u = {"u_material": mesh.material, "u_flags": flags,
             "u_diffuse": materials.diffuse_colour(material),
             "u_alpha": 0.0 if isinstance(alpha, Texture) else materials.scalar(alpha),
             "u_extra": 0.0 if isinstance(extra, Texture) else materials.scalar(extra),
             "u_opacity": 0.0 if isinstance(opacity, Texture) else float(opacity),
             "u_bump_scale": float(material.bump_scale),
             "u_emission": tuple(float(x) for x in emission),
             "u_diffuse_gray": int(diffuse is not None and diffuse.channels == 1)}
        for key in materials.TEXTURE_SLOTS:
            tex = materials.texture_of(material, key)
            m = tex.to_uv if tex is not None else np.eye(3)
            u[f"u_{key}_to_uv"] = tuple(np.asarray(m, dtype=np.float64).T.ravel())  # column-major
        return u

    def _bind_list(self, material):
        out = []
        for key in materials.TEXTURE_SLOTS:
            tex = materials.texture_of(material, key)
            out.append((TEXTURE_UNITS[key], self._texture(tex) if tex is not None
                        else self.dummy))
        return out

    def run(self, frame: frame_mod.Frame, camera, fbo) -> None:
        ctx, prog = self.ctx, self.program
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        ctx.depth_func = "<"
        prog["u_view"].write(camera.view_matrix().astype(np.float32).T.tobytes())
        prog["u_proj"].write(camera.projection_matrix().astype(np.float32).T.tobytes())
        prog["u_depth_range"] = (float(camera.near), float(camera.far))
        for key, unit in TEXTURE_UNITS.items():
            prog[f"u_{key}_tex"] = unit
        self.material_buffer.bind_to_storage_buffer(materials.MATERIAL_BINDING)
        view = camera.view_matrix()
        for vao, uniforms, binds, sphere in self.draws:
            for name, value in uniforms.items():
                if name in prog:
                    prog[name] = value
            if sphere is None:
                prog["u_sphere"] = (0.0, 0.0, 0.0, 0.0)
            else:
                c = view[:3, :3] @ sphere[0] + view[:3, 3]
                prog["u_sphere"] = (*(float(x) for x in c), sphere[1])
                prog["u_sphere_side"] = sphere[2]
            for unit, tex in binds:
                tex.use(unit)
            vao.render()
        ctx.depth_func = "<="
        self.background["u_far"] = float(camera.far)
        self.empty_vao.render(vertices=3)
        ctx.depth_func = "<"
        ctx.disable(ctx.DEPTH_TEST)
        check_debug(ctx, "gbuffer pass")
