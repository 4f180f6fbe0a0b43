"""Ray-traced screen-space GI (``ssgi``): its rays are counted exactly, its estimate converges to
the screen-bound layer (the same sender model), and it is deterministic.

ao-corner's two planes are an exact depth shell (no ray passes behind a surface), so what
separates SSGI from the screen-bound layer there is mostly its own Monte Carlo noise, which
falls as 1 / sqrt(rays); by 2.8 noise floors, some does not.
"""
from __future__ import annotations

import numpy as np
import pytest

from renderer.pipeline import Renderer, render
from tests.helpers import residual_beyond_noise


@pytest.fixture(scope="module")
def corner(loaded):
    return loaded("ao-corner", 128)


def test_every_diffuse_pixel_traces_its_rays_and_counts_its_fetches(ctx, corner):
    rd = Renderer(corner.data)
    out = rd.render("ssgi", {"rays": 3}).outputs
    normal = rd.frame().read("normal")
    material = rd.frame().read("material")
    traced, fetches, hit = out["traced"][..., 0], out["iterations"][..., 0], out["hit_mask"][..., 0]
    shaded = (normal[..., 3] > 0.5) & (material[..., 2] < 0.5)  # both planes are diffuse
    assert shaded.sum() > 1000
    assert (traced[shaded] == 3).all() and (traced[~shaded] == 0).all()
    assert np.array_equal(fetches, np.round(fetches)) and (fetches[~shaded] == 0).all()
    # A ray that leaves the frame before its first cell fetches nothing; on average the walk
    # reads several depths per ray. Hits are a fraction of the traced rays.
    assert fetches.min() >= 0.0 and fetches[shaded].sum() > 3 * traced[shaded].sum()
    assert hit.min() >= 0.0 and hit.max() <= 1.0 and 0.0 < hit[shaded].mean() < 1.0


def test_infinite_thickness_hits_at_least_as_often(ctx, loaded):
    data = loaded("cornell", 64).data
    thin = render(data, "ssgi", {"thickness": 0.01, "blur": 0}).outputs["hit_mask"]
    inf = render(data, "ssgi", {"infinite_thickness": True, "blur": 0}).outputs["hit_mask"]
    # Per pixel the first cell hit can change (and then fail the sender's facing test), so the
    # claim is over the image: more of the rays find a sender.
    assert float(inf.mean()) > float(thin.mean())


#: Columns at each side of the frame left out of the inner part's bound; the whole frame has
#: its own, and the outermost columns are measured on their own. Before setup.glsl moved an
#: origin off the film to where its ray enters, the start offset (2 pixel footprints along the
#: normal) put the outermost column's origins just outside it and most of their walks ended at
#: once (that column got 0.011 of the screen-bound layer's 0.029 at 256 rays, and the whole
#: frame's residual was 5.7 floors).
EDGE_BAND = 8


def test_the_algorithm_term_falls_with_the_rays_towards_the_noise_floor(corner):
    """Through the product's budget: the RMSE against the screen-bound layer at 4, 64, 256 and
    1024 rays (measured 0.0413, 0.0102, 0.0053, 0.0028; floor 0.00038). From 64 to 256 rays
    pure noise would halve; it falls by 1.95x. The part that more rays would not remove
    (extrapolated from 256 and 1024 rays) is 2.8 floors over the whole frame and 2.1 away from
    its sides (EDGE_BAND); bounds 3.5 and 3. The outermost columns get 0.935 and 0.939 of the
    screen-bound layer at 256 rays; bound 0.9 (an origin the start offset pushes off the film is
    traced from where its ray enters it)."""
    import metrics
    from reports.compare import compare
    from groundtruth.reference import get_reference

    screen = None

    def algorithm(rays):
        nonlocal screen
        c = compare(None, "ssgi", loaded=corner, settings={"rays": rays, "blur": 0},
                    repeats=1, warmup=0, metric_names=("rmse",), null_outputs=False,
                    budget_footprint=False)
        whole = next(m for m in c.record["budget"]["algorithm_metrics"] if m["name"] == "rmse")
        if screen is None:
            ref = get_reference(corner, "indirect1", footprint="centre")
            layer = c.record["budget"]["screen_layer"]
            screen = ref.layer(layer), ref.variance(layer)
        inside = np.zeros(c.output.shape[:2], bool)
        inside[:, EDGE_BAND:-EDGE_BAND] = True
        part = metrics.evaluate(*screen, c.output, metrics=("rmse",), mask=inside)[0]
        sides = [float(c.output[:, col].mean() / screen[0][:, col].mean()) for col in (0, -1)]
        return whole["value"], part.value, whole["noise_floor"], part.noise_floor, sides

    few = algorithm(4)[0]
    some = algorithm(64)[0]
    many, many_inside, floor, floor_inside, sides = algorithm(256)
    most, most_inside = algorithm(1024)[:2]
    assert few > some > many > most
    assert some / many > 1.5
    assert residual_beyond_noise(many, 256, most, 1024) <= 3.5 * floor, (many, most, floor)
    assert residual_beyond_noise(many_inside, 256, most_inside, 1024) <= 3.0 * floor_inside, \
        (many_inside, most_inside, floor_inside)
    assert min(sides) >= 0.9, sides


def test_ssgi_is_deterministic_seeded_and_finite(ctx, loaded):
    data = loaded("cornell", 64).data
    a = render(data, "ssgi").outputs["indirect_diffuse"]
    assert np.array_equal(a, render(data, "ssgi").outputs["indirect_diffuse"])
    assert not np.array_equal(a, render(data, "ssgi", {"seed": 5}).outputs["indirect_diffuse"])
    assert np.isfinite(a).all() and a.min() >= 0.0


def test_the_walk_over_children_bounds_gives_the_same_image_with_fewer_fetches(ctx, loaded):
    """pyramid = "quads" (SSR's walk over the children bounds): the same hits, so every output
    but the fetch counts is the RG32F walk's to the bit; on cornell's diffuse rays it reads
    fewer depths in all (a texel answers for 4 cells)."""
    rd = Renderer(loaded("cornell", 96).data)
    out = {p: rd.render("ssgi", {"pyramid": p, "rays": 2}).outputs for p in ("rg", "quads")}
    for name in ("indirect_diffuse", "hit_mask", "traced"):
        np.testing.assert_array_equal(out["quads"][name], out["rg"][name], err_msg=name)
    assert out["rg"]["hit_mask"].mean() > 0
    fetches = {p: float(out[p]["iterations"].sum(dtype=np.float64)) for p in out}
    assert fetches["quads"] < fetches["rg"], fetches


def test_a_plastic_receiver_weighs_each_ray_by_its_own_diffuse_lobe(tmp_path):
    """roughplastic's diffuse lobe transmits less towards grazing, so its f_r cos / pdf changes
    with the ray; weighing every ray by the lobe's albedo instead biased SSGI wherever the light's
    direction and strength are correlated. On rough-plastic's room (a user copy: the library runs
    no SSGI there), 96x96, 256 rays, through the product's budget: the algorithm term's mean is
    5.0 % of the screen-bound layer's with the per-ray weight, 6.7 % with the albedo (the rest is
    the walk's and the start offset's). Bound: 6 %, between the two; both are deterministic, and
    1.7 % of this mean is some twenty times the noise of either image's mean."""
    import shutil

    import scenes
    from groundtruth.reference import get_reference
    from reports.compare import compare
    from scenes.registry import BUILTIN_DIR

    path = tmp_path / "plastic-room.xml"
    shutil.copy(BUILTIN_DIR / "rough-plastic.xml", path)
    ld = scenes.load(str(path), resolution=(96, 96))
    c = compare(None, "ssgi", loaded=ld, settings={"rays": 256, "blur": 0}, repeats=1, warmup=0,
                metric_names=("rmse",), null_outputs=False, budget_footprint=False)
    budget = c.record["budget"]
    screen = get_reference(ld, "indirect1", footprint="centre").layer(budget["screen_layer"])
    algorithm = next(t for t in budget["terms"] if t["name"] == "algorithm")
    assert abs(algorithm["mean"]) <= 0.06 * float(screen.mean()), (algorithm, screen.mean())
