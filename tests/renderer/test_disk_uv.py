"""A textured disk's uv is Mitsuba's, uv = (r, phi / 2 pi), at every pixel off its silhouette.

The disk was a fan around one shared centre vertex with uv (0, 0), so v was interpolated as
r phi / 2 pi: a texture that varies with the angle came out wrong (a review measured relMSE 0.05
of the direct light against Mitsuba, 0.003 after, left by two silhouette pixels the 128-gon
misses). Here the G-buffer's albedo of a disk whose texture is 0.5 + 0.4 sin and cos of 2 pi v
(red, green: periodic, so the wrap has no jump) and u (blue), against Mitsuba's ``aov`` albedo
at the pixel centres: 99 % of the covered pixels off the silhouette within TOLERANCE. The
texture's slope in v is 2.5 at most, so 5e-3 is a v off by 2e-3, half of the most the centre's
triangles are off by (half a segment, 1/256). Measured 100 %; the old fan 0.6 %."""
from __future__ import annotations

import numpy as np

from scenes.assets import write_exr
from tests.renderer.top_view import albedo_agreement, textured

TOLERANCE = 5e-3
DISK = ('<shape type="disk"><transform name="to_world"><rotate x="1" angle="-90"/></transform>'
        f'{textured("uv.exr")}</shape>')


def test_a_textured_disk_reads_mitsubas_uv(ctx, tmp_path):
    # periodic in v (the lookup wraps there without a jump) and linear in u
    n = 64
    c = (np.arange(n) + 0.5) / n
    v, u = np.meshgrid(c, c, indexing="ij")
    uv = np.stack([0.5 + 0.4 * np.sin(2 * np.pi * v), 0.5 + 0.4 * np.cos(2 * np.pi * v), u], -1)
    write_exr(tmp_path / "uv.exr", uv.astype(np.float32))
    frac, _ = albedo_agreement(tmp_path, DISK, TOLERANCE)
    print(f"disk albedo within {TOLERANCE}:", frac)
    assert frac >= 0.99
