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


@pytest.mark.parametrize("w,h", [(2, 2), (5, 3), (1, 37), (257, 131), (512, 512)])
def test_children_bounds_are_the_nearest_halves_outside_the_exact_bounds(ctx, w, h):
    """What the quads walk reads (renderer/hiz, quads=True): every level-k cell's bounds for
    1 <= k <= top - 1, rounded outwards to halves, and no further than one half step: a min at
    or below the exact min whose next half up is above it, a max at or above the exact max whose
    next half down is below it. Depths beyond the half range (the background's 1e6), tiny ones
    and values exactly on a half are in the field; the pyramid itself is unchanged."""
    rng = np.random.default_rng(w * 31 + h)
    depth = rng.uniform(0.1, 50.0, (h, w)).astype(np.float32)
    depth.flat[rng.integers(0, depth.size, max(1, depth.size // 7))] = 1e6
    depth.flat[rng.integers(0, depth.size, max(1, depth.size // 11))] = 70000.0
    depth.flat[rng.integers(0, depth.size, max(1, depth.size // 13))] = 2.5  # a half exactly
    depth.flat[0] = 3e-5  # a half denormal
    plain = HiZ(ctx, w, h)
    hiz = HiZ(ctx, w, h, quads=True)
    for p in (plain, hiz):
        p.build_from_array(depth, hit_limit=1e5)
    mins = reference(depth)
    maxs = reference(depth, maximum=True, hit_limit=1e5)
    assert hiz.levels - 2 >= 0
    for k in range(hiz.levels):
        np.testing.assert_array_equal(hiz.read_level(k), plain.read_level(k))
        np.testing.assert_array_equal(hiz.read_level(k, 1), plain.read_level(k, 1))
    for k in range(1, hiz.levels - 1):
        q = hiz.read_quads(k)
        lo, hi = q[..., 0].astype(np.float16), q[..., 1].astype(np.float16)
        assert (q[..., 0] <= mins[k]).all() and (q[..., 1] >= maxs[k]).all(), k
        with np.errstate(over="ignore"):
            up = np.nextafter(lo, np.float16(np.inf)).astype(np.float32)
            down = np.nextafter(hi, np.float16(-np.inf)).astype(np.float32)
        assert ((q[..., 0] == mins[k]) | (up > mins[k])).all(), k
        assert ((q[..., 1] == maxs[k]) | (down < maxs[k])).all(), k
    for k in (0, hiz.levels - 1):
        with pytest.raises(ValueError, match="levels 1.."):
            hiz.read_quads(k)
    with pytest.raises(ValueError, match="quads=True"):
        plain.read_quads(1)
    plain.release()
    hiz.release()


def test_children_outside_an_odd_level_are_never_entered(ctx):
    """A parent on an odd level's last row or column has children past the level's edge: their
    bounds are QUAD_EMPTY (min +inf, max 0), which no ray's depth span meets."""
    from renderer.hiz import QUAD_EMPTY

    w, h = 11, 7  # level 1 is 6x4, level 2 3x2: odd columns at level 1's and 2's edges
    hiz = HiZ(ctx, w, h, quads=True)
    hiz.build_from_array(np.full((h, w), 4.0, np.float32))
    words = np.frombuffer(hiz.quads.read(level=0), np.uint32).reshape(-1, 2, 4)
    # mip 0 holds level 1's cells: parents are level 2's 3 x 2 cells; parent (2, j) has children
    # (4, .) and (5, .) inside level 1 (6 wide); parent (i, 1)'s children at y = 2, 3 exist too.
    assert hiz.sizes[1] == (6, 4) and hiz.sizes[2] == (3, 2)
    assert (words[:2, :3] != QUAD_EMPTY).all()
    w2, h2 = 13, 5  # level 1 is 7x3: parent column 3 has one child column, parent row 1 one row
    # (components a + 2b: a the child column, b the child row)
    hiz2 = HiZ(ctx, w2, h2, quads=True)
    hiz2.build_from_array(np.full((h2, w2), 4.0, np.float32))
    t = np.frombuffer(hiz2.quads.read(level=0), np.uint32).reshape(-1, 4, 4)
    assert (t[0, 3, [1, 3]] == QUAD_EMPTY).all() and (t[0, 3, [0, 2]] != QUAD_EMPTY).all()
    assert (t[1, :, 2:] == QUAD_EMPTY).all() and (t[1, :, 0] != QUAD_EMPTY).all()
    assert (t[1, :3, 1] != QUAD_EMPTY).all() and t[1, 3, 1] == QUAD_EMPTY
    assert (t[0, :3] == np.uint32(0x44004400)).all()  # 4.0 as both halves: min and max
    for p in (hiz, hiz2):
        p.release()
