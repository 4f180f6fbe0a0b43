"""Every stored variance predicts the scatter between two seeds, through ``ssgi reference``.

A reference stores per layer the mean of K independent passes and the variance *of that mean*
(sample variance across passes / K). Two references of one request with different seeds, a and
b, are independent estimates of the same mean, so per pixel-channel
``E[(a - b)**2] = Var(a) + Var(b)``, which the stored ``va + vb`` estimates without bias. The
ratio ``R = sum (a - b)**2 / sum (va + vb)`` over a layer is therefore 1 in expectation. A
variance stored per sample instead of per mean gives R = 1/K; passes that share random numbers
give R > 1 (the stored variance misses what they share); two seeds that share them give R < 1;
an aggregate layer whose variance were summed from its parts (the parts of one sample are
correlated: a sample lands in exactly one part) gives R < 1 wherever parts share pixels
(R = 0.42-0.73 on hard-degenerate's glossy aggregates, where one lobe's light is smooth; on the
diffuse scenes that covariance is small next to the parts' own variance).

How sharp the check is. Pixels are independent (box filter) but a pixel's R, G and B come from
the same paths, so the unit is a pixel: d_p = sum_c (a - b)**2, s_p = sum_c (va + vb). For
Gaussian noise d_p / E[d_p] has relative variance <= 2 (chi-square, one degree of freedom; less
where the channels are partly independent) and s_p about 1 / (K - 1) (two estimates of K - 1
degrees of freedom each), so over pixels of unequal noise R has a relative standard deviation of

    sqrt((2 + 1 / (K - 1)) / N_eff),   N_eff = (sum_p s_p)**2 / sum_p s_p**2,

N_eff being the number of equally noisy pixels that would carry the same information. The band
0.8..1.25 is +-0.223 in log; a layer is judged where that is at least 4 such standard
deviations: N_eff >= MIN_NEFF = 700, relative std <= 0.055. Heavy tails (a point light near a
wall, a firefly) do not make this flaky: a lone outlier x in one pass adds (x/K)**2 to both
(a - b)**2 and va, moving numerator and denominator together. Measured while choosing the
cases, over 16 seed pairs (hard-degenerate, 128x128, 64 spp): the pairs' R scatter by 0.6-1.3x
the formula (it ignores kurtosis) around a mean of 1.00-1.01 for every indirect1 layer; the
variance across 16-32 seeds over the mean stored variance is 0.99-1.03 for indirect1
(far-wall, hard-degenerate), direct (cornell, mirror-floor, normal-mapped) and full
(mirror-floor).

Cases. The ``area`` footprint (a pixel-centre reference runs the same passes and seeds and
differs only in its camera rays, so its variance is the same estimator; but there a single
delta light's direct light is all but exact (the centre square's spread only), next to no
variance to judge; tests/groundtruth/test_analytic.py checks centre references against closed
forms with their stored variance). Built-in scenes at
RES x RES, SPP samples in K = 8 passes (20-40 s for all renders on
two cores, the upper end when Dr.Jit compiles its kernels afresh); the radius (``--radius``,
part of the key) is chosen so that each of the twelve elementary indirect1 parts has
N_eff >= MIN_NEFF in at least one case: cornell at r=1 (diffuse
offscreen and hidden, near and far), corner-bleed at r=1 (diffuse visible near), glossy-ramp
at r=4 (glossy visible near, hidden near and far, offscreen far), hard-degenerate at r=3
(glossy offscreen near, visible far). furnace is the only built-in scene whose ``direct`` is
noisy on every pixel (a point light's direct light varies only across edges and shadow edges:
N_eff ~60-470 at this size), and its indirect1 is exactly zero (every bounce escapes). A layer
with too little energy in a case to judge it is listed with its N_eff, never passed silently;
a layer with no variance at all must carry no light at all, in both seeds.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass

import numpy as np
import pytest
from click.testing import CliRunner

from groundtruth import layers
from groundtruth.reference import get_reference
from groundtruth.render import DEFAULT_PASSES
from scenes import load

RES, SPP = 128, 64
#: 0 is the seed every product call uses unless told otherwise, so its entries are checked.
SEEDS = (0, 1)
BAND = (0.8, 1.25)
MIN_NEFF = 700
K = DEFAULT_PASSES


@dataclass(frozen=True)
class Case:
    scene: str
    radius: float | None = None

    @property
    def label(self) -> str:
        return self.scene + (f"@r={self.radius:g}" if self.radius is not None else "")


CASES = (Case("cornell", 1.0), Case("corner-bleed", 1.0), Case("glossy-ramp", 4.0),
         Case("hard-degenerate", 3.0), Case("furnace"))
#: Layers no affordable case gives the signal to judge: env's off-screen and hidden occluder
#: parts. env-interior at r = 3 (walls behind the camera, furniture behind furniture) reached
#: N_eff 268 and 431 of the MIN_NEFF 700 at this test's 64 spp, for 25 s more. Their algebra is
#: exact and tested per pixel (tests/groundtruth/test_env_component.py: visible.near = near -
#: offscreen - hidden), and they share the estimator and statistics of the judged env layers.
NOT_JUDGED = {("env", "env.diffuse.offscreen.near"), ("env", "env.diffuse.hidden.near")}


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """{(case label, component, seed): Reference}: rendered by ``ssgi reference --component
    all``, then read back from the cache by the library's own lookup of the same request."""
    from ssgi import cli

    cache = tmp_path_factory.mktemp("variance-cache")
    runner = CliRunner()
    found = {}
    start = time.perf_counter()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SSGI_CACHE_DIR", str(cache))
        for case in CASES:
            loaded = load(case.scene, resolution=(RES, RES))
            params = None if case.radius is None else {"radius": case.radius}
            radius = [] if case.radius is None else ["--radius", str(case.radius)]
            for seed in SEEDS:
                result = runner.invoke(cli, ["reference", case.scene, "--res", str(RES),
                                             "--spp", str(SPP), "--seed", str(seed), "--json",
                                             "--footprint", "area", *radius])
                assert result.exit_code == 0, (case, seed, result.output, result.exception)
                summaries = json.loads(result.stdout)["references"]
                lit_by_env = bool(loaded.data.emitters_of("constant", "envmap"))
                assert [s["component"] for s in summaries] == [
                    c for c in layers.COMPONENTS if c != "env" or lit_by_env]
                for s in summaries:
                    assert s["cache"] == "miss" and s["seed"] == seed, s
                    # Judge what the cache stores (float32, channel layout, header), not the
                    # render still in memory: a hit on the CLI's own entry.
                    ref = get_reference(loaded, s["component"], spp=SPP, seed=seed,
                                        method_params=params, footprint="area")
                    assert ref.cache_hit and str(ref.path) == s["path"], (s, ref.path)
                    assert ref.meta["seed"] == seed and ref.meta["passes"] == K
                    found[case.label, s["component"], seed] = ref
    print(f"\n{len(CASES)} scenes x {len(layers.COMPONENTS)} components x {len(SEEDS)} seeds "
          f"at {RES}x{RES}, {SPP} spp: {time.perf_counter() - start:.1f} s")
    return found


@dataclass
class Verdict:
    case: str
    component: str
    layer: str
    kind: str  # "judged", "zero" or "too little signal"
    ratio: float = float("nan")
    n_eff: float = 0.0

    @property
    def rel_std(self) -> float:
        return float(np.sqrt((2 + 1 / (K - 1)) / self.n_eff)) if self.n_eff else float("inf")

    def line(self) -> str:
        return (f"{self.case:20s} {self.component:9s} {self.layer:34s} {self.kind:17s} "
                f"R={self.ratio:6.3f} N_eff={self.n_eff:7.0f} rel.std={self.rel_std:.3f}")


def _verdict(case: str, component: str, name: str, a, b) -> Verdict:
    ma, mb = (r.layer(name).astype(np.float64) for r in (a, b))
    va, vb = (r.variance(name).astype(np.float64) for r in (a, b))
    assert np.all(va >= 0) and np.all(vb >= 0), (case, name)
    d = ((ma - mb) ** 2).sum(axis=2)
    s = (va + vb).sum(axis=2)
    if s.sum() == 0:
        # Passes that all reused one seed would also store zero variance: only a layer that
        # carries no light at all may, so it must be exactly zero in both seeds.
        # (indirect1's and env's parts can be: a convex sphere sends no bounce, hides no
        # occluder)
        assert component in ("indirect1", "env"), f"{case} {component}: no variance in a lit image"
        assert not ma.any() and not mb.any(), f"{case} {name}: light without variance"
        return Verdict(case, component, name, "zero")
    n_eff = float(s.sum() ** 2 / (s ** 2).sum())
    kind = "judged" if n_eff >= MIN_NEFF else "too little signal"
    return Verdict(case, component, name, kind, float(d.sum() / s.sum()), n_eff)


@pytest.fixture(scope="module")
def verdicts(references):
    out = []
    for case in CASES:
        for component in layers.COMPONENTS:
            if (case.label, component, SEEDS[0]) not in references:
                continue  # env: the scene has no environment to split
            a, b = (references[case.label, component, seed] for seed in SEEDS)
            assert a.path != b.path  # the seed is part of the key
            for name in layers.layer_names(component):
                out.append(_verdict(case.label, component, name, a, b))
    print("\n" + "\n".join(v.line() for v in out))
    return out


@pytest.mark.slow
def test_stored_variance_predicts_the_seed_to_seed_scatter(verdicts):
    bad = [v.line() for v in verdicts
           if v.kind == "judged" and not BAND[0] <= v.ratio <= BAND[1]]
    assert not bad, "stored variance disagrees with the seed-to-seed scatter:\n" + "\n".join(bad)


@pytest.mark.slow
def test_every_layer_of_every_component_is_judged_somewhere(verdicts):
    judged = {(v.component, v.layer) for v in verdicts if v.kind == "judged"}
    every = {(c, n) for c in layers.COMPONENTS for n in layers.layer_names(c)} - NOT_JUDGED
    missing = sorted(every - judged)
    report = "\n".join(v.line() for v in verdicts if (v.component, v.layer) in set(missing))
    assert not missing, f"never judged (choose cases where they carry light): {missing}\n{report}"


@pytest.mark.slow
def test_furnace_has_no_indirect_light_at_all(verdicts):
    """Every bounce off the convex sphere escapes, so all its indirect1 layers take the zero path."""
    furnace = [v for v in verdicts if v.case == "furnace" and v.component == "indirect1"]
    assert len(furnace) == len(layers.indirect1_names())
    assert all(v.kind == "zero" for v in furnace), [v.line() for v in furnace]
