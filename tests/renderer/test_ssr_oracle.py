"""Hand-worked rays through the SSR oracle (tests/renderer/ssr_oracle.py).

Every case uses an 8x8 image and a 90-degree square camera (P00 = P11 = 1), so a view-space
point (x, y, -z) lands on pixel position ((x / z + 1) * 4, (y / z + 1) * 4), and a vertical
pixel line X is the plane x = (X / 4 - 1) * z. The crossings written in the comments are solved
by hand from those two facts; the asserted pixels follow from them.
"""
import numpy as np
import pytest

from ssr_oracle import explain, trace, view_rays, visits

N = 8
PROJ = [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -1.02, -0.202], [0, 0, -1.0, 0]]
NEAR = 0.1


def point(px, py, z):
    """View-space point at pixel position (px, py) and linear depth z."""
    return np.array([(px / 4 - 1) * z, (py / 4 - 1) * z, -z])


def run(depth, origin, direction, *, max_distance=1.0, thickness=0.5, near=NEAR, **kw):
    out = trace(depth, [origin], [direction], proj=PROJ, near=near, max_distance=max_distance,
                thickness=thickness, **kw)
    return tuple(out["cell"][0]) if out["hit"][0] else None


def cells(origin, direction, *, max_distance=1.0, near=NEAR):
    rays = view_rays([origin], [direction], proj=PROJ, near=near, max_distance=max_distance,
                     size=(N, N))
    return [(c, round(rays.depth(np.array([a]))[0], 4), round(rays.depth(np.array([b]))[0], 4))
            for c, a, b in visits(rays, 0)]


# A level ray at depth 5 along row 4, from pixel position (1.5, 4.5) toward +x: it crosses the
# line X at s = 5 (X / 4 - 1) + 3.125 and keeps depth 5.
LEVEL_O, LEVEL_D = point(1.5, 4.5, 5.0), np.array([1.0, 0.0, 0.0])

# A receding ray along row 4 from (1.5, 4.5) at depth 4 to (6.5, 4.5) at depth 8: p(s) =
# (-2.5 + 7.5 s, 0.5 + 0.5 s, -(4 + 4 s)). Line X: s = (4n + 2.5) / (7.5 - 4n), n = X/4 - 1.
RECEDE_O = point(1.5, 4.5, 4.0)
RECEDE_D = point(6.5, 4.5, 8.0) - RECEDE_O
RECEDE_SPANS = [((2, 4), 4.2105, 4.7059), ((3, 4), 4.7059, 5.3333), ((4, 4), 5.3333, 6.1538),
                ((5, 4), 6.1538, 7.2727), ((6, 4), 7.2727, 8.0)]

# Toward the camera: from (4.5, 4.5) at depth 5 along d = (-0.3, -0.2, 1), near = 1, so the ray
# is cut at s = 4 (depth 1), at pixel position (1.7, 3.3). Unclipped it would reach the eye's
# plane at s = 5 and project from behind it onto the other side. Crossings (s, depth): X=4
# (2.083, 2.917), Y=4 (3.125, 1.875), X=3 (3.409, 1.591), X=2 (3.906, 1.094).
NEAR_O, NEAR_D = point(4.5, 4.5, 5.0), np.array([-0.3, -0.2, 1.0])
NEAR_SPANS = [((3, 4), 2.9167, 1.875), ((3, 3), 1.875, 1.5909), ((2, 3), 1.5909, 1.0938),
              ((1, 3), 1.0938, 1.0)]

# Through pixel corners: level, from (0.5, 0.5) to (7.5, 7.5) at depth 5, every crossing a
# corner. The pixel across the horizontal line comes first, for a zero-length span.
DIAG_O = point(0.5, 0.5, 5.0)
DIAG_D = point(7.5, 7.5, 5.0) - DIAG_O
DIAG_CELLS = [(0, 1), (1, 1), (1, 2), (2, 2), (2, 3), (3, 3), (3, 4), (4, 4), (4, 5), (5, 5),
              (5, 6), (6, 6), (6, 7), (7, 7)]


def buffer(value=10.0, cols=(), pixels=()):
    """8x8 depth at ``value``; ``cols``: (column or slice, depth) pairs, ``pixels``: ((x, y),
    depth) pairs."""
    d = np.full((N, N), value)
    for x, v in cols:
        d[:, x] = v
    for (x, y), v in pixels:
        d[y, x] = v
    return d


WALL = {z: buffer(cols=[(5, z)]) for z in (4.9, 5.6, 4.4)}
STEP = buffer(cols=[(slice(4, None), 6.5)])
THIN = buffer(cols=[(6, 7.5)], pixels=[((3, 4), 4.0)])
GRAZING = buffer(pixels=[((2, 4), 4.75), ((3, 4), 5.4), ((4, 4), 6.2), ((5, 4), 7.25),
                         ((6, 4), 8.5)])
FAR = dict(max_distance=10)
NEAR1 = dict(max_distance=10, near=1.0)
INF = dict(thickness=np.inf)

# (id, depth, origin, direction, options, the hand-worked hit pixel or None). Also traced by
# both GLSL tracers in test_ssr_equivalence.py, which must give the same pixels.
HAND_CASES = [
    # 5 in [4.9, 5.4]
    ("wall", WALL[4.9], LEVEL_O, LEVEL_D, FAR, (5, 4)),
    ("in front of a wall", WALL[5.6], LEVEL_O, LEVEL_D, FAR, None),
    # 5 is behind the shell [4.4, 4.9]: the ray passes behind the wall, which an infinitely
    # thick wall stops
    ("behind a wall", WALL[4.4], LEVEL_O, LEVEL_D, FAR, None),
    ("behind a thick wall", WALL[4.4], LEVEL_O, LEVEL_D, {**FAR, **INF}, (5, 4)),
    # line X = 5 at s = 4.375: a ray of length 4.0 ends inside pixel 4; one of exactly 4.375
    # ends where pixel 5 begins and never visits it (the end is half-open)
    ("ends short", WALL[4.9], LEVEL_O, LEVEL_D, dict(max_distance=4.0), None),
    ("ends on the line", WALL[4.9], LEVEL_O, LEVEL_D, dict(max_distance=4.375), None),
    ("ends past the line", WALL[4.9], LEVEL_O, LEVEL_D, dict(max_distance=4.376), (5, 4)),
    # the origin's own pixel (1, 4) would be a hit
    ("origin pixel skipped", buffer(4.9), LEVEL_O, LEVEL_D, FAR, (2, 4)),
    # toward -x: pixel (0, 4) is in front of the ray, then the screen ends; a tracer that
    # clamped or wrapped its fetches would hit column 0 or 7 at 4.9
    ("leaves the screen", buffer(4.9, cols=[(slice(0, 2), 10.0)]), LEVEL_O, -LEVEL_D, FAR, None),
    # pixel 4's span [5.33, 6.15] is in front of 6.5, pixel 5's [6.15, 7.27] is not
    ("step", STEP, RECEDE_O, RECEDE_D, {}, (5, 4)),
    ("step beyond max_hit", STEP, RECEDE_O, RECEDE_D, dict(max_hit=6.4), None),
    # shell [4.0, 4.5] at (3, 4), where the ray is at [4.71, 5.33]; column 6 at 7.5 meets the
    # span [7.27, 8]
    ("behind a thin object", THIN, RECEDE_O, RECEDE_D, {}, (6, 4)),
    ("thin object, infinitely thick", THIN, RECEDE_O, RECEDE_D, INF, (3, 4)),
    # a surface 0.02 to 0.05 behind each span's far end until pixel 5, whose span reaches 7.27
    ("grazing", GRAZING, RECEDE_O, RECEDE_D, dict(thickness=0.05), (5, 4)),
    # shell [1.05, 1.55] meets the last span before the near plane, [1.0, 1.094]
    ("toward the camera", buffer(pixels=[((1, 3), 1.05)]), NEAR_O, NEAR_D, NEAR1, (1, 3)),
    # column 0 is past the near plane, never reached, whatever the thickness
    ("cut at the near plane", buffer(cols=[(0, 0.5)]), NEAR_O, NEAR_D, {**NEAR1, **INF}, None),
    ("origin behind the near plane", buffer(0.6), point(4.5, 4.5, 0.5), LEVEL_D,
     {**NEAR1, **INF}, None),
    # (2, 1) and (1, 2) meet at the corner (2, 2): the one across the horizontal line is
    # visited; the one below the path's corner never is
    ("diagonal wall at a corner", buffer(pixels=[((2, 1), 4.9), ((1, 2), 4.9)]), DIAG_O, DIAG_D,
     {}, (1, 2)),
    ("below a corner", buffer(pixels=[((2, 1), 4.9)]), DIAG_O, DIAG_D, {}, None),
    # the same rule when leaving the origin's pixel through the corner (1, 1)
    ("first corner", buffer(pixels=[((0, 1), 4.9), ((1, 0), 4.9)]), DIAG_O, DIAG_D, {}, (0, 1)),
    # straight at the eye: the projected point never moves, so only the origin's pixel is met
    ("at the eye", buffer(1.0), point(4.5, 4.5, 5.0), -point(4.5, 4.5, 5.0),
     dict(max_distance=0.9, thickness=np.inf), None),
]


@pytest.mark.parametrize("name,depth,origin,direction,options,expected", HAND_CASES,
                         ids=[c[0] for c in HAND_CASES])
def test_hand_worked_hit(name, depth, origin, direction, options, expected):
    assert run(depth, origin, direction, **options) == expected


@pytest.mark.parametrize("origin,direction,options,expected", [
    (RECEDE_O, RECEDE_D, {}, RECEDE_SPANS),
    (NEAR_O, NEAR_D, dict(max_distance=10, near=1.0), NEAR_SPANS),
    (point(4.5, 4.5, 0.5), NEAR_D, dict(max_distance=10, near=1.0), []),
], ids=["receding", "toward the camera", "origin behind the near plane"])
def test_visited_pixels_and_depth_spans_are_the_hand_solved_crossings(origin, direction,
                                                                      options, expected):
    assert cells(origin, direction, **options) == expected


def test_corner_crossings_visit_the_pixel_across_the_horizontal_line_first():
    assert [c for c, _, _ in cells(DIAG_O, DIAG_D)] == DIAG_CELLS


def test_projection_is_checked():
    with pytest.raises(ValueError, match="perspective"):
        view_rays([LEVEL_O], [LEVEL_D], proj=np.eye(4), near=NEAR, max_distance=1, size=(N, N))


def _explain(depth, origin, direction, glsl_cell, *, max_distance=1.0, thickness=0.5,
             near=NEAR, max_hit=np.inf):
    rays = view_rays([origin], [direction], proj=PROJ, near=near, max_distance=max_distance,
                     size=(N, N))
    return explain(rays, 0, depth, glsl_cell, thickness=thickness, max_hit=max_hit, near=near)


@pytest.mark.parametrize("depth,glsl_cell,kind", [
    # the pixel below a corner the path meets exactly: which side is a float32 rounding
    (buffer(pixels=[((2, 1), 4.9)]), (2, 1), "pixel boundary"),
    # nowhere near the path
    (buffer(pixels=[((5, 0), 4.9)]), (5, 0), "unexplained"),
    # the oracle hits (1, 2) at the corner, for a zero-length span: rounding may go past it
    (buffer(pixels=[((1, 2), 4.9)]), None, "pixel boundary"),
])
def test_explain_pixel_boundaries(depth, glsl_cell, kind):
    assert _explain(depth, DIAG_O, DIAG_D, glsl_cell) == kind


@pytest.mark.parametrize("wall,glsl_cell,kind", [
    (5.000001, (5, 4), "shell edge"),   # ray depth 5 is 2e-7 (relative) in front of the wall
    (5.01, (5, 4), "unexplained"),      # 0.01 in front: no rounding reaches that
    (4.4999999, (5, 4), "shell edge"),  # 2e-8 behind the shell's back end, 4.9999999
    (4.5000001, None, "shell edge"),    # 2e-8 inside it: missed in float32
    (4.6, None, "unexplained"),         # well inside the shell: a miss is a bug
    (4.9, (6, 4), "unexplained"),       # the GLSL went past a clear hit
])
def test_explain_shell_edges(wall, glsl_cell, kind):
    assert _explain(buffer(cols=[(5, wall)]), LEVEL_O, LEVEL_D, glsl_cell, max_distance=10) == kind


@pytest.mark.parametrize("x0,glsl_cell,kind", [
    # 1e-5 px before the line x = 2: in float32 the origin may be in pixel 2, never tested
    (2 - 1e-5, None, "pixel boundary"),
    (1.99, None, "unexplained"),
    # 1e-5 px past it: in float32 the origin may be in pixel 1, so pixel 2 is tested
    (2 + 1e-5, (2, 4), "pixel boundary"),
    (2.01, (2, 4), "unexplained"),
])
def test_explain_origin_on_a_pixel_line(x0, glsl_cell, kind):
    depth = buffer(cols=[(2, 4.9)])
    assert _explain(depth, point(x0, 4.5, 5.0), LEVEL_D, glsl_cell, max_distance=10) == kind


def test_explain_near_margin():
    # shell [0.9995, 1.0005] meets the last span [1.0, 1.094] only before depth 1.001, where
    # setup.glsl already stopped the ray
    depth = buffer(pixels=[((1, 3), 0.9995)])
    assert run(depth, NEAR_O, NEAR_D, max_distance=10, near=1.0, thickness=0.001) == (1, 3)
    assert _explain(depth, NEAR_O, NEAR_D, None, max_distance=10, near=1.0,
                    thickness=0.001) == "near margin"
