"""A textured mesh without texcoords reads its texture at Mitsuba's uv there, the hit's
barycentrics (b1, b2) in its triangle. The translator gave every vertex uv (0, 0), one texel for
the whole mesh: a review measured its direct light at relMSE 2.0e-3 against Mitsuba (2.4e-4
untextured), the G-buffer's albedo a flat 0.41 where Mitsuba's varied from 0.03 to 0.78."""
from __future__ import annotations

import numpy as np

import scenes
from scenes.assets import write_exr
from tests.renderer.test_real_materials import _gbuffer, _keep, _mitsuba_albedo

# A floor quad as two triangles, no "vt" lines (an exporter's untextured mesh)
QUAD = "v -1.5 0 -1.5\nv 1.5 0 -1.5\nv 1.5 0 1.5\nv -1.5 0 1.5\nf 1 2 3\nf 1 3 4\n"
SCENE = """<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 3.2, 0.8" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="obj"><string name="filename" value="quad.obj"/>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="ramp.exr"/><boolean name="raw" value="true"/>
        </texture></bsdf>
    </shape>
    <emitter type="point"><point name="position" x="0" y="3" z="0"/></emitter>
</scene>"""


def test_a_textured_mesh_without_uvs_reads_mitsubas_barycentric_uv(ctx, tmp_path):
    n = 64
    c = (np.arange(n) + 0.5) / n
    v, u = np.meshgrid(c, c, indexing="ij")
    write_exr(tmp_path / "ramp.exr", np.stack([0.1 + 0.8 * u, 0.1 + 0.8 * v, 0.5 + 0 * u], -1)
              .astype(np.float32))
    (tmp_path / "quad.obj").write_text(QUAD)
    (tmp_path / "floor.xml").write_text(SCENE)
    L = scenes.load(tmp_path / "floor.xml")
    g = _gbuffer(L)
    keep = _keep(L, g)
    assert keep.sum() > 1000
    ref = _mitsuba_albedo(L)
    assert np.ptp(ref[keep][:, 0]) > 0.5  # the texture does vary across the triangles
    err = np.abs(g["albedo"][..., :3] - ref).max(axis=-1)
    frac = float((err[keep] <= 1e-3).mean())
    print("albedo within 1e-3:", frac)
    assert frac >= 0.99
