"""The min-Z walk finds the same first hit as the stride-1 march, ray for ray.

Both tracers step the same level-0 cells with the same floating-point boundary parameters and
the same thickness test (renderer/ssr/trace.glsl); the walk only skips a coarse cell when the
ray's depth span over it stays in front of the cell's minimum, which is the exact negation of
"some pixel in it could be hit". So agreement is expected to be exact; the test allows the
issue's 0.1% and reports every disagreement it finds.
"""
import numpy as np
import pytest

from renderer.ssr import RayTracer
from renderer.ssr.fields import box_field, random_rays, smooth_field, surface_rays
from renderer.ssr.frames import scene_frame

SIZES = [(1, 1), (1, 7), (257, 131), (640, 480), (1024, 1024)]
THICKNESS = [0.3, np.inf]


def _compare(rt, rays, **opts):
    a = rt.trace(rays, tracer="linear", **opts)
    b = rt.trace(rays, tracer="hiz", **opts)
    same = (a["hit"] == b["hit"]) & (~a["hit"] | (a["cell"] == b["cell"]).all(axis=1))
    return a, b, same


def _rays(depth, n, seed):
    return np.concatenate([random_rays(depth, n // 2, seed, max_length=1.2),
                           surface_rays(depth, n - n // 2, seed + 1)])


TOTAL = {"rays": 0, "agree": 0}


@pytest.mark.parametrize("field", ["smooth", "boxes"])
@pytest.mark.parametrize("w,h", SIZES)
def test_walk_equals_stride1_march_on_random_fields(ctx, field, w, h):
    depth = (smooth_field if field == "smooth" else box_field)(w, h, seed=w + h)
    rt = RayTracer(ctx, w, h)
    rt.hiz.build_from_array(depth)
    rays = _rays(depth, 1500, seed=w * h)
    for th in THICKNESS:
        a, b, same = _compare(rt, rays, thickness=th)
        TOTAL["rays"] += len(rays)
        TOTAL["agree"] += int(same.sum())
        bad = np.flatnonzero(~same)
        assert same.mean() >= 0.999, (field, w, h, th, bad[:10], a["cell"][bad[:10]],
                                      b["cell"][bad[:10]])
        if w * h > 1:
            assert a["hit"].any() and (~a["hit"]).any()  # the sample is not degenerate
    rt.hiz.release()


@pytest.mark.parametrize("scene", ["mirror-floor", "thin-poles", "grazing"])
@pytest.mark.parametrize("w,h", [(257, 131), (640, 480)])
def test_walk_equals_stride1_march_on_scene_depth(ctx, scene, w, h):
    _, frame = scene_frame(scene, w, h)
    depth = np.frombuffer(frame.textures["position"].read(), np.float32).reshape(h, w, 4)[..., 3]
    rt = RayTracer(ctx, w, h)
    max_hit = float(depth.max()) * 0.99  # the background is never hit
    rt.hiz.build_from_position(frame.textures["position"], hit_limit=max_hit)
    rays = _rays(depth, 1000, seed=h)
    for th in THICKNESS:
        a, b, same = _compare(rt, rays, thickness=th, max_hit=max_hit)
        TOTAL["rays"] += len(rays)
        TOTAL["agree"] += int(same.sum())
        assert same.mean() >= 0.999, (scene, w, h, th, np.flatnonzero(~same)[:10])
    rt.hiz.release()


def test_start_level_and_max_hit_do_not_change_hits(ctx):
    w, h = 257, 131
    depth = box_field(w, h, seed=5)
    rt = RayTracer(ctx, w, h)
    rt.hiz.build_from_array(depth)
    rays = _rays(depth, 2000, seed=9)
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
    for th in THICKNESS:
        a, b, same = _compare(rt, rays, thickness=th)
        TOTAL["rays"] += n
        TOTAL["agree"] += int(same.sum())
        assert same.mean() >= 0.999, (w, h, th, np.flatnonzero(~same)[:10])
    rt.hiz.release()


def test_total_rays_and_agreement_reported():
    # Runs after the parametrised cases above (file order): >= 10,000 rays were compared.
    assert TOTAL["rays"] >= 10_000
    print(f"\nequivalence: {TOTAL['agree']}/{TOTAL['rays']} rays agree "
          f"({100.0 * TOTAL['agree'] / TOTAL['rays']:.3f}%)")
    assert TOTAL["agree"] / TOTAL["rays"] >= 0.999
