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

import scenes
from scenes.assets import write_exr
from tests.renderer.test_real_materials import _gbuffer, _keep, _mitsuba_albedo

TOLERANCE = 5e-3

SCENE = """<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 3.2, 0.8" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="disk">
        <transform name="to_world"><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="uv.exr"/><boolean name="raw" value="true"/>
        </texture></bsdf>
    </shape>
    <emitter type="point"><point name="position" x="0" y="3" z="0"/></emitter>
</scene>"""


def test_a_textured_disk_reads_mitsubas_uv(ctx, tmp_path):
    # periodic in v (the lookup wraps there without a jump) and linear in u
    n = 64
    c = (np.arange(n) + 0.5) / n
    v, u = np.meshgrid(c, c, indexing="ij")
    uv = np.stack([0.5 + 0.4 * np.sin(2 * np.pi * v), 0.5 + 0.4 * np.cos(2 * np.pi * v), u], -1)
    write_exr(tmp_path / "uv.exr", uv.astype(np.float32))
    (tmp_path / "disk.xml").write_text(SCENE)
    L = scenes.load(tmp_path / "disk.xml")
    g = _gbuffer(L)
    keep = _keep(L, g)
    assert keep.sum() > 1000
    err = np.abs(g["albedo"][..., :3] - _mitsuba_albedo(L)).max(axis=-1)
    frac = float((err[keep] <= TOLERANCE).mean())
    print(f"disk albedo within {TOLERANCE}:", frac)
    assert frac >= 0.99
