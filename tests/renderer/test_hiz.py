"""The min-Z pyramid: exact minimum of every texel's footprint at every size, odd included."""
import numpy as np
import pytest

from renderer.hiz import HiZ, level_sizes, reference


@pytest.mark.parametrize("w,h", [(1, 1), (1, 7), (7, 1), (257, 131), (640, 480), (1024, 1024)])
def test_every_level_is_the_exact_footprint_minimum(ctx, w, h):
    rng = np.random.default_rng(w * 7919 + h)
    depth = rng.uniform(0.1, 50.0, (h, w)).astype(np.float32)
    hiz = HiZ(ctx, w, h)
    hiz.build_from_array(depth, hit_limit=40.0)
    ref = reference(depth)
    ref_max = reference(depth, maximum=True, hit_limit=40.0)
    assert hiz.levels == len(ref)
    assert hiz.sizes[-1] == (1, 1)
    for k in range(hiz.levels):
        got = hiz.read_level(k)
        assert got.shape == ref[k].shape
        np.testing.assert_array_equal(got, ref[k], err_msg=f"level {k} of {w}x{h}")
        np.testing.assert_array_equal(hiz.read_level(k, channel=1), ref_max[k],
                                      err_msg=f"max, level {k} of {w}x{h}")
    assert hiz.read_level(hiz.levels - 1)[0, 0] == depth.min()
    hiz.release()


def test_odd_edges_keep_their_last_row_and_column(ctx):
    # The classic bug: a plain 2x2 reduction of an odd level drops its last row/column. Put the
    # only small value there, at every level's edge.
    w, h = 257, 131
    depth = np.full((h, w), 10.0, np.float32)
    depth[h - 1, w - 1] = 1.0
    hiz = HiZ(ctx, w, h)
    hiz.build_from_array(depth)
    for k, (wk, hk) in enumerate(hiz.sizes):
        level = hiz.read_level(k)
        assert level[hk - 1, wk - 1] == 1.0, k
        assert (level == 1.0).sum() == 1, k
    hiz.release()


def test_level_sizes_are_ceil_halvings():
    assert level_sizes(1, 1) == [(1, 1)]
    assert level_sizes(1, 7) == [(1, 7), (1, 4), (1, 2), (1, 1)]
    sizes = level_sizes(257, 131)
    for k, (wk, hk) in enumerate(sizes):
        assert wk == -(-257 // 2 ** k) and hk == -(-131 // 2 ** k)


def test_reference_footprint_definition():
    d = np.arange(15, dtype=np.float32).reshape(3, 5)[::-1].copy()
    ref = reference(d)
    # level 1, texel (i=2, j=1) covers pixels x in [4, 6) clipped to 4, y in [2, 4) clipped to 2
    assert ref[1][1, 2] == d[2, 4]
    assert ref[-1].shape == (1, 1) and ref[-1][0, 0] == d.min()


def test_build_from_position_texture_uses_linear_depth(ctx):
    w, h = 33, 17
    rng = np.random.default_rng(3)
    pos = rng.uniform(-1, 1, (h, w, 4)).astype(np.float32)
    pos[..., 3] = rng.uniform(0.5, 9.0, (h, w))
    tex = ctx.texture((w, h), 4, pos.tobytes(), dtype="f4")
    hiz = HiZ(ctx, w, h)
    hiz.build_from_position(tex, hit_limit=6.0)
    ref = reference(pos[..., 3])
    ref_max = reference(pos[..., 3], maximum=True, hit_limit=6.0)
    for k in range(hiz.levels):
        np.testing.assert_array_equal(hiz.read_level(k), ref[k])
        np.testing.assert_array_equal(hiz.read_level(k, channel=1), ref_max[k])
    hiz.release()
    tex.release()


def test_bad_depth_is_refused(ctx):
    hiz = HiZ(ctx, 4, 4)
    with pytest.raises(ValueError, match="finite"):
        hiz.build_from_array(np.full((4, 4), np.inf, np.float32))
    with pytest.raises(ValueError, match="4x4"):
        hiz.build_from_array(np.ones((3, 4), np.float32))
    hiz.release()
