"""An independent screen-space ray tracer in numpy (float64): the oracle for the SSR tracers.

It shares no code with ``renderer/ssr`` (GLSL or Python): its own projection, near-plane clip,
pixel walk, depth and thickness test, written from the definition of a hit that
``renderer/ssr/trace.glsl`` and ``setup.glsl`` document and intend:

Camera. GL view space, the eye at the origin looking down -z. A point p projects to clip
coordinates c = P (p, 1), to the pixel position ``((c.x / c.w + 1) W / 2, (c.y / c.w + 1) H / 2)``
measured from the image's bottom-left corner, and has linear depth ``-p.z``, the quantity the
depth buffer holds. Pixel (i, j) is the half-open square [i, i+1) x [j, j+1); the image is the
pixels 0 <= i < W, 0 <= j < H. ``depth[j, i]`` is pixel (i, j) (row 0 at the bottom, as GL).

Ray. p(s) = o + s d for s in [0, s_end], s_end = min(max_distance, the s at which the depth
falls to ``near``): the near-plane clip happens on the view-space ray, so no point behind the
eye is ever projected. An origin not strictly in front of the near plane gives no ray.

Visited pixels. pixel(s) is the pixel holding the projected point just after s (its right
limit: a ray moving toward -x that sits exactly on the line x = i is already in column i - 1).
The ray visits the distinct pixels pixel(s), s in [0, s_end), in the order of s; the visit of a
pixel spans [s_in, s_out] (s_out at most s_end). A path through a pixel corner crosses the
horizontal pixel line first (trace.glsl's "ties: y before x"): it visits the pixel across that
line for the zero-length span [s, s] before the diagonal one, so the walk is 4-connected and a
ray cannot slip between two diagonal neighbours (a thin diagonal wall). The origin's pixel (the
one holding the projected origin) is never tested: self-intersection. The walk ends at the
first visited pixel outside the image. An origin outside the image (the pass's start offset can
push an edge pixel's just off the frame) moves to where the path enters the image (its first
point in the closed rectangle [0, W] x [0, H]): the ray is walked from there, and the pixel
holding that point, moved into the image on the side it came in through (column 0 or W - 1,
row 0 or H - 1), counts as the origin's. A path that never enters the image visits no pixel.

Hit. The first visited pixel q whose depth D = depth(q) satisfies D <= max_hit (deeper is
background, never hit) and whose span of ray depths [min(z_in, z_out), max(z_in, z_out)]
(z_in, z_out: the linear depth at s_in, s_out, from the view-space ray itself) meets the
thickness shell [D, D + thickness], both closed. No such pixel: a miss.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Rays:
    """View-space rays in clip-space form: c(s) = co + s * cd (x, y, w columns); depth(s) =
    z0 - s * dz. ``ok``: the ray has a part in front of the near plane and in the image;
    ``s_start``: where its walk starts (0, or where a path from outside enters the image)."""
    co: np.ndarray
    cd: np.ndarray
    z0: np.ndarray
    dz: np.ndarray
    s_end: np.ndarray
    ok: np.ndarray
    size: tuple[int, int]
    s_start: np.ndarray

    def start_pixel(self, idx=slice(None)):
        """(n, 2) the origin's pixel: the one holding the start point (for an entry point on
        the image's edge, the image pixel there)."""
        cell = np.floor(self.pixel(self.s_start[idx], idx)).astype(np.int64)
        entered = (self.s_start[idx] > 0)[:, None]
        return np.where(entered, np.clip(cell, 0, np.array(self.size) - 1), cell)

    def pixel(self, s, idx=slice(None)):
        """(n, 2) pixel position of the projected point at s."""
        c = self.co[idx] + np.asarray(s)[:, None] * self.cd[idx]
        return (c[:, :2] / c[:, 2:] + 1.0) * 0.5 * np.array(self.size, float)

    def depth(self, s, idx=slice(None)):
        return self.z0[idx] - s * self.dz[idx]

    def motion(self):
        """(n, 2) sign of the projected point's motion per axis, constant along a ray in front
        of the eye (a line projects to a line, traversed monotonically)."""
        co, cd = self.co, self.cd
        return np.sign(cd[:, :2] * co[:, 2:] - co[:, :2] * cd[:, 2:]).astype(np.int64)


def _crossings(co, cd, lines, size):
    """(n, 2) s at which the projected points meet the vertical / horizontal pixel lines
    ``lines`` (n, 2); inf where they never do in front of the eye."""
    ndc = 2.0 * lines / np.asarray(size, float) - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (ndc * co[:, 2:] - co[:, :2]) / (cd[:, :2] - ndc * cd[:, 2:])
        w = co[:, 2:] + s * cd[:, 2:]
    return np.where(np.isfinite(s) & (w > 0), s, np.inf)


def view_rays(origins, directions, *, proj, near, max_distance, size) -> Rays:
    """Clip the view-space rays at the near plane; ``proj``: a GL perspective matrix (numbers),
    ``size``: (W, H)."""
    P = np.asarray(proj, np.float64)
    if P.shape != (4, 4) or not np.array_equal(P[3], [0.0, 0.0, -1.0, 0.0]):
        raise ValueError(f"proj must be a GL perspective matrix (w = -z); got {P.tolist()}")
    o = np.asarray(origins, np.float64).reshape(-1, 3)
    d = np.asarray(directions, np.float64).reshape(-1, 3)
    rows = P[[0, 1, 3]]
    co = o @ rows[:, :3].T + rows[:, 3]
    cd = d @ rows[:, :3].T
    z0, dz = -o[:, 2], d[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        to_near = np.where(dz > 0, (z0 - near) / dz, np.inf)
    s_end = np.minimum(float(max_distance), to_near)
    ok = (z0 > near) & (s_end > 0)
    size = (int(size[0]), int(size[1]))
    s_start = np.zeros(len(o))
    rays = Rays(co, cd, z0, dz, s_end, ok, size, s_start)
    # An origin outside the image: where the path enters the closed rectangle, the largest of
    # the per-axis entries (the projection moves monotonically along each axis), if that is
    # before the path leaves it on either axis.
    with np.errstate(divide="ignore", invalid="ignore"):
        p0 = rays.pixel(s_start)
    lim = np.array(size, float)
    outside = ok & ((p0 < 0) | (p0 > lim)).any(axis=1)
    if outside.any():
        move = rays.motion()[outside]
        at0 = _crossings(co[outside], cd[outside], np.zeros((outside.sum(), 2)), size)
        atw = _crossings(co[outside], cd[outside], np.broadcast_to(lim, (outside.sum(), 2)), size)
        q = p0[outside]
        enter = np.where(q < 0, np.where(move > 0, at0, np.inf),
                         np.where(q > lim, np.where(move < 0, atw, np.inf), 0.0))
        leave = np.where(move > 0, atw, np.where(move < 0, at0, np.inf))
        first = enter.max(axis=1)
        last = np.minimum(leave.min(axis=1), s_end[outside])
        s_start[outside] = np.where(first < last, first, 0.0)
        ok[outside] = first < last
    return rays


def walk(rays: Rays, stop) -> None:
    """Visit the pixels of every ray in order (the definition above). ``stop(idx, cell, s_in,
    s_out)`` sees each tested visit of the rays ``idx`` and returns which of them end there."""
    w, h = rays.size
    idx = np.flatnonzero(rays.ok)
    co, cd, end, move = rays.co[idx], rays.cd[idx], rays.s_end[idx], rays.motion()[idx]
    s = rays.s_start[idx]
    cell = rays.start_pixel(idx)
    tested = False  # the origin's pixel is left, not tested
    for _ in range(w + h + 4):  # each step crosses a pixel line: at most w + h + 2 on screen
        if not len(idx):
            return
        exits = np.where(move != 0, _crossings(co, cd, cell + (move > 0), rays.size), np.inf)
        exits = np.maximum(exits, s[:, None])  # a crossing rounded below s happens at s
        s_exit = exits.min(axis=1)
        keep = s_exit < end
        if tested:
            keep &= ~stop(idx, cell, s, np.minimum(s_exit, end))
        tested = True
        across_x = exits[:, 0] < exits[:, 1]  # at a corner, y first
        cell = cell + move * np.stack([across_x, ~across_x], axis=1)
        keep &= (cell[:, 0] >= 0) & (cell[:, 1] >= 0) & (cell[:, 0] < w) & (cell[:, 1] < h)
        idx, co, cd, end, move, cell, s = (a[keep] for a in (idx, co, cd, end, move, cell, s_exit))
    raise AssertionError("walk did not end: a ray crossed more pixel lines than the image has")


def hits(d, za, zb, thickness, max_hit):
    """The hit test of one visit: depth sample d, ray depths za, zb at its ends."""
    return (d <= max_hit) & (np.maximum(za, zb) >= d) & (np.minimum(za, zb) <= d + thickness)


def trace(depth, origins, directions, *, proj, near, max_distance, thickness=np.inf,
          max_hit=np.inf) -> dict:
    """First hit per ray: ``{"hit": (n,) bool, "cell": (n, 2) int (-1 where none)}``."""
    depth = np.asarray(depth, np.float64)
    h, w = depth.shape
    rays = view_rays(origins, directions, proj=proj, near=near, max_distance=max_distance,
                     size=(w, h))
    n = len(rays.ok)
    hit, out = np.zeros(n, bool), np.full((n, 2), -1, np.int64)

    def stop(idx, cell, s_in, s_out):
        got = hits(depth[cell[:, 1], cell[:, 0]], rays.depth(s_in, idx), rays.depth(s_out, idx),
                   thickness, max_hit)
        hit[idx[got]], out[idx[got]] = True, cell[got]
        return got

    walk(rays, stop)
    return {"hit": hit, "cell": out}


def visits(rays: Rays, i: int) -> list[tuple[tuple[int, int], float, float]]:
    """Every tested visit ``(cell, s_in, s_out)`` of ray ``i``, in order (diagnostics)."""
    one = Rays(*(getattr(rays, f)[i:i + 1] for f in ("co", "cd", "z0", "dz", "s_end", "ok")),
               rays.size, rays.s_start[i:i + 1])
    seen = []

    def stop(idx, cell, s_in, s_out):
        seen.append(((int(cell[0, 0]), int(cell[0, 1])), float(s_in[0]), float(s_out[0])))
        return np.zeros(1, bool)

    walk(one, stop)
    return seen


# Why an answer of the GLSL tracers (float32) may differ from this float64 walk without either
# being wrong: float32 pixel positions near 1024 carry ~1e-4 px of error, float32 depths (and
# the tracers' 1/z interpolation) a few ulps, ~1e-7 relative. The bounds below are ten times
# those, and far below a pixel or a thickness, so what they explain is rounding only.
EPS_PX = 1e-3
EPS_REL = 1e-6
NEAR_MARGIN = 1.001  # setup.glsl clips at 1.001 * near (a guard the definition does not have)
KINDS = ("pixel boundary", "shell edge", "near margin", "unexplained")


def _meets_box(p0, p1, lo, hi) -> bool:
    """Whether the segment p0 -> p1 meets the box [lo, hi] (slab clipping)."""
    t0, t1, d = 0.0, 1.0, p1 - p0
    for a in (0, 1):
        if d[a] == 0.0:
            if not lo[a] <= p0[a] <= hi[a]:
                return False
            continue
        ta, tb = sorted(((lo[a] - p0[a]) / d[a], (hi[a] - p0[a]) / d[a]))
        t0, t1 = max(t0, ta), min(t1, tb)
    return t0 <= t1


def explain(rays: Rays, i: int, depth, glsl_cell, *, thickness, max_hit, near) -> str:
    """One of ``KINDS`` for ray ``i`` whose GLSL answer (``glsl_cell``, None for a miss)
    differs from this oracle's:

    - ``pixel boundary``: which pixel the ray is in is a float32 rounding where it decides:
      the origin lies within EPS_PX of its pixel's edge and the GLSL's answer is the walk's
      with the origin's pixel tested first, or with the first tested pixel taken as the
      origin's; or the GLSL hit a pixel the walk never tests but whose boundary the path
      passes within EPS_PX of (before the walk's hit); or the walk's visit of the deciding
      pixel is at most 2 EPS_PX long;
    - ``shell edge``: the deciding pixel's span of ray depths meets or misses [D, D +
      thickness] (or D the max_hit limit) by less than the depth error of EPS_REL of D plus the
      depth change along EPS_PX of the ray;
    - ``near margin``: the walk's hit lies in the last 0.1 % of depth before the near plane,
      which setup.glsl never traces;
    - ``unexplained``: none of these: a bug on one side.
    """
    depth = np.asarray(depth, np.float64)
    (w, h), one = rays.size, np.array([i])
    glsl = None if glsl_cell is None else tuple(int(v) for v in glsl_cell)
    seen = visits(rays, i)
    cells = [c for c, _, _ in seen]

    def z(s):
        return float(rays.depth(np.array([s]), one)[0])

    def px(s):
        return rays.pixel(np.array([s]), one)[0]

    def first_hit(seq):
        """(index, pixel) of the first hit along ``seq`` of visits; (None, None) for none."""
        for k, (c, a, b) in enumerate(seq):
            if not (0 <= c[0] < w and 0 <= c[1] < h):
                break
            if hits(depth[c[1], c[0]], z(a), z(b), thickness, max_hit):
                return k, c
        return None, None

    ours, cell = first_hit(seen)
    if cell == glsl:
        raise ValueError(f"ray {i}: the GLSL answer {glsl_cell} is the oracle's")
    s0 = float(rays.s_start[i])
    start = px(s0)
    origin = tuple(int(v) for v in rays.start_pixel(one)[0])
    gaps = np.stack([start - origin, np.add(origin, 1) - start])  # to the pixel's edges, per axis
    if s0 > 0:
        # An entry point lies on the image's side by definition, and setup.glsl clamps it into
        # the image there: no rounding decides that axis's pixel, so it excuses nothing.
        on_side = (np.abs(start) <= EPS_PX) | (np.abs(start - np.array(rays.size)) <= EPS_PX)
        gaps = gaps[:, ~on_side]
    if gaps.size and gaps.min() <= EPS_PX:
        before = [(origin, s0, seen[0][1] if seen else float(rays.s_end[i]))]
        if glsl in (first_hit(before + seen)[1], first_hit(seen[1:])[1]):
            return "pixel boundary"
    if glsl is not None and glsl not in cells:
        # the path up to where the walk hits (or to its end): rounding after that is no excuse
        g = np.asarray(glsl, float)
        end = px(seen[ours][1] if ours is not None else float(rays.s_end[i]))
        near_g = glsl != origin and _meets_box(start, end, g - EPS_PX, g + 1 + EPS_PX)
        return "pixel boundary" if near_g else "unexplained"
    if glsl is not None and (ours is None or cells.index(glsl) < ours):
        k = cells.index(glsl)  # the walk rejects the pixel the GLSL hit
    else:
        k = ours  # the GLSL went past, or never reached, the walk's hit
        if min(z(seen[k][1]), z(seen[k][2])) < NEAR_MARGIN * near:
            return "near margin"
    c, a, b = seen[k]
    length = float(np.abs(px(b) - px(a)).max())
    if length <= 2 * EPS_PX:
        return "pixel boundary"
    d = depth[c[1], c[0]]
    za, zb = z(a), z(b)
    tol = EPS_REL * d + abs(zb - za) / length * EPS_PX
    margins = [max(za, zb) - d, d + thickness - min(za, zb), max_hit - d]
    return "shell edge" if min(abs(m) for m in margins) <= tol else "unexplained"
