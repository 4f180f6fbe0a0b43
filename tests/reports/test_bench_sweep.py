"""``ssgi bench`` and ``ssgi sweep`` run end to end at small sizes; what they count is exact.

Timings are reported, never asserted; the tests check structure and deterministic counters.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from reports import bench, sweep
from tests.helpers import REPO, assert_bad_input, run_ssgi


@pytest.fixture(scope="module")
def cache_env(tmp_path_factory):
    return {"SSGI_CACHE_DIR": str(tmp_path_factory.mktemp("bench-cache"))}


def test_quick_bench_runs_and_its_fetch_counts_are_exact(tmp_path, cache_env):
    """At the films and variants asked for (a GPU run asks for 1920x1080 and cuda_ad_rgb:
    tools/gpu/device.sh); the fetch counts stay at the quick sizes, between which their growth
    is defined."""
    from reports.bench import QUICK_SIZES

    out = tmp_path / "bench.json"
    import drjit as dr

    # Not the default variants (llvm_ad_rgb, scalar_rgb): a --variant that were ignored shows.
    r = run_ssgi("bench", "--quick", "--repeats", "1", "--out", str(out), "--size", "48x32",
                 "--size", "40", "--variant", "scalar_rgb", "--variant", "cuda_ad_rgb",
                 env=cache_env)
    assert r.code == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["machine"]["gl_renderer"] and data["machine"]["cpu"]
    assert data["sizes"] == ["48x32", 40] and list(data["pass_times"]) == ["48x32", "40"]
    assert data["ssr_wall"]["size"] == data["ssdo_over_ssao"]["size"] == 40
    assert data["ssr_fetches"]["sizes"] == list(QUICK_SIZES)
    assert "per-pass median ms at 48x32" in r.stdout and "SSR wall at 40x40" in r.stdout
    per_pixel = set()
    for size, (w, h) in (("48x32", (48, 32)), ("40", (40, 40))):
        for method, row in data["pass_times"][size].items():
            assert row["total_ms"] > 0 and "gbuffer" in row["passes"], method
        # The ray-traced GI traces the same rays per pixel of cornell's closed box at any film:
        # its ray count is the film's pixels times that, so each film was the one asked for.
        rays = data["pass_times"][size]["ssgi"]["rays"]
        assert rays % (w * h) == 0, (size, rays)
        per_pixel.add(rays // (w * h))
    assert len(per_pixel) == 1 and per_pixel != {0}
    # Deterministic counters: the same call in this process gives the same numbers.
    from renderer.ssr_harness import stats

    f = data["ssr_fetches"]
    for size, row in f["per_size"].items():
        again = stats.fetch_stats(int(size), int(size), n_rays=row["rays"],
                                  min_length_px=row["min_length_px"])
        assert again["linear"] == row["linear"] and again["hiz"] == row["hiz"]
        assert row["hiz"] < row["linear"]
    ratio = data["ssdo_over_ssao"]
    assert ratio["rounds"] == 2 and ratio["ratios"]["repeats"] == 2 and ratio["ratio"] > 0
    rows = data["mitsuba_throughput"]
    assert list(rows) == ["scalar_rgb", "cuda_ad_rgb"]
    assert rows["scalar_rgb"]["samples_per_second"] > 0
    assert data["llvm_over_scalar"] is None and data["cuda_over_llvm"] is None  # no llvm row
    if not dr.has_backend(dr.JitBackend.CUDA):  # the bench goes on and says why
        assert "samples_per_second" not in rows["cuda_ad_rgb"] and rows["cuda_ad_rgb"]["error"]
        assert "Mitsuba cuda_ad_rgb: - samples/s (" in r.stdout
    for e in data["equal_error"]:
        assert e["rmse"] >= 0 and e["mitsuba_fit"]["s"] > 0


SIDES = f"--size: each side must be {bench.MIN_SIDE}..{bench.MAX_SIDE} pixels"


@pytest.mark.parametrize("args, fragment", [
    (["--size", "0x64"], f"{SIDES}; got '0x64'"),
    (["--size", str(bench.MIN_SIDE - 1)], f"{SIDES}; got '{bench.MIN_SIDE - 1}'"),
    (["--size", f"64x{bench.MAX_SIDE + 1}"], f"{SIDES}; got '64x{bench.MAX_SIDE + 1}'"),
    (["--size", "wide"], "--size: resolution must be N or WxH with whole numbers; got 'wide'"),
    (["--size", "64x64x2"], "--size: resolution must be N or WxH"),
    (["--size", "64", "--size", "64x64"], "--size names each measurement once; got '64x64' twice"),
    (["--variant", "cuda_rgb"], "--variant must be one of llvm_ad_rgb, cuda_ad_rgb, scalar_rgb; "
                                "got 'cuda_rgb'"),
    (["--variant", "scalar_rgb", "--variant", "scalar_rgb"],
     "--variant names each measurement once; got 'scalar_rgb' twice"),
])
def test_bench_sizes_and_variants_bad_input(tmp_path, args, fragment):
    out = tmp_path / "bench.json"
    r = run_ssgi("bench", "--quick", "--out", str(out), *args)
    assert_bad_input(r, fragment)
    assert not out.exists()


def test_sweep_grid_pareto_and_equal_error(cache_env):
    r = run_ssgi("sweep", "cornell", "--method", "ssao", "--param", "samples=4,16",
                 "--param", "steps=4,8", "--res", "32", "--spp", "32", "--repeats", "1", "--json",
                 env=cache_env)
    assert r.code == 0, r.stderr
    data = json.loads(r.stdout)
    assert len(data["points"]) == 4
    assert {tuple(sorted(p["setting"].items())) for p in data["points"]} == {
        (("samples", s), ("steps", t)) for s in ("4", "16") for t in ("4", "8")}
    assert any(p["pareto"] for p in data["points"])
    fit = data["mitsuba"][0]
    assert fit["s"] > 0 and fit["seconds_per_spp"] > 0
    for p in data["points"]:
        assert p["mitsuba_seconds"] > 0 and p["speedup"] > 0
    assert data["error_floor"] == min(p["rmse"] for p in data["points"])


def test_pareto_marks_exactly_the_undominated_points():
    pts = [{"seconds": 1, "rmse": 5}, {"seconds": 2, "rmse": 3}, {"seconds": 3, "rmse": 4},
           {"seconds": 4, "rmse": 1}, {"seconds": 2, "rmse": 3}]
    sweep.pareto(pts)
    assert [p["pareto"] for p in pts] == [True, True, False, True, True]


def test_equal_error_time_follows_the_fitted_error_law():
    fit = {"s": 0.2, "rate": 0.5, "seconds_per_spp": 0.01, "t0": 0.5, "time_law": "linear"}
    # RMSE 0.02 needs (0.2 / 0.02)^2 = 100 spp: 0.5 s + 100 * 0.01 s.
    assert sweep.equal_error_seconds(fit, 0.02) == pytest.approx(1.5)
    assert sweep.equal_error_seconds(fit, 0.0) is None
    # a sampler converging as 1 / spp needs (0.2 / 0.02)^1 = 10 spp
    assert sweep.equal_error_seconds({**fit, "rate": 1.0}, 0.02) == pytest.approx(0.6)


def test_the_proportional_law_is_never_below_a_time_measured_at_more_samples():
    """far-wall SSDO at 32x32: 2, 8 and 32 spp took 0.0324, 0.035 and 0.0216 s, so the law was
    proportional, and 2.6 spp read 0.0017 s (c * n) and a speed-up of 0.07 where a measured
    render of more samples had taken 0.0216 s; mirror-floor's SSR read 0.45 spp at 0.003 s."""
    points = [{"spp": 2, "seconds": 0.0324}, {"spp": 8, "seconds": 0.035},
              {"spp": 32, "seconds": 0.0216}]
    c = 0.0216 / 32
    fit = {"s": 0.05, "rate": 0.5, "seconds_per_spp": c, "t0": 0.0, "time_law": "proportional",
           "points": points}
    at = lambda n: sweep.equal_error_seconds(fit, 0.05 / n ** 0.5)  # noqa: E731 - error at n spp
    assert at(2.6) == pytest.approx(0.0216)  # the 8 and 32 spp renders: the least of them
    assert at(0.45) == pytest.approx(0.0216)  # at least one sample, and no fewer than measured
    assert at(100) == pytest.approx(c * 100)  # beyond the largest: c * n overstates (t0 >= 0)
    assert at(32) == pytest.approx(0.0216)
    times = [at(n) for n in np.geomspace(0.1, 1000, 60)]
    assert all(t >= min(p["seconds"] for p in points) - 1e-15 for t in times)
    # the linear law's line holds where it was fitted, and a render has one sample at least
    line = {**fit, "time_law": "linear", "seconds_per_spp": 0.001, "t0": 0.02}
    assert sweep.equal_error_seconds(line, 0.05 / 0.45 ** 0.5) == pytest.approx(0.021)


def test_the_time_law_never_gives_samples_for_free():
    spp = np.array([2.0, 8.0, 32.0])
    # times that grow with the samples: their line
    c, t0, law = sweep.time_law(spp, 0.01 + 0.002 * spp)
    assert law == "linear" and c == pytest.approx(0.002) and t0 == pytest.approx(0.01)
    # launches dominate and the times fall with spp (as at 32x32): a negative slope had been
    # clamped to 1e-12 s a sample; the point of most samples bounds the cost per sample
    c, t0, law = sweep.time_law(spp, np.array([0.047, 0.040, 0.038]))
    assert law == "proportional" and c == pytest.approx(0.038 / 32) and t0 == 0.0
    # a line through a negative intercept is no cost model either
    c, t0, law = sweep.time_law(spp, np.array([0.001, 0.010, 0.040]) - 0.002)
    assert law == "proportional" and c == pytest.approx(0.038 / 32)
    # flat times: a slope of rounding (equal times) or of noise is no per-sample cost
    for flat in ([0.02, 0.02, 0.02], [0.047, 0.040, 0.0471]):
        c, t0, law = sweep.time_law(spp, np.array(flat))
        assert law == "proportional" and c == pytest.approx(flat[-1] / 32), flat
    c, t0, law = sweep.time_law(np.array([2.0, 4.0]), np.array([0.03, 0.03]))  # bench --quick's
    assert law == "proportional" and c == pytest.approx(0.03 / 4)


def test_every_timed_fit_point_follows_an_untimed_render_of_its_sample_count(monkeypatch):
    # Dr.Jit compiles a kernel per sample count: one warm-up at 2 spp left the 8 and 32 spp
    # points timing their compilation with an empty kernel cache (speed-ups of 23-35, not 0.4)
    import scenes
    from groundtruth import render as gt

    loaded = scenes.load("ao-corner", resolution=(8, 8))
    real, calls = gt.render, []

    def recorded(ld, s, *args, **kwargs):
        calls.append((s.spp, s.seed))
        return real(ld, s, *args, **kwargs)

    monkeypatch.setattr(gt, "render", recorded)
    monkeypatch.setattr(sweep, "_FITS", {})
    reference = np.zeros((8, 8, 3), np.float32)
    fit = sweep.mitsuba_fit(loaded, "ssao", reference, 0.0, {}, footprint="centre")
    counts = [p["spp"] for p in fit["points"]]
    assert [c[0] for c in calls] == [n for n in counts for _ in (0, 1)]  # warm-up, then timed
    assert len({c[1] for c in calls}) == len(calls)  # every render its own seed
    # the timed one second: its seed is the fit's own (the warm-ups' are below them)
    assert [calls[2 * i + 1][1] for i in range(len(counts))] == \
        [sweep.MITSUBA_SEED0 + i for i in range(len(counts))]
    assert fit["time_law"] in ("linear", "proportional") and fit["seconds_per_spp"] > 0
    # GTAO is judged against the same layer of the same reference: the same fit, no render
    # (the bench had fitted each method anew: SSR's two tracers, one RMSE, got 0.0104 and
    # 0.0245 s of Mitsuba from two timings of the same renders)
    made = len(calls)
    assert sweep.mitsuba_fit(loaded, "gtao", reference, 0.0, {}, footprint="centre") == fit
    assert len(calls) == made
    sweep.mitsuba_fit(loaded, "gtao", reference + 0.5, 0.0, {}, footprint="centre")
    assert len(calls) == 2 * made  # another reference image is another fit


def test_the_error_law_recovers_its_rate_and_keeps_it_in_range():
    spp = np.array([2.0, 8.0, 32.0])
    for rate in (0.5, 0.8):
        s, r = sweep.error_law(spp, 0.3 * spp ** -rate)
        assert (s, r) == (pytest.approx(0.3), pytest.approx(rate))
    assert sweep.error_law(spp, np.array([0.1, 0.1, 0.1]))[1] == sweep.RATE_RANGE[0]
    assert sweep.error_law(spp, np.array([0.0, 0.05, 0.0])) == (pytest.approx(0.05 * 8 ** 0.5),
                                                                 sweep.INDEPENDENT_RATE)


@pytest.mark.parametrize("args, fragment", [
    (("--param", "samples"), "NAME=V1,V2"),
    (("--param", "samples=4", "--param", "samples=8"), "given twice"),
    ((), "at least one --param"),
    (("--param", "nosuch=1,2"), "nosuch"),
    (("--param", "radius=0.2,0.20"), "the value '0.20' repeats '0.2'"),
    (("--param", "samples=4,8,4"), "the value '4' repeats '4'"),
    # a setting of a pass SSAO's ao does not read: identical points, a "best" by timing noise
    (("--param", "pcf_radius=0.5,4"), "pcf_radius is a setting of direct, which ssao's "
                                      "output 'ao' does not read"),
    # one setting by two names: both points had rendered samples = 8
    (("--param", "samples=4,32", "--param", "ssao.samples=8"),
     "--param ssao.samples and --param samples both set ssao.samples"),
    (("--param", "scene.nope=1,2"), "the scene declares no <default name=\"nope\">"),
    # one scene parameter by two names: both points had rendered spp = 16
    (("--param", "spp=4,8", "--param", "scene.spp=16"),
     "--param scene.spp and --param spp both set the scene's spp"),
    # --param's value had rendered while the record kept --scene-set's
    (("--scene-set", "spp=16", "--param", "spp=4,8"),
     "--param spp sets the scene's spp, which --scene-set gives too (spp=16); give it once"),
])
def test_sweep_bad_input(args, fragment, cache_env):
    assert_bad_input(run_ssgi("sweep", "cornell", "--method", "ssao", "--res", "16", *args,
                              env=cache_env), fragment)


def test_sweep_values_that_parse_the_same_are_one_point(cache_env):
    assert_bad_input(run_ssgi("sweep", "mirror-floor", "--method", "ssr-hiz", "--res", "16",
                              "--param", "infinite_thickness=true,1", env=cache_env),
                     "--param infinite_thickness: the value '1' is 'true' again")


def test_a_name_both_scene_default_and_setting_is_refused_and_scene_dot_picks_the_scene(
        tmp_path, cache_env):
    """cornell's sampler default renamed ``samples``: a sweep of ``samples`` had swept the scene's
    sampler while SSAO rendered 16 samples at every point."""
    text = (REPO / "scenes" / "builtin" / "cornell.xml").read_text()
    assert 'name="spp"' in text and "$spp" in text
    xml = tmp_path / "cornell_s.xml"
    xml.write_text(text.replace('name="spp"', 'name="samples"').replace("$spp", "$samples"))
    for asset in (REPO / "scenes" / "builtin").iterdir():
        if asset.is_dir():
            (tmp_path / asset.name).symlink_to(asset)
    assert_bad_input(run_ssgi("sweep", str(xml), "--method", "ssao", "--res", "16",
                              "--param", "samples=4,32", env=cache_env),
                     "--param samples is both a <default> of the scene and a setting of ssao; "
                     "write scene.samples for the scene's, PASS.samples for the method's")
    r = run_ssgi("sweep", str(xml), "--method", "ssao", "--res", "16", "--spp", "8",
                 "--param", "ssao.samples=4,32", "--repeats", "1", "--no-mitsuba", "--json",
                 env=cache_env)
    assert r.code == 0, r.stderr
    data = json.loads(r.stdout)
    assert [p["settings"]["ssao"]["samples"] for p in data["points"]] == [4, 32]
    assert not data["identical_outputs"]


def test_points_that_render_the_same_image_are_named(cache_env):
    """ssr-hiz traces one ray per mirror pixel whatever ``rays`` is: on mirror-floor every point
    is the same image, and the sweep says so instead of naming a best setting."""
    r = run_ssgi("sweep", "mirror-floor", "--method", "ssr-hiz", "--res", "16", "--spp", "8",
                 "--param", "rays=1,4", "--repeats", "1", "--no-mitsuba", env=cache_env)
    assert r.code == 0, r.stderr
    assert "(the same image as rays=1)" in r.stdout
    assert "every point rendered the same image" in r.stdout
    assert "error floor" not in r.stdout
    data = json.loads(run_ssgi("sweep", "mirror-floor", "--method", "ssr-hiz", "--res", "16",
                               "--spp", "8", "--param", "rays=1,4", "--repeats", "1",
                               "--no-mitsuba", "--json", env=cache_env).stdout)
    assert data["identical_outputs"] and data["error_floor_setting"] is None  # had named one


def test_radii_that_leave_the_compared_layer_as_it_is_share_one_mitsuba_fit(cache_env):
    """SSDO is judged against indirect1.diffuse, which no radius changes: a sweep of the radius
    had fitted Mitsuba once per value from the same renders, and the two fits' times differed by
    their noise alone (speed-ups 0.29 and 0.69 for RMSE* 0.119 and 0.114)."""
    r = run_ssgi("sweep", "cornell", "--method", "ssdo", "--param", "radius=0.25,0.5", "--res",
                 "16", "--spp", "16", "--repeats", "1", "--json", env=cache_env)
    assert r.code == 0, r.stderr
    data = json.loads(r.stdout)
    assert len(data["mitsuba"]) == 1 and data["mitsuba"][0]["radii"] == [0.25, 0.5]
    fit = data["mitsuba"][0]
    for p in data["points"]:
        assert p["mitsuba_seconds"] == pytest.approx(sweep.equal_error_seconds(fit, p["rmse"]))


def test_a_user_method_is_named_by_its_name(cache_env):
    folder = REPO / "tests" / "reports" / "user_method"
    r = run_ssgi("sweep", "ao-corner", "--method", str(folder), "--res", "16", "--spp", "8",
                 "--param", "samples=4,16", "--repeats", "1", "--no-mitsuba", "--json",
                 env=cache_env)
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["method"] == "my-ao"
