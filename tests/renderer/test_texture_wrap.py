"""Repeat wrap at negative texel indices on textures whose sides are not powers of two.

The lookups wrapped with ``((i % n) + n) % n``; GLSL leaves ``%`` undefined for a negative
operand and llvmpipe takes it unsigned (-1 % 7 = 3), which power-of-two sizes hide. A review
measured the direct light of a floor with a 7x3 texture and a to_uv scale of -2 at relMSE 0.39
against Mitsuba (albedo mirrored), and an envmap 37 texels wide at a -9 % bias.
``common/textures.glsl``'s ``wrap_index`` is now every lookup's (textures, the G-buffer's
nearest and bump lookups, the environment map's columns)."""
from __future__ import annotations

import numpy as np

from renderer import glsl
from scenes.assets import write_exr
from tests.renderer.top_view import albedo_agreement, textured

WRAP_SHADER = """#include "common/textures.glsl"
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Out { int o_wrapped[]; };
uniform int u_lo;
uniform int u_n;
void main() {
    int k = int(gl_GlobalInvocationID.x);
    o_wrapped[k] = wrap_index(u_lo + k, u_n);
}
"""


def test_wrap_index_is_the_floored_modulo_for_negative_indices(ctx, tmp_path):
    (tmp_path / "wrap.comp").write_text(WRAP_SHADER)
    shader = ctx.compute_shader(glsl.source(tmp_path / "wrap.comp"))
    lo, count = -300, 640
    out = ctx.buffer(reserve=4 * count)
    out.bind_to_storage_buffer(0)
    for n in (1, 3, 7, 19, 37, 64, 100):
        shader["u_lo"], shader["u_n"] = lo, n
        shader.run(count // 64)
        got = np.frombuffer(out.read(), np.int32)
        want = (np.arange(count) + lo) % n  # numpy's %, floored as Python's
        assert np.array_equal(got, want), (n, got[:8], want[:8])
    out.release()


FLOOR = ('<shape type="rectangle"><transform name="to_world"><scale x="1.4" y="1.4"/>'
         '<rotate x="1" angle="-90"/></transform>'
         + textured("odd.exr", '<transform name="to_uv"><scale x="-2" y="1.5"/>'
                               '<translate x="-0.3" y="0.2"/></transform>') + "</shape>")


def test_a_7x3_texture_under_a_negative_uv_transform_is_mitsubas(ctx, tmp_path):
    """The G-buffer's albedo against Mitsuba's aov albedo at the pixel centres, 99 % of the
    covered pixels off silhouettes within 1e-3 (tests/renderer/test_real_materials.py's bound);
    a texel's neighbours differ by 0.1 or more, so a wrong wrap is far outside it."""
    rng = np.random.default_rng(3)
    write_exr(tmp_path / "odd.exr", rng.uniform(0.1, 0.9, (3, 7, 3)).astype(np.float32))
    frac, _ = albedo_agreement(tmp_path, FLOOR, 1e-3)
    print("7x3 texture albedo within 1e-3:", frac)
    assert frac >= 0.99
