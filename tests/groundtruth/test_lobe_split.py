"""``indirect1``'s lobe split against references that sample one lobe only (issue 13).

Mitsuba's ``roughplastic`` returns the weight f_diffuse + f_glossy over the mixture pdf for a
sample of either lobe, so labelling each sample by the lobe it sampled moves light between the
layers. The reference here samples one lobe on its own (``bsdf.sample`` with
``ctx.type_mask`` set to that lobe, so the pdf and the weight are that lobe's alone) and lights
the second vertex with Mitsuba's own ``direct`` integrator: nothing is shared with
``ssgi_indirect1`` but the scene.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from scenes import load
from scenes.mitsuba_variant import mitsuba
from scenes.registry import BUILTIN_DIR

from .helpers import REPO, camera_hits, z_of_mean

MAX_Z = 4.0
RES, SPP = 32, 8192
LOBE_ONLY = "test_lobe_only"


def _register_lobe_only(mi):
    import drjit as dr

    class LobeOnly(mi.SamplingIntegrator):
        """One bounce through one lobe: f_lobe cos / pdf_lobe at p, Mitsuba's ``direct`` at q.

        The test scene's only light is a spot, so ``direct`` at q is exactly q's direct light
        (no emitter is hit, nothing is emitted at q, no environment for an escaping ray).
        AOVs: the value and its square, for a per-pixel variance of the mean.
        """

        def __init__(self, props):
            super().__init__(props)
            lobe = props["lobe"]
            if lobe not in ("diffuse", "glossy"):
                raise ValueError(f"lobe must be 'diffuse' or 'glossy'; got {lobe!r}")
            # glossy = every lobe that is not diffuse, as ssgi_indirect1 defines it
            self.mask = (mi.BSDFFlags.Diffuse if lobe == "diffuse"
                         else mi.BSDFFlags.Glossy | mi.BSDFFlags.Delta)
            self.direct = mi.load_dict({"type": "direct"})

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
            valid = active & si.is_valid()
            ctx = mi.BSDFContext(mi.TransportMode.Radiance, self.mask)
            bs, weight = si.bsdf(ray).sample(ctx, si, sampler.next_1d(valid),
                                             sampler.next_2d(valid), valid)
            ok = valid & (bs.pdf > 0.0)
            ray_q = mi.RayDifferential3f(si.spawn_ray(si.to_world(bs.wo)))
            light, _, _ = self.direct.sample(scene, sampler, ray_q, None, ok)
            v = dr.select(ok, weight * light, mi.Spectrum(0.0))
            return v, valid, [v[0], v[1], v[2], v[0] * v[0], v[1] * v[1], v[2] * v[2]]

        def aov_names(self):
            return ["v.R", "v.G", "v.B", "v2.R", "v2.G", "v2.B"]

    mi.register_integrator(LOBE_ONLY, lambda props: LobeOnly(props))


def lobe_only_reference(loaded, lobe: str, spp: int, seed: int):
    """(mean, variance of the mean), each (H, W, 3) float64, of one lobe sampled on its own."""
    mi = mitsuba()
    _register_lobe_only(mi)
    integrator = mi.load_dict({"type": LOBE_ONLY, "lobe": lobe})
    img = np.asarray(mi.render(loaded.mitsuba, integrator=integrator, spp=spp, seed=seed),
                     dtype=np.float64)
    # Box filter: each pixel is the plain mean of its own samples, and so is each AOV.
    mean, mean_sq = img[..., -6:-3], img[..., -3:]
    return mean, np.maximum(mean_sq - mean * mean, 0.0) / (spp - 1)


@pytest.fixture(scope="module")
def plastic(reference):
    loaded = load("rough-plastic", resolution=(RES, RES), parameters={"alpha": "0.3"})
    ref = reference(loaded, "indirect1", spp=SPP)
    # The lobe-only reference renders through the scene's own sensor: the box-filtered pixel.
    assert ref.meta.get("footprint", "area") == "area", ref.meta.get("footprint")
    hits = camera_hits(loaded, 4)
    on_floor = hits.valid & (np.abs(hits.p[..., 1]) < 1e-4) & (hits.n[..., 1] > 0.99)
    surfaces = {"floor": on_floor.all(axis=2), "box": (hits.valid & ~on_floor).all(axis=2),
                "image": np.ones((RES, RES), bool)}
    return loaded, ref, surfaces


@pytest.mark.parametrize("lobe", ["diffuse", "glossy"])
def test_each_lobe_layer_is_that_lobe_sampled_alone(plastic, lobe):
    """Statistic: per surface (the floor, the box, both rough plastic at alpha 0.3; the whole
    image), z = mean over its pixels of (layer - lobe-only reference) over the standard error
    of that mean, from the layer's stored variance plus the lobe-only reference's own
    (:func:`helpers.z_of_mean`); |z| <= 4 on each.

    Measured (32x32, 8192 spp, llvm_ad_rgb): |z| <= 0.82 on all six. Labelling by the sampled
    lobe gives diffuse +2.3 / +8.9 / +5.1 and glossy -2.4 / -20.7 / -7.6 (floor / box / image):
    the box's glossy layer then lacks some 12 % of its light, its diffuse layer has 2 % more.
    """
    loaded, ref, surfaces = plastic
    assert surfaces["floor"].sum() > 300 and surfaces["box"].sum() > 50
    alone, alone_var = lobe_only_reference(loaded, lobe, SPP, seed=1 + (lobe == "glossy"))
    layer = ref.layer(f"indirect1.{lobe}").astype(np.float64)
    var = ref.variance(f"indirect1.{lobe}") + alone_var
    zs = {name: z_of_mean(layer[m], alone[m], var[m]) for name, m in surfaces.items()}
    print(f"indirect1.{lobe} vs {lobe} sampled alone, z:",
          {k: round(v, 2) for k, v in zs.items()})
    # Both lobes carry a real share on both receivers, or the comparison would say little.
    for m in (surfaces["floor"], surfaces["box"]):
        assert alone[m].sum() > 0.1 * ref.layer("indirect1")[m].sum()
    assert max(abs(z) for z in zs.values()) <= MAX_Z, zs


TEXTURES = BUILTIN_DIR / "textures"
_RP = {"type": "roughplastic", "distribution": "ggx", "alpha": 0.3,
       "diffuse_reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.1]}}
_BUMPS = {"type": "bitmap", "filename": str(TEXTURES / "bumps_normal.exr"), "raw": True}
#: Every BSDF the translator accepts (scenes/translate.py), and its wrappers; (dict, lobes).
BSDFS = {
    "diffuse": ({"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.1]}},
                {"diffuse"}),
    "conductor": ({"type": "conductor"}, {"delta"}),
    "roughconductor": ({"type": "roughconductor", "distribution": "ggx", "alpha": 0.3},
                       {"glossy"}),
    "plastic": ({"type": "plastic"}, {"diffuse", "delta"}),
    "roughplastic": (_RP, {"diffuse", "glossy"}),
    "roughplastic-nonlinear": (dict(_RP, alpha=0.6, nonlinear=True), {"diffuse", "glossy"}),
    "twosided-roughplastic": ({"type": "twosided", "bsdf": _RP}, {"diffuse", "glossy"}),
    "normalmap-roughplastic": ({"type": "normalmap", "normalmap": _BUMPS, "bsdf": _RP},
                               {"diffuse", "glossy"}),
    "normalmap-roughconductor": ({"type": "normalmap", "normalmap": _BUMPS,
                                  "bsdf": {"type": "roughconductor", "distribution": "ggx",
                                           "alpha": 0.05}}, {"glossy"}),
}


@pytest.mark.parametrize("name", list(BSDFS))
def test_lobe_values_add_up_to_mitsubas_sample_weight(name):
    """The split rests on three facts, checked here with Mitsuba's own eval and sample:
    ``eval`` honours ``ctx.type_mask`` (a lobe the BSDF lacks is exactly 0, so a one-lobe
    BSDF's other layer stays exactly 0), and for a non-delta sample
    (f_diffuse + f_glossy) cos / pdf is Mitsuba's sample weight. A GGX lobe re-derives its
    half vector in eval, so at alpha 0.05 the two differ by up to ~1e-3 in a rare sample
    (measured 8.7e-4); the split uses the weight's own total for that reason.
    """
    mi = mitsuba()
    bsdf_dict, lobes = BSDFS[name]
    scene = mi.load_dict({"type": "scene", "plane": {"type": "rectangle", "bsdf": bsdf_dict}})
    n = 50_000
    rng = np.random.default_rng(5)
    target = np.c_[rng.uniform(-0.9, 0.9, (n, 2)), np.zeros(n)]
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    if not name.startswith("twosided"):
        d[:, 2] = np.abs(d[:, 2])  # one-sided BSDFs are seen from the front only
    o = (target + 2.0 * d).T.astype(np.float32)
    ray = mi.Ray3f(mi.Point3f(*o), mi.Vector3f(*(-d).T.astype(np.float32)))
    si = scene.ray_intersect(ray)
    assert np.array(si.is_valid()).all()
    if name.startswith("twosided"):
        assert (np.array(si.wi.z) < 0).mean() > 0.4  # half the rays see the back side
    bsdf = si.bsdf(ray)
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(3, n)
    bs, weight = bsdf.sample(mi.BSDFContext(), si, sampler.next_1d(), sampler.next_2d())
    f = {lobe: np.array(bsdf.eval(mi.BSDFContext(mi.TransportMode.Radiance, flags), si, bs.wo))
         for lobe, flags in (("diffuse", mi.BSDFFlags.Diffuse), ("glossy", mi.BSDFFlags.Glossy))}
    w, pdf = np.array(weight), np.array(bs.pdf)
    delta = np.array(mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta))
    assert delta.any() == ("delta" in lobes)
    smooth = ~delta & (pdf > 0) & (w.sum(axis=0) > 0)
    if not smooth.any():
        assert lobes == {"delta"}, name
        return  # a perfect mirror: every sample is a delta sample, all of it glossy
    for lobe in ("diffuse", "glossy"):
        assert (f[lobe][:, smooth].max() > 0) == (lobe in lobes), (name, lobe)
    total = (f["diffuse"] + f["glossy"])[:, smooth] / pdf[smooth]
    rel = np.abs(total - w[:, smooth]) / w[:, smooth].clip(1e-12)
    print(f"{name}: {smooth.sum()} samples, |sum/pdf - weight| / weight: 99.9 % "
          f"{np.quantile(rel, 0.999):.1e}, max {rel.max():.1e}")
    assert np.quantile(rel, 0.999) <= 1e-4 and rel.max() <= 5e-3, name
    np.testing.assert_allclose(total.mean(axis=1), w[:, smooth].mean(axis=1), rtol=1e-5)


SCALAR_SCRIPT = """
import json, warnings
from scenes import load
from groundtruth import render
warnings.simplefilter("ignore")
loaded = load("rough-plastic", resolution=(6, 6))
r = render.render(loaded, render.settings(loaded, "indirect1", spp=16, passes=2))
print(json.dumps({"variant": r.variant, **{k: float(r.means[k].sum()) for k in
                  ("indirect1", "indirect1.diffuse", "indirect1.glossy")}}))
"""


def test_the_split_runs_in_scalar_rgb():
    """One sample at a time, the per-lane selects are Python values: both lobes still come
    out, adding up to the whole."""
    env = dict(os.environ, SSGI_VARIANT="scalar_rgb")
    env.pop("PYTEST_CURRENT_TEST", None)
    r = subprocess.run([sys.executable, "-c", SCALAR_SCRIPT], capture_output=True, text=True,
                       env=env, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert s["variant"] == "scalar_rgb"
    assert s["indirect1.diffuse"] > 0 and s["indirect1.glossy"] > 0
    assert s["indirect1.diffuse"] + s["indirect1.glossy"] == pytest.approx(s["indirect1"],
                                                                           rel=1e-5)
