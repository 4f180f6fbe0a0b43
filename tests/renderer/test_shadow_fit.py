"""Cascade tiles fitted to the frame's visible points (sample-distribution shadow maps).

The direct pass sends each covered pixel to the first cascade whose slice ends at or beyond
its depth and looks it up there, with normal offset and PCF around it. A tight tile holds
exactly those pixels plus the lookups' margin: every pixel's lookup must land inside its own
tile, at least ``margin`` texels from the edge (a lookup outside reads as lit). Checked in
float64 against the tables the direct pass receives, on the scenes whose cascades fit their
frames: a directional light at several depth ranges and environment regions.
"""
import numpy as np
import pytest

import scenes
from renderer import lights
from renderer.pipeline import Renderer
from renderer.shadows import MAX_CASCADES, cascade_count


def _shadow_pass(renderer):
    (p,) = [p for key, p in renderer._passes.items() if key[0] == "shadows"]
    return p


@pytest.mark.parametrize("name,res", [("hard-depth-range", None), ("grazing", None),
                                      ("far-wall", None), ("env-sky", (64, 64)),
                                      ("env-interior", None)])
def test_every_pixel_looks_up_inside_its_own_tile(ctx, name, res):
    L = scenes.load(name, resolution=res)
    r = Renderer(L.data)
    r.render("direct")
    shadows = _shadow_pass(r)
    frame = r.frame()
    pos = frame.read("position").astype(np.float64)
    cov = frame.read("normal")[..., 3] > 0.5
    p, depth = pos[cov][:, :3], pos[cov][:, 3]
    table = shadows.tile_table(r.camera).astype(np.float64)
    checked, cascaded = 0, 0
    for i, rec in enumerate(shadows.records):
        if rec.kind not in (lights.DIRECTIONAL, lights.ENV_SAMPLE):
            continue
        cascaded += 1
        first, count = shadows.first_tile[i], shadows.tile_count[i]
        fars = table[first:first + count, 9, 2]
        k = np.minimum(np.searchsorted(fars, depth, side="left"), count - 1)  # depth <= far
        for j in range(count):
            sel = k == j
            if not sel.any():
                continue
            to_light = table[first + j, 0:4].T
            proj = table[first + j, 4:8].T
            size = table[first + j, 9, 3]
            lp = p[sel] @ to_light[:3, :3].T + to_light[:3, 3]
            clip = np.c_[lp, np.ones(len(lp))] @ proj.T
            uv = clip[:, :2] / clip[:, 3:4] * 0.5 + 0.5
            inset = (shadows.margin - 0.5) / size  # the margin, less float slack
            assert uv.min() >= inset and uv.max() <= 1 - inset, (name, i, j, uv.min(), uv.max())
            checked += int(sel.sum())
    assert cascaded and checked == cascaded * cov.sum()  # every pixel, every light


def test_cascade_count_follows_the_visible_depths():
    # 1024-texel tiles on a 64-pixel film: a slice may span 16x in depth
    assert cascade_count(1.9, 3.4, 3, 1024, 64) == 3  # ao-corner's range: the setting
    assert cascade_count(0.018, 5030.0, 3, 1024, 64) == 5  # hard-depth-range
    assert cascade_count(1e-4, 1e4, 3, 1024, 64) == 7
    assert cascade_count(1e-6, 1e4, 3, 1024, 64) == MAX_CASCADES  # capped
    assert cascade_count(1.0, 1e3, 3, 256, 1024) == MAX_CASCADES  # tiles coarser than pixels


def test_hard_depth_range_gets_the_cascades_it_needs(ctx):
    r = Renderer(scenes.load("hard-depth-range").data)
    r.render("direct")
    shadows = _shadow_pass(r)
    (i,) = [i for i, rec in enumerate(shadows.records) if rec.kind == lights.DIRECTIONAL]
    assert shadows.tile_count[i] == 5
    # a second render of the same frame keeps the layout (and the atlas)
    version = shadows.version
    r.render("direct")
    assert shadows.version == version


def test_the_first_draw_probe_leaves_the_atlas_as_a_plain_draw_makes_it(ctx):
    """ShadowPass.prepare draws each program into one texel of the cleared atlas (llvmpipe's
    first-draw costs, outside the timing); the full draw after it clears again, so the atlas
    is bit for bit the one a pass that never probed draws. A probed atlas is reused after that
    one draw; an unprobed one only after its second (its first may have paid those costs)."""
    from renderer.shadows import ShadowPass

    L = scenes.load("env-sky", resolution=(48, 48))
    r = Renderer(L.data)
    r.render("direct")
    shadows, frame = _shadow_pass(r), r.frame()
    probed = ShadowPass(r.ctx, L.data, r.camera, shadows.settings, shadows.records)
    plain = ShadowPass(r.ctx, L.data, r.camera, shadows.settings, shadows.records)
    with r.ctx.query(primitives=True) as drawn:
        probed.prepare(frame)
    # one draw of the whole mesh per program (env-sky's regions are all orthographic tiles)
    assert {t.ortho for t in probed.tiles} == {True}
    assert drawn.primitives == probed.index_count // 3
    assert probed.run(frame, reuse=True) and not probed.run(frame, reuse=True)
    assert plain.run(frame, reuse=True) and plain.run(frame, reuse=True)
    assert not plain.run(frame, reuse=True)
    assert probed.draws == 1 and plain.draws == 2
    a, b = (np.frombuffer(p.atlas.read(), np.float32) for p in (probed, plain))
    assert probed.atlas.size == plain.atlas.size and np.array_equal(a, b)
    assert np.isfinite(a).all() and (a < 3.0e38).any()  # something was drawn
    # A probe of an atlas drawn before (a new atlas after a relayout, or a caller's late
    # prepare) clears it: the next run draws it again, never reuses what the probe left.
    plain.prepare(frame)
    assert plain.run(frame, reuse=True) and plain.draws == 3
    assert np.array_equal(np.frombuffer(plain.atlas.read(), np.float32), b)
