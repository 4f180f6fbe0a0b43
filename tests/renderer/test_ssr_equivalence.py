"""Both GLSL tracers against an independent oracle, and the min-Z walk against the march.

The oracle (``ssr_oracle.py``) is a float64 numpy walk written from the definition of a hit; it
shares no code with ``renderer/ssr``, so a bug in the helpers both GLSL tracers call (ray
set-up, near clip, cell stepping, depth, thickness) cannot make them agree with it. The rays
go through the pass's own set-up (``trace_view_rays``: view-space origin and direction, near
clip, projection, screen clip) and are built so that most of them hit: a ray both sides miss
proves little.
"""
from collections import Counter

import numpy as np
import pytest

import ssr_oracle
from renderer.context import info
from renderer.hiz import HiZ
from renderer.ssr import TRACERS
from renderer.ssr.pass_ import HIT_DEPTH_SCALE
from renderer.ssr_harness import RayTracer
from renderer.ssr_harness.fields import box_field, random_rays, smooth_field, surface_rays
from renderer.ssr_harness.frames import scene_frame
from renderer.ssr_harness.rays import trace_view_rays
from scenes.model import Camera
from test_ssr_oracle import HAND_CASES, NEAR

SIZES = [(1, 1), (1, 7), (257, 131), (640, 480), (1024, 1024)]
SCENES = ["mirror-floor", "thin-poles", "grazing"]
SCENE_SIZES = [(257, 131), (640, 480)]
FIELD_RAYS, SCENE_RAYS = 1500, 1000
BOX_MAX_HIT = 13.9  # box_field's back plane (depth 14) is background: never hit

# Disagreements per tracer, by what differs (OUTCOMES) and why (ssr_oracle.KINDS), over the
# whole ray set as measured on Mesa llvmpipe: one, a float32 rounding that the float64 oracle
# does not share. Which rays rounding touches depends on the driver's arithmetic, so the exact
# numbers hold on llvmpipe only:
# - other pixel, pixel boundary: ray 1424 of "boxes 1024x1024 thickness inf" crosses the line
#   y = 522 at x = 959.000035, 3.5e-5 px right of a pixel corner; in float32 it passes left of
#   it and hits (958, 521) where the oracle hits (959, 521) next to it.
# Seen on larger ray sets (1.08 million rays, 3 seeds, while an origin off the frame was still
# walked from the pixel after its own: 21 shell edges, 7 pixel boundaries, nothing else), so
# possible on another driver: a depth span that misses the shell by ~1e-7 of the depth or less
# (3e-8, 6e-8 in the two inspected) meets it in float32 (shell edge); a path that passes within
# ~1e-5 px of a pixel corner takes the other side of it in float32 (pixel boundary).
# A near margin needs a surface within 0.1 % of the near plane, which none of these scenes has.
# Both tracers share the rounding: they step the same cells with the same floats.
OUTCOMES = ("GLSL misses", "only GLSL hits", "other pixel")
EXPECTED = {("other pixel", "pixel boundary"): 1}


def _unproject(P, px, py, z, size):
    """View-space points at pixel positions (px, py) and linear depth z."""
    assert P[0, 2] == P[1, 2] == 0.0, "an off-centre projection needs its shift here"
    w, h = size
    return np.stack([(2 * px / w - 1) * z / P[0, 0], (2 * py / h - 1) * z / P[1, 1], -z], 1)


def _directions(rng, origins, normals, depth, P, shell):
    """Per origin one of: at a random pixel's depth-buffer surface, inside its thickness shell
    (overshooting by a quarter: these mostly hit); a random direction; roughly at the eye
    (crossing the near plane); the mirror reflection (where ``normals`` are known). Scaled for
    max_distance = 1."""
    n, (h, w) = len(origins), depth.shape
    dist = np.linalg.norm(origins, axis=1, keepdims=True)
    tx, ty = rng.integers(0, w, n), rng.integers(0, h, n)
    target = _unproject(P, tx + rng.uniform(0.05, 0.95, n), ty + rng.uniform(0.05, 0.95, n),
                        depth[ty, tx] + 0.9 * shell * rng.uniform(0, 1, n), (w, h))
    unit = rng.normal(size=(n, 3))
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    eye = -origins / dist + 0.3 * rng.normal(size=(n, 3))
    kinds = [1.25 * (target - origins), unit * dist * rng.uniform(0.1, 2.0, (n, 1)),
             eye * dist * 1.2]
    p = [0.6, 0.25, 0.15]
    if normals is not None:
        v = origins / dist
        mirror = v - 2 * (v * normals).sum(1, keepdims=True) * normals
        kinds.append(mirror * dist * rng.uniform(0.5, 3.0, (n, 1)))
        p = [0.45, 0.15, 0.15, 0.25]
    pick = rng.choice(len(kinds), n, p=p)
    return np.choose(pick[:, None], kinds)


def _field_block(ctx, field, w, h, thickness):
    depth = (smooth_field if field == "smooth" else box_field)(w, h, seed=w + h)
    max_hit = np.inf if field == "smooth" else BOX_MAX_HIT
    cam = Camera(np.eye(4), 60.0, 0.1, 100.0, w, h)
    P = cam.projection_matrix()
    rng = np.random.default_rng([w, h, int(field == "smooth"), int(np.isinf(thickness))])
    n = FIELD_RAYS
    # a tenth of the origins just outside the frame's edge, as the pass's start offset can push
    # an edge pixel's origin: the ray is traced from where it enters the frame
    px, py = rng.uniform(0, w, n), rng.uniform(0, h, n)
    edge = rng.uniform(0, 1, n) < 0.1
    px[edge] = np.where(rng.uniform(0, 1, edge.sum()) < 0.5, -rng.uniform(0, 1.5, edge.sum()),
                        w + rng.uniform(0, 1.5, edge.sum()))
    d0 = depth[np.clip(py.astype(int), 0, h - 1), np.clip(px.astype(int), 0, w - 1)]
    origins = _unproject(P, px, py, 0.97 * d0, (w, h))
    dirs = _directions(rng, origins, None, depth, P, min(thickness, 1.0))
    hiz = HiZ(ctx, w, h)
    hiz.build_from_array(depth, hit_limit=min(max_hit, 3e38))
    return dict(label=f"{field} {w}x{h} thickness {thickness}", depth=depth, hiz=hiz, cam=cam,
                origins=origins, dirs=dirs, thickness=thickness, max_hit=max_hit)


def _scene_blocks(ctx, scene, w, h):
    renderer, frame = scene_frame(scene, w, h)
    cam = renderer.camera
    P = cam.projection_matrix()
    pos, nrm = frame.read("position")[::-1], frame.read("normal")[::-1]  # row 0 at the bottom
    depth = pos[..., 3]
    max_hit = cam.far * HIT_DEPTH_SCALE
    hiz = HiZ(ctx, w, h)
    hiz.build_from_position(frame.textures["position"], hit_limit=max_hit)
    covered = np.flatnonzero(nrm[..., 3].ravel() > 0.5)
    out = []
    for thickness in (0.05, np.inf):
        rng = np.random.default_rng([w, h, SCENES.index(scene), int(np.isinf(thickness))])
        pick = rng.choice(covered, SCENE_RAYS)
        p, n = pos.reshape(-1, 4)[pick, :3], nrm.reshape(-1, 4)[pick, :3]
        # pushed off the surface by two pixel footprints, as the pass's start_offset default
        origins = p + n * (2 * 2.0 / (P[1, 1] * h) * -p[:, 2:])
        dirs = _directions(rng, origins, n, depth, P, min(thickness, 1.0))
        out.append(dict(label=f"{scene} {w}x{h} thickness {thickness}", depth=depth, hiz=hiz,
                        cam=cam, origins=origins, dirs=dirs, thickness=thickness,
                        max_hit=max_hit))
    return out


def _compare(ctx, b, examine):
    """Oracle and both tracers on one block: hits, whether the origin is on screen, and the
    kind of every disagreement. ``examine[tracer]``: how many more disagreements to explain
    (each is a walk in Python); past the gate's budget the rest count as unexplained."""
    # both sides get the same numbers: the float32 rays, matrix and near the shader gets
    o, d = np.float32(b["origins"]), np.float32(b["dirs"])
    cam, th, max_hit = b["cam"], b["thickness"], b["max_hit"]
    opts = dict(proj=np.float32(cam.projection_matrix()), near=float(np.float32(cam.near)),
                max_distance=1.0)
    ref = ssr_oracle.trace(b["depth"], o, d, thickness=th, max_hit=max_hit, **opts)
    rays = ssr_oracle.view_rays(o, d, size=b["depth"].shape[::-1], **opts)
    kinds, glsl_hits = {}, {}
    for tracer in TRACERS:
        got = trace_view_rays(b["hiz"], cam, o, d, tracer=tracer, thickness=th,
                              max_distance=1.0, max_hit=min(max_hit, 3e38), ctx=ctx)
        same = (got["hit"] == ref["hit"]) & (~ref["hit"] | (got["cell"] == ref["cell"]).all(1))
        bad = np.flatnonzero(~same)
        now, examine[tracer] = bad[:examine[tracer]], max(0, examine[tracer] - len(bad))
        why = [ssr_oracle.explain(rays, i, b["depth"], got["cell"][i] if got["hit"][i] else None,
                                  thickness=th, max_hit=max_hit, near=opts["near"])
               for i in now] + ["unexplained"] * (len(bad) - len(now))
        what = [OUTCOMES[0] if ref["hit"][i] and not got["hit"][i] else
                OUTCOMES[1] if got["hit"][i] and not ref["hit"][i] else OUTCOMES[2] for i in bad]
        kinds[tracer] = list(zip(what, why))
        glsl_hits[tracer] = got["hit"]
    start = np.floor(rays.pixel(np.zeros(len(o))))
    inside = (start >= 0).all(1) & (start < rays.size).all(1)
    return ref["hit"], inside, kinds, glsl_hits


@pytest.fixture(scope="module")
def agreement(ctx):
    blocks = [_field_block(ctx, f, w, h, th) for w, h in SIZES for f in ("smooth", "boxes")
              for th in (0.3, np.inf)]
    blocks += [b for s in SCENES for w, h in SCENE_SIZES for b in _scene_blocks(ctx, s, w, h)]
    tally = {t: Counter() for t in TRACERS}
    examine = {t: int(0.001 * sum(len(b["origins"]) for b in blocks)) + 1 for t in TRACERS}
    result = {"rays": 0, "hits": 0, "blocks": {}, "tally": tally, "found": {t: [] for t in TRACERS}}
    for b in blocks:
        hit, inside, kinds, glsl_hits = _compare(ctx, b, examine)
        result["rays"] += len(hit)
        result["hits"] += int(hit.sum())
        result["blocks"][b["label"]] = hit, inside, glsl_hits
        for t, ks in kinds.items():
            tally[t].update(ks)
            result["found"][t] += [(b["label"], k) for k in ks]
    for hiz in {id(b["hiz"]): b["hiz"] for b in blocks}.values():
        hiz.release()
    print(f"\noracle agreement: {result['rays']} rays, hit rate "
          f"{result['hits'] / result['rays']:.3f}, disagreements {result['found']}")
    return result


def test_ray_set_is_large_and_mostly_hits(agreement):
    assert agreement["rays"] >= 20_000
    assert agreement["hits"] / agreement["rays"] >= 0.40
    for label, (hit, inside, glsl_hits) in agreement["blocks"].items():
        if label.split()[1] == "1x1":  # the only pixel is the origin's own, also for an
            for got in (hit, *glsl_hits.values()):  # origin outside: it moves to the entry
                assert not got.any(), label
        else:
            assert 0.2 < hit.mean() < 0.95, (label, hit.mean())


@pytest.mark.parametrize("tracer", list(TRACERS))
def test_an_origin_off_the_frame_is_traced_from_where_it_enters(agreement, tracer):
    """A tenth of the field blocks' origins lie up to 1.5 px outside the frame: their rays, but
    for the entry pixel, walk the same kind of field as the others, so the GLSL tracers hit
    nearly as often for them (0.78-0.94 of the rate of the origins inside, measured). Walked
    from the pixel after the origin's, as before setup.glsl moved them to the entry, they ended
    at once whenever that pixel was off the frame too: 0.18-0.45 of it. Bound: 0.6."""
    checked = 0
    for label, (_, inside, glsl_hits) in agreement["blocks"].items():
        if (~inside).sum() < 100 or label.split()[1] == "1x1":
            continue
        checked += 1
        got = glsl_hits[tracer]
        assert got[~inside].mean() >= 0.6 * got[inside].mean(), \
            (label, got[~inside].mean(), got[inside].mean())
    assert checked >= 12


@pytest.mark.parametrize("tracer", list(TRACERS))
def test_tracer_equals_the_oracle(agreement, tracer):
    tally, found = agreement["tally"][tracer], agreement["found"][tracer]
    assert not [k for k in tally if k[1] == "unexplained"], found
    assert sum(tally.values()) <= 0.001 * agreement["rays"], found
    if "llvmpipe" in (info()["GL_RENDERER"] or ""):
        assert dict(tally) == EXPECTED, found


@pytest.mark.parametrize("tracer", list(TRACERS))
def test_tracer_gives_the_hand_worked_pixels(ctx, tracer):
    # exact numbers (90-degree camera, pixel lines at quarter ndc): no rounding to explain
    for name, depth, origin, direction, options, expected in HAND_CASES:
        near = options.get("near", NEAR)
        cam = Camera(np.eye(4), 90.0, near, 100.0, depth.shape[1], depth.shape[0])
        max_hit = options.get("max_hit", 1e30)
        hiz = HiZ(ctx, depth.shape[1], depth.shape[0])
        hiz.build_from_array(np.float32(depth), hit_limit=max_hit)
        got = trace_view_rays(hiz, cam, np.array([origin]), np.array([direction]),
                              tracer=tracer, thickness=options.get("thickness", 0.5),
                              max_distance=options.get("max_distance", 1.0), max_hit=max_hit,
                              ctx=ctx)
        hiz.release()
        assert (tuple(got["cell"][0]) if got["hit"][0] else None) == expected, name


# The walk against the stride-1 march on screen-space rays (renderer/ssr's own harness): they
# step the same level-0 cells with the same floats, and the walk skips a coarse cell only when no
# pixel in it can be hit, so they agree ray for ray, ties at pixel corners included.

def _screen_rays(depth, n, seed):
    return np.concatenate([random_rays(depth, n // 2, seed, max_length=1.2),
                           surface_rays(depth, n - n // 2, seed + 1)])


def _assert_same(rt, rays, **opts):
    a = rt.trace(rays, tracer="linear", **opts)
    b = rt.trace(rays, tracer="hiz", **opts)
    np.testing.assert_array_equal(b["hit"], a["hit"])
    np.testing.assert_array_equal(b["cell"][a["hit"]], a["cell"][a["hit"]])
    return a


@pytest.mark.parametrize("field", ["smooth", "boxes"])
@pytest.mark.parametrize("w,h", SIZES)
def test_walk_equals_stride1_march_on_random_fields(ctx, field, w, h):
    depth = (smooth_field if field == "smooth" else box_field)(w, h, seed=w + h)
    rt = RayTracer(ctx, w, h)
    rt.hiz.build_from_array(depth)
    rays = _screen_rays(depth, 1500, seed=w * h)
    for th in (0.3, np.inf):
        a = _assert_same(rt, rays, thickness=th)
        if w * h > 1:
            assert a["hit"].any() and (~a["hit"]).any()
    rt.hiz.release()


def test_start_level_does_not_change_hits(ctx):
    w, h = 257, 131
    depth = box_field(w, h, seed=5)
    rt = RayTracer(ctx, w, h)
    rt.hiz.build_from_array(depth)
    rays = _screen_rays(depth, 2000, seed=9)
    ref = rt.trace(rays, tracer="linear", thickness=0.5)
    for level in (0, 2, 5, 30):
        got = rt.trace(rays, tracer="hiz", thickness=0.5, start_level=level)
        np.testing.assert_array_equal(got["hit"], ref["hit"])
        np.testing.assert_array_equal(got["cell"][ref["hit"]], ref["cell"][ref["hit"]])
    rt.hiz.release()


@pytest.mark.parametrize("w,h", [(257, 131), (1024, 1024)])
def test_walk_equals_march_on_adversarial_rays(ctx, w, h):
    # Origins on grid lines and corners, rays along the axes and exact diagonals (every cell
    # boundary met at a corner: the ties), 1:2 slopes, lengths from 1 pixel to the full side.
    depth = box_field(w, h, seed=7)
    rt = RayTracer(ctx, w, h)
    rt.hiz.build_from_array(depth)
    rng = np.random.default_rng(3)
    n = 5000
    x0 = rng.integers(0, w, n) + rng.choice([0.0, 0.5], n)
    y0 = rng.integers(0, h, n) + rng.choice([0.0, 0.5], n)
    kind = rng.integers(0, 5, n)
    length = rng.integers(1, max(w, h), n).astype(float)
    dx = np.select([kind == 1], [0.0 * length], length)
    dy = np.select([kind == 0, kind == 4], [0.0 * length, 2 * length], length)
    x1 = x0 + rng.choice([-1, 1], n) * dx
    y1 = y0 + rng.choice([-1, 1], n) * dy
    z0 = depth[np.clip(y0.astype(int), 0, h - 1), np.clip(x0.astype(int), 0, w - 1)]
    z0 = z0 * rng.uniform(0.9, 1.0, n)
    rays = np.stack([x0, y0, 1 / z0, x1, y1, 1 / rng.uniform(1, 20, n)], 1).astype(np.float32)
    for th in (0.3, np.inf):
        a = _assert_same(rt, rays, thickness=th)
        assert a["hit"].any() and (~a["hit"]).any()
    rt.hiz.release()
