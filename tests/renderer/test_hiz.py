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
    bounds are QUAD_EMPTY (min +inf, max 0), which no ray's depth span meets; the children
    inside hold the depth (4.0 as both halves)."""
    from renderer.hiz import QUAD_EMPTY

    inside = np.uint32(0x44004400)  # 4.0 as the min half and as the max half
    w, h = 13, 5  # level 1 is 7x3 (odd both ways), level 2 4x2: mip 0 holds level 1's cells
    hiz = HiZ(ctx, w, h, quads=True)
    hiz.build_from_array(np.full((h, w), 4.0, np.float32))
    assert hiz.sizes[1] == (7, 3) and hiz.sizes[2] == (4, 2)
    pw, ph = hiz.padded[0] // 4, hiz.padded[1] // 4
    t = np.frombuffer(hiz.quads.read(level=0), np.uint32).reshape(ph, pw, 4)[:2, :4]
    # component a + 2b: a the child column, b the child row. Parent column 3 has one child
    # column (6; 7 is past the edge), parent row 1 one child row (2; 3 is past it).
    a_in = np.array([True, True, True, False])[None, :, None]
    b_in = np.array([True, False])[:, None, None]
    exists = np.concatenate([np.ones((2, 4, 1), bool), a_in.repeat(2, 0),
                             b_in.repeat(4, 1), a_in & b_in], axis=2)
    np.testing.assert_array_equal(t == inside, exists)
    np.testing.assert_array_equal(t == QUAD_EMPTY, ~exists)
    hiz.release()


def test_a_positive_max_below_the_smallest_normal_half_is_stored_as_that_normal(ctx):
    """A half denormal max could be flushed to 0 by a device (and its float word too): a cell
    whose hittable pixels are all nearer than 2^-14 keeps the smallest normal half as its max,
    above the exact max; its min is the nearest half below."""
    from renderer.hiz import HALF_MIN_NORMAL

    depth = np.full((8, 8), 5.0, np.float32)
    depth[:2, :2] = 3e-5  # level 1's cell (0, 0): its bounds live in mip 0 (parent (0, 0))
    hiz = HiZ(ctx, 8, 8, quads=True)
    hiz.build_from_array(depth)
    q = hiz.read_quads(1)
    assert q[0, 0, 1] == np.float32(HALF_MIN_NORMAL) > 3e-5
    assert 0 < q[0, 0, 0] <= np.float32(3e-5)
    assert q[0, 1, 0] == q[0, 1, 1] == 5.0
    hiz.release()
