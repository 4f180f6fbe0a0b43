"""A textured mesh without texcoords reads its texture at Mitsuba's uv there, the hit's
barycentrics (b1, b2) in its triangle. The translator gave every vertex uv (0, 0), one texel for
the whole mesh: a review measured its direct light at relMSE 2.0e-3 against Mitsuba (2.4e-4
untextured), the G-buffer's albedo a flat 0.41 where Mitsuba's varied from 0.03 to 0.78."""
from __future__ import annotations

import numpy as np

from scenes.assets import write_exr
from tests.renderer.top_view import albedo_agreement, textured

# A floor quad as two triangles, no "vt" lines (an exporter's untextured mesh)
QUAD = "v -1.5 0 -1.5\nv 1.5 0 -1.5\nv 1.5 0 1.5\nv -1.5 0 1.5\nf 1 2 3\nf 1 3 4\n"
MESH = f'<shape type="obj"><string name="filename" value="quad.obj"/>{textured("ramp.exr")}</shape>'


def test_a_textured_mesh_without_uvs_reads_mitsubas_barycentric_uv(ctx, tmp_path):
    n = 64
    c = (np.arange(n) + 0.5) / n
    v, u = np.meshgrid(c, c, indexing="ij")
    write_exr(tmp_path / "ramp.exr", np.stack([0.1 + 0.8 * u, 0.1 + 0.8 * v, 0.5 + 0 * u], -1)
              .astype(np.float32))
    (tmp_path / "quad.obj").write_text(QUAD)
    frac, ref = albedo_agreement(tmp_path, MESH, 1e-3)
    assert np.ptp(ref[:, 0]) > 0.5  # the texture does vary across the triangles
    print("albedo within 1e-3:", frac)
    assert frac >= 0.99
