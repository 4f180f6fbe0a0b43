"""Huge and tiny scene scales: the Cornell box scaled by 1e-2 and 1e3 about the origin must give
the same image as at scale 1, from the rasterizer (every output) and from Mitsuba (within noise).
At 1e-3 Mitsuba's ray offsets are 2.6e-2 of the box, and the scene is refused
(scenes.translate.MAX_RAY_PUSH; tests/scenes/test_translate_errors.py).

The variants are written by transforming the scene file: every shape's ``to_world`` gets a
trailing uniform ``<scale>``, the camera's ``lookat`` origin/target and near/far clip scale by s,
the point light's position by s and its intensity by s^2 (radiant intensity over distance^2
keeps the irradiance), and the AO/SSDO radius, a world-space length, by s. Anything the
renderers do in absolute units (a fixed epsilon, a clamp, a bias in world units) shows here.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import scenes
from groundtruth import get_reference
from renderer.pipeline import render
from scenes.registry import get

SCALES = (1e-2, 1e3)
RES = (48, 48)
RADIUS = 0.5  # cornell's ground-truth radius at scale 1


def scaled_scene(src: Path, s: float, dst: Path) -> Path:
    root = ET.parse(src).getroot()
    defaults = {d.get("name"): d.get("value") for d in root.iter("default")}

    def num(text: str) -> float:
        text = text.strip()
        return float(defaults[text[1:]]) if text.startswith("$") else float(text)

    for shape in root.iter("shape"):
        for t in shape.iter("transform"):
            if t.get("name") == "to_world":
                ET.SubElement(t, "scale", value=repr(s))
    for sensor in root.iter("sensor"):
        for f in sensor.iter("float"):
            if f.get("name") in ("near_clip", "far_clip"):
                f.set("value", repr(num(f.get("value")) * s))
        for la in sensor.iter("lookat"):
            for k in ("origin", "target"):
                la.set(k, ", ".join(repr(num(c) * s) for c in la.get(k).split(",")))
    for em in root.iter("emitter"):
        assert em.get("type") == "point", "only point lights are scaled here"
        for p in em.iter("point"):
            for k in "xyz":
                if p.get(k) is not None:
                    p.set(k, repr(num(p.get(k)) * s))
        for c in em.iter("rgb"):
            if c.get("name") == "intensity":
                c.set("value", ", ".join(repr(num(v) * s * s) for v in c.get("value").split(",")))
    ET.ElementTree(root).write(dst)
    return dst


@pytest.fixture(scope="module")
def variants(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("scaled")
    src = get("cornell").path
    out = {1.0: scenes.load(scaled_scene(src, 1.0, folder / "cornell_1.xml"), resolution=RES)}
    for s in SCALES:
        out[s] = scenes.load(scaled_scene(src, s, folder / f"cornell_{s:g}.xml"), resolution=RES)
    return out


def test_scaled_variant_is_really_scaled(variants):
    base, big = variants[1.0].data, variants[1e3].data
    np.testing.assert_allclose(big.meshes[0].positions, 1e3 * base.meshes[0].positions, rtol=1e-5)
    assert big.camera.near == pytest.approx(1e3 * base.camera.near)
    assert big.emitters[0].intensity[0] == pytest.approx(1e6 * base.emitters[0].intensity[0])


@pytest.fixture(scope="module")
def rendered(variants) -> dict:
    return {s: render(ld.data, "all", {"radius": RADIUS * s}).outputs for s, ld in variants.items()}


# Measured at 48x48 (scale 1e-3 / 1e3 against 1, when 1e-3 was allowed; 1e-2 is within the
# same bounds): direct and ao differ by < 1e-5 of their
# maximum; SSDO's march makes discrete hit/miss decisions on the boundary of its thickness
# test, and such a scale is not exact in binary, so ~1 % of its pixels flip (mean
# difference 4e-4 of the maximum). Bounds: 1e-4 of the maximum for direct/ao everywhere; for
# indirect light a mean difference below 2e-3 and at most 4 % of pixels beyond 1e-3.
@pytest.mark.parametrize("s", SCALES, ids=[f"x{s:g}" for s in SCALES])
def test_renderer_image_does_not_depend_on_scale(rendered, s):
    base = rendered[1.0]
    assert set(rendered[s]) == set(base)
    for name, a in base.items():
        b = rendered[s][name]
        assert np.isfinite(b).all(), name
        peak = max(float(np.abs(a).max()), 1e-6)
        diff = np.abs(a.astype(np.float64) - b)
        if name in ("direct", "ao"):
            assert diff.max() <= 1e-4 * peak, (name, diff.max(), peak)
        else:
            assert diff.mean() <= 2e-3 * peak, (name, diff.mean(), peak)
            assert (diff > 1e-3 * peak).mean() <= 0.04, (name, (diff > 1e-3 * peak).mean())


#: Mitsuba offsets secondary rays by (1 + max|p|) x 8.94e-5 (math.RayEpsilon), absolute below
#: unit coordinates. At scale 1e-3 that was 2.6e-2 of the box, and shadow rays next to a contact
#: started beyond the occluder: 57 of 6912 direct values (0.8 %) at 48x48 lit that are shadowed at
#: scale 1, so such a scene is refused now. At 1e-2 (2.6e-3) none is beyond 4 sigma.
OUTLIERS = 1e-3


@pytest.mark.parametrize("component", ["direct", "ao", "indirect1"])
@pytest.mark.parametrize("s", SCALES, ids=[f"x{s:g}" for s in SCALES])
def test_mitsuba_reference_does_not_depend_on_scale(variants, cache_dir, s, component):
    """Same seed, 16 spp: the difference of each layer against scale 1, in units of the two
    references' combined standard error, has a mean square (chi^2 per pixel) of at most 2
    (independent noise gives 1; the shared seed keeps it lower: measured 0.01-0.1 at 1e-2,
    < 1e-3 at 1e3). A missed hit from a fixed ray epsilon would be many sigma off."""
    kw = dict(spp=16, cache_dir=cache_dir)
    a = get_reference(variants[1.0], component, method_params={"radius": RADIUS}, **kw)
    b = get_reference(variants[s], component, method_params={"radius": RADIUS * s}, **kw)
    assert a.names == b.names
    for layer in a.names:
        x, y = a.layer(layer).astype(np.float64), b.layer(layer).astype(np.float64)
        assert np.isfinite(y).all()
        v = a.variance(layer).astype(np.float64) + b.variance(layer)
        noisy = v > 0
        assert np.all(x[~noisy] == y[~noisy]) or np.abs(x[~noisy] - y[~noisy]).max() < 1e-3 * max(x.max(), 1e-9)
        z2 = (x - y)[noisy] ** 2 / v[noisy]
        outliers = float(np.mean(z2 > 16)) if noisy.any() else 0.0  # beyond 4 sigma
        chi2 = float(np.mean(z2[z2 <= 16])) if noisy.any() else 0.0
        print(f"x{s:g} {layer}: chi2 {chi2:.3g}, beyond 4 sigma {outliers:.2%}")
        assert chi2 <= 2.0, (layer, chi2)
        assert outliers <= OUTLIERS, (layer, outliers)
