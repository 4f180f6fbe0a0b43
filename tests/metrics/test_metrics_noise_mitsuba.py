"""The noise floor predicts the difference between two real, independent Mitsuba renders.

Statistics. Each reference is the mean of K independent passes (different
seeds) of the same scene: for pixel-channel i, ``A_i = mean_k X_ik`` with
``Var(A_i) = sigma_i**2 / K``, estimated without bias by the sample variance
across passes (ddof=1) divided by K (:func:`metrics.mean_and_variance_of_mean`).
B is built the same way from other seeds, so A and B are independent with the
same expectation, and ``E[(A_i - B_i)**2] = Var(A_i) + Var(B_i)``: the MSE
between them has expectation ``mean_i(Var(A_i) + Var(B_i))``, which is the
MSE floor of A with B's variance as ``test_variance``. The realised MSE over
64*64*3 pixel-channels scatters around that by a few per cent (it is a mean of
12288 independent terms, though heavy-tailed ones), so 20 % is a wide band
for a correct floor and far too narrow for a floor off by a factor such as K
or 2. For relMSE the metric divides by ``A_i**2 + eps`` with A itself noisy;
the floor uses the same observed A, which is exact to first order in A's
relative noise. To second order it predicts low by about ``3 Var(A_i) / A_i**2``
per pixel (A's noise enters numerator and denominator together); at this
sample count that is a few per cent (measured ~+4 to +9 % over 12 seed sets),
well inside the band.
"""

import time

import numpy as np
import pytest

import metrics

mi = pytest.importorskip("mitsuba")

#: Passes per reference and samples per pass: enough passes for a usable variance estimate.
K, SPP, RES = 8, 16, 64
#: Agreement band asked for by the issue; see the module docstring for why it is meaningful.
BAND = 0.20


def _set_variant():
    for variant in ("llvm_ad_rgb", "scalar_rgb"):
        try:
            mi.set_variant(variant)
            return variant
        except Exception:  # a variant missing its backend (no LLVM): try the next one
            continue
    pytest.skip("no usable Mitsuba variant (llvm_ad_rgb, scalar_rgb)")


def _wall(to_world, rgb):
    return {"type": "rectangle", "to_world": to_world,
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb}}}


def _scene():
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {
            "type": "perspective", "fov": 40,
            "to_world": T().look_at(origin=[0, 0, 2.4], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": RES, "height": RES,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": SPP},
        },
        "light": {"type": "point", "position": [0, 0.8, 0.3], "intensity": {"type": "rgb", "value": [4, 4, 4]}},
        "back": _wall(T().translate([0, 0, -1]), [0.8, 0.8, 0.8]),
        "floor": _wall(T().translate([0, -1, 0]).rotate([1, 0, 0], -90), [0.8, 0.8, 0.8]),
        "ceiling": _wall(T().translate([0, 1, 0]).rotate([1, 0, 0], 90), [0.8, 0.8, 0.8]),
        "left": _wall(T().translate([-1, 0, 0]).rotate([0, 1, 0], 90), [0.8, 0.1, 0.1]),
        "right": _wall(T().translate([1, 0, 0]).rotate([0, 1, 0], -90), [0.1, 0.8, 0.1]),
    })


def _reference(scene, seeds):
    passes = [np.array(mi.render(scene, seed=int(s), spp=SPP), dtype=np.float64) for s in seeds]
    return metrics.mean_and_variance_of_mean(np.stack(passes))


@pytest.fixture(scope="module")
def two_references():
    _set_variant()
    scene = _scene()
    start = time.perf_counter()
    a = _reference(scene, range(0, K))
    b = _reference(scene, range(1000, 1000 + K))
    return a, b, time.perf_counter() - start


@pytest.mark.slow
def test_rmse_floor_predicts_independent_renders(two_references):
    (a_mean, a_var), (b_mean, b_var), _ = two_references
    predicted = metrics.noise_floor("rmse", a_mean, a_var, test_variance=b_var)
    actual = metrics.rmse(a_mean, b_mean)
    print(f"rmse predicted {predicted:.6g} actual {actual:.6g} ratio {actual / predicted:.4f}")
    assert predicted > 0
    assert actual == pytest.approx(predicted, rel=BAND)
    # The floor of one reference alone is the sum's share: half of the MSE, by symmetry of A and B.
    floor_a = metrics.noise_floor("mse", a_mean, a_var)
    floor_b = metrics.noise_floor("mse", b_mean, b_var)
    assert actual ** 2 == pytest.approx(floor_a + floor_b, rel=BAND)


@pytest.mark.slow
def test_relmse_floor_predicts_independent_renders(two_references):
    (a_mean, a_var), (b_mean, b_var), _ = two_references
    predicted = metrics.noise_floor("relmse", a_mean, a_var, test_variance=b_var)
    actual = metrics.relmse(a_mean, b_mean)
    print(f"relmse predicted {predicted:.6g} actual {actual:.6g} ratio {actual / predicted:.4f}")
    assert predicted > 0
    assert actual == pytest.approx(predicted, rel=BAND)
