"""Mitsuba-side helpers for the renderer's parity tests: pixel-centre rays (the product's own
centre sensor, :mod:`groundtruth.footprint`), shadow-ray visibility, silhouette and shadow-edge
masks. Real Mitsuba renders, no mocks. Every helper works at the loaded scene's film size."""
from __future__ import annotations

import numpy as np

from groundtruth.footprint import centre_sensor as _centre_sensor
from scenes.mitsuba_variant import mitsuba


def centre_sensor(loaded):
    """The scene's own camera with every ray through a pixel's centre, within the
    1/256-pixel square of :data:`groundtruth.footprint.CENTRE_SQUARE` (box filter): it
    point-samples where the rasterizer does."""
    return _centre_sensor(loaded.mitsuba.sensors()[0])


def aov_gbuffer(loaded):
    """Mitsuba's ``aov`` integrator at pixel centres: depth (distance along the ray from the
    near-plane origin, see test_gbuffer), shading normal, world position. Top row first."""
    mi = mitsuba()
    integ = mi.load_dict({"type": "aov", "aovs": "dd:depth,nn:sh_normal,pp:position"})
    img = np.array(mi.render(loaded.mitsuba, sensor=centre_sensor(loaded), integrator=integ,
                             spp=1))
    return {"depth": img[..., 0], "normal": img[..., 1:4], "position": img[..., 4:7]}


def centre_hits(loaded):
    """Surface interactions of the pixel-centre camera rays (row-major, top row first)."""
    mi = mitsuba()
    import drjit as dr

    sensor = centre_sensor(loaded)
    width, height = loaded.resolution
    j, i = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    # A point inside the pixel gives a ray through the square at its centre: one off the
    # centre checks that the sensor moves it there, and off both of the square's diagonals
    # (|dx| != |dy|), so that an edge along a diagonal through the centre gets one side.
    u = mi.Point2f(((i + 0.25) / width).ravel().astype(np.float32),
                   ((j + 0.625) / height).ravel().astype(np.float32))
    ray, _ = sensor.sample_ray(0.0, 0.5, u, mi.Point2f(0.5))
    si = loaded.mitsuba.ray_intersect(ray)
    dr.eval(si)
    return si


def shadow_visibility(loaded) -> np.ndarray:
    """(H, W, L) bool: whether each delta light is unoccluded from the pixel-centre hit, by
    Mitsuba's own shadow rays (the exact answer shadow maps approximate)."""
    mi = mitsuba()
    width, height = loaded.resolution
    si = centre_hits(loaded)
    valid = np.array(si.is_valid())
    out = []
    for e in loaded.data.emitters:
        if e.kind in ("point", "spot"):
            ray = si.spawn_ray_to(mi.Point3f(*[float(x) for x in e.position]))
        elif e.kind == "directional":
            d = -np.asarray(e.direction, float)
            ray = si.spawn_ray(mi.Vector3f(*[float(x) for x in d]))
        else:
            continue
        occluded = np.array(loaded.mitsuba.ray_test(ray, si.is_valid()))
        out.append(valid & ~occluded)
    if not out:
        return np.ones((height, width, 0), bool)
    return np.stack(out, -1).reshape(height, width, -1)


def dilate(mask: np.ndarray, r: int = 1) -> np.ndarray:
    out = mask.copy()
    h, w = mask.shape
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            shifted = np.zeros_like(mask)
            ys, yd = slice(max(dy, 0), h + min(dy, 0)), slice(max(-dy, 0), h + min(-dy, 0))
            xs, xd = slice(max(dx, 0), w + min(dx, 0)), slice(max(-dx, 0), w + min(-dx, 0))
            shifted[yd, xd] = mask[ys, xs]
            out |= shifted
    return out


def edges(labels: np.ndarray) -> np.ndarray:
    """Pixels whose label (any dtype, last axis compared as a whole) differs from a 4-neighbour."""
    lab = labels if labels.ndim == 3 else labels[..., None]
    e = np.zeros(lab.shape[:2], bool)
    diff_y = np.any(lab[1:] != lab[:-1], axis=-1)
    diff_x = np.any(lab[:, 1:] != lab[:, :-1], axis=-1)
    e[1:] |= diff_y
    e[:-1] |= diff_y
    e[:, 1:] |= diff_x
    e[:, :-1] |= diff_x
    return e


def silhouette_mask(gb: dict, camera, curvature=0.02, normal_deg=10.0, r=1) -> np.ndarray:
    """Pixels near coverage, depth or normal discontinuities of Mitsuba's centre-sampled AOVs,
    dilated by ``r``: where a box-filtered pixel may mix surfaces. A depth discontinuity is a
    second difference of 1/z (affine in screen space on any plane) above ``curvature`` of 1/z."""
    cov = gb["depth"] > 0
    rel_pos = gb["position"] - camera.position
    z = np.where(cov, rel_pos @ camera.forward, 1.0)
    iz = 1.0 / np.maximum(z, 1e-9)
    e = edges(cov)
    for axis in (0, 1):
        a = np.moveaxis(iz, axis, 0)
        c = np.moveaxis(cov, axis, 0)
        d2 = np.abs(a[:-2] - 2 * a[1:-1] + a[2:])
        ok = c[:-2] & c[1:-1] & c[2:]
        jump = ok & (d2 > curvature * a[1:-1])
        m = np.zeros_like(c)
        m[1:-1] |= jump
        m[:-2] |= jump
        m[2:] |= jump
        e |= np.moveaxis(m, 0, axis)
        n = np.moveaxis(gb["normal"], axis, 0)
        bend = c[1:] & c[:-1] & (np.sum(n[1:] * n[:-1], -1) < np.cos(np.radians(normal_deg)))
        m = np.zeros_like(c)
        m[1:] |= bend
        m[:-1] |= bend
        e |= np.moveaxis(m, 0, axis)
    return dilate(e, r)


def shadow_edges(vis: np.ndarray, gb: dict, r: int = 0) -> np.ndarray:
    """Covered pixels next to a covered neighbour with a different shadow-ray visibility (any
    light), dilated by ``r``: where shadow maps and shadow rays may legitimately disagree."""
    cov = gb["depth"] > 0
    lab = np.where(cov[..., None], vis, False)
    e = np.zeros(cov.shape, bool)
    for axis in (0, 1):
        a, c = np.moveaxis(lab, axis, 0), np.moveaxis(cov, axis, 0)
        d = np.any(a[1:] != a[:-1], axis=-1) & c[1:] & c[:-1]
        m = np.zeros_like(c)
        m[1:] |= d
        m[:-1] |= d
        e |= np.moveaxis(m, 0, axis)
    return dilate(e, r) if r else e
