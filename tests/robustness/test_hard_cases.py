"""Hard cases: every applicable method of every hard-case scene (and the built-in ``grazing``),
odd film sizes and the roughness limits, each against its real Mitsuba reference.

Each comparison must be finite everywhere (the pipeline raises NonFiniteError on any NaN/Inf
frame texture under pytest; the compared arrays and the metrics are checked again here) and
its error *sane*:

* every method: RMSE <= RMS(reference) + 3 noise floors. An output anywhere between black and
  twice the reference at every pixel stays inside it (|out - ref| <= ref), so only an estimate
  that is wrong by more than the signal itself fails: blown-up samples at the near plane,
  1/0 in a GGX lobe of alpha 0, energy from a black or zero-area surface.
* ``direct`` (the parity check): RMSE <= 0.15 RMS(reference) + 3 noise floors. The two
  renderers share triangles, camera and BSDF formulas; what is left is silhouette and
  shadow-map aliasing (a few per cent of the signal at 64x64, measured below 5 %).

The first bound is passed by a black output by construction, so each case must also beat the
method switched off (a black output; for SSAO an occlusion of 1 everywhere), measured by the
report's own broken outputs (``reports.nulls``): against its target (the visible layer for the
GI methods, the reference otherwise), the method's error with the reference noise taken out,
sqrt(max(MSE - floor^2, 0)), must be at most ``BEAT_OFF`` of the switched-off output's. The
reference noise adds floor^2 to both MSEs; without taking it out, 16 spp would let the noise
alone pass a black output.
"""
from __future__ import annotations

import numpy as np
import pytest

from reports.compare import compare
from scenes.registry import SCENES

from .conftest import SPP

HARD = [s for s in SCENES if "hard-case" in s.tags]
CASES = [(s.name, m, None) for s in HARD for m in s.methods] + [
    ("grazing", m, (64, 64)) for m in ("direct", "ssr-linear", "ssr-hiz")]
DIRECT_SHARE = 0.15
#: Measured at 16 spp, the worst ratio is 0.66 (grazing SSR at 64x64, against its visible layer);
#: every direct pass is below 0.1, SSAO below 0.55. 0.8 fails an output whose error is
#: within 20 % of doing nothing.
BEAT_OFF = 0.8
#: Cases a screen-space method is known to fail, with the ratio it is known to stay above
#: (16 spp, pixel-centre references). Recorded as they are: if one improves, its line must go.
#: - hard-depth-range SSDO gathers 0.9 % of the one-bounce light; against its visible near
#:   layer it is no better than black (0.96-0.97).
#: - hard-depth-range SSAO: one row of pixels sees the floor 0.01 under a floating panel, fully
#:   occluded at the pixel centre (AO ~0.1) and open to SSAO, which cannot see the panel's
#:   underside; those pixels hold most of its error (0.88).
#: - hard-depth-range GTAO: the same row as SSAO's (0.88); ray-traced SSGI gathers 6 % of the
#:   one-bounce light there, no better than black against its visible layer (0.97).
NO_BETTER_THAN_OFF = {("hard-depth-range", "ssdo"): 0.9, ("hard-depth-range", "ssao"): 0.8,
                      ("hard-depth-range", "gtao"): 0.8, ("hard-depth-range", "ssgi"): 0.9}
#: HDR-FLIP costs ~1.5 s per call at 64x64 (value plus four noise-floor draws); it runs on the
#: case where its fixed exposure range is itself the hard part (the 1e4 light).
FAST_METRICS = ("rmse", "relmse", "ssim", "mean_bias")
WITH_FLIP = {"hard-albedo"}


def _metric(rec: dict, name: str):
    m = next(m for m in rec["metrics"] if m["name"] == name)
    return m["value"], m["noise_floor"]


def check_sane(cmp, *, direct_share: float | None = None, bounded: bool = True) -> dict:
    """The finiteness and error bounds of the module docstring; returns the figures."""
    rec = cmp.record
    for name, arr in (("output", cmp.output), ("reference", cmp.reference),
                      ("variance", cmp.reference_variance)):
        bad = int((~np.isfinite(arr)).sum())
        assert bad == 0, f"{rec['scene']} {rec['method']}: {bad} non-finite {name} values"
    assert (cmp.reference_variance >= 0).all()
    for m in rec["metrics"] + (rec["visible"]["metrics"] if rec.get("visible") else []):
        assert np.isfinite(m["value"]), m
    rmse, floor = _metric(rec, "rmse")
    signal = float(np.sqrt(np.mean(np.square(cmp.reference, dtype=np.float64))))
    limit = signal + 3 * floor
    if rec["method"] == "direct" and direct_share is not None:
        limit = direct_share * signal + 3 * floor
    figures = {"rmse": rmse, "floor": floor, "signal": signal, "limit": limit}
    assert rmse <= limit or not bounded, (rec["scene"], rec["method"], figures)
    return figures


def check_visible(cmp, cache_dir) -> dict:
    """RMSE against the visible layer <= RMS(visible layer) + 3 of its noise floors."""
    from groundtruth import exr
    from groundtruth.reference import META_FIELDS

    rec = cmp.record
    means, _, _ = exr.read(cache_dir / "references" / f"{rec['reference']['key']}.exr",
                           META_FIELDS)
    visible = means[rec["visible"]["layer"]].astype(np.float64)
    assert np.isfinite(visible).all()
    rmse, floor = _metric(rec["visible"], "rmse")
    signal = float(np.sqrt(np.mean(np.square(visible))))
    assert rmse <= signal + 3 * floor, (rec["scene"], rec["method"], rmse, signal, floor)
    return {"rmse_visible": rmse, "signal_visible": signal}


def beats_off(rec: dict) -> float:
    """The method's noise-corrected RMSE over the switched-off output's, against its target."""
    target = "visible" if rec.get("visible") else "reference"
    mine = next(m for m in (rec["visible"] if target == "visible" else rec)["metrics"]
                if m["name"] == "rmse")
    floor2 = (mine["noise_floor"] or 0.0) ** 2
    off = "off" if "off" in rec["nulls"] else "black"
    theirs = rec["nulls"][off][target]["rmse"]
    corrected = [np.sqrt(max(v * v - floor2, 0.0)) for v in (mine["value"], theirs)]
    assert corrected[1] > 0, f"{rec['scene']} {rec['method']}: off is within the noise of the truth"
    return float(corrected[0] / corrected[1])


@pytest.mark.parametrize("scene,method,res", CASES, ids=[f"{s}-{m}" for s, m, _ in CASES])
def test_hard_case_is_finite_and_sane(cache_dir, scene, method, res):
    names = FAST_METRICS + (("flip_hdr",) if scene in WITH_FLIP else ())
    # budget_footprint=False: the box-filtered reference only feeds the budget, not these bounds
    cmp = compare(scene, method, resolution=res, spp=SPP, cache_dir=cache_dir, repeats=1,
                  warmup=0, metric_names=names, budget_footprint=False)
    figures = check_sane(cmp, direct_share=DIRECT_SHARE)
    figures["beats_off"] = ratio = beats_off(cmp.record)
    if (scene, method) in NO_BETTER_THAN_OFF:
        assert ratio > NO_BETTER_THAN_OFF[(scene, method)], (scene, method, ratio)
    else:
        assert ratio <= BEAT_OFF, (scene, method, figures)
    if cmp.record.get("visible"):  # the algorithm's own error, against what it could see
        figures.update(check_visible(cmp, cache_dir))
    print(f"{scene} {method}: " + ", ".join(f"{k} {v:.4g}" for k, v in figures.items()))


@pytest.mark.parametrize("alpha", ["0", "0.5", "1"])
@pytest.mark.parametrize("method", ["direct", "ssr-hiz"])
def test_roughness_limits(cache_dir, alpha, method):
    """hard-roughness's right panel at alpha exactly 0, 0.5 and exactly 1 (the left panel is
    always 0): finite, sane, and the SSR output changes with alpha (it is really used)."""
    cmp = compare("hard-roughness", method, scene_params={"alpha": alpha}, spp=SPP,
                  cache_dir=cache_dir, repeats=1, warmup=0, metric_names=FAST_METRICS,
                  budget_footprint=False)
    check_sane(cmp, direct_share=DIRECT_SHARE)
    assert beats_off(cmp.record) <= BEAT_OFF
    _ROUGH_OUTPUTS[(method, alpha)] = cmp.output
    _RECORDS.append(cmp.record)


_ROUGH_OUTPUTS: dict = {}
_RECORDS: list = []


def test_a_switched_off_or_black_output_fails_the_bound():
    """The bound's own check: a record whose output *is* the switched-off one scores 1."""
    import copy

    if not _RECORDS:
        pytest.skip("needs test_roughness_limits in the same run")
    for rec in _RECORDS:
        off = copy.deepcopy(rec)
        target = "visible" if off.get("visible") else "reference"
        mets = off["visible"]["metrics"] if target == "visible" else off["metrics"]
        rmse = next(m for m in mets if m["name"] == "rmse")
        rmse["value"] = off["nulls"]["black"][target]["rmse"]
        assert beats_off(off) == pytest.approx(1.0) and beats_off(off) > BEAT_OFF


def test_roughness_changes_the_reflection():
    got = {a for (m, a) in _ROUGH_OUTPUTS if m == "ssr-hiz"}
    if got != {"0", "1"} and not {"0", "1"} <= got:
        pytest.skip("needs test_roughness_limits in the same run")
    a0, a1 = _ROUGH_OUTPUTS[("ssr-hiz", "0")], _ROUGH_OUTPUTS[("ssr-hiz", "1")]
    assert np.abs(a0 - a1).max() > 1e-3


ODD_SIZES = [(317, 211), (1, 64), (64, 1)]
ODD_METHODS = [("mirror-floor", "direct"), ("mirror-floor", "ssr-hiz"),
               ("mirror-floor", "ssr-linear"), ("cornell", "ssao"), ("cornell", "ssdo")]


@pytest.mark.parametrize("size", ODD_SIZES, ids=[f"{w}x{h}" for w, h in ODD_SIZES])
@pytest.mark.parametrize("scene,method", ODD_METHODS, ids=[f"{s}-{m}" for s, m in ODD_METHODS])
def test_odd_resolution(cache_dir, scene, method, size):
    """Non-power-of-two and one-pixel films: the min-Z pyramid of odd sizes, SSAO/SSDO kernels
    wider than the image. A 1-pixel-wide film has no SSIM window: that metric is recorded as
    undefined, the comparison still happens."""
    cmp = compare(scene, method, resolution=size, spp=8, cache_dir=cache_dir, repeats=1,
                  warmup=0, metric_names=FAST_METRICS, budget_footprint=False)
    assert cmp.output.shape[:2] == (size[1], size[0])
    if size[0] == 1:
        # One pixel wide with a horizontal field of view of 37-50 degrees: the vertical field
        # is ~176 degrees and one row spans up to tens of degrees. The rasterizer's centre
        # sample against Mitsuba's integral over such a pixel obeys no per-pixel bound (a
        # measured row: 0.081 against 0.002), so only finiteness is asserted here.
        check_sane(cmp, direct_share=None, bounded=False)
    else:
        check_sane(cmp, direct_share=None if min(size) == 1 else DIRECT_SHARE)
        if min(size) > 1:
            assert beats_off(cmp.record) <= BEAT_OFF, (scene, method, size)
    names = {m["name"] for m in cmp.record["metrics"]}
    if min(size) < 7:
        assert "ssim" not in names and "ssim" in cmp.record["undefined_metrics"]
    else:
        assert "ssim" in names and "undefined_metrics" not in cmp.record
