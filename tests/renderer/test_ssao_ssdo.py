"""SSAO against the ground truth's ``ao`` and SSDO against ``indirect1.diffuse`` and
``indirect1.diffuse.visible.near``, at the scene's radius, 64x64, references at 512 spp.

Bounds: the error measured with the default settings (command in the report:
``python tests/renderer/measure_parity.py``; the figures are in MEASURED_*) times a
margin of 1.3, and the reference's own noise (its RMSE floor, sqrt(mean variance)) is checked to
stay below half the bound, so a pass means the method, not the reference noise. The
``indirect1.diffuse`` bounds are large on purpose: SSDO sees only visible senders within r, the
rest (far field, hidden, off-screen) is the screen-space limit these figures measure.
"""
import numpy as np
import pytest

import groundtruth
import metrics
from renderer.pipeline import Renderer

RES, SPP, MARGIN = 64, 512, 1.3
# scene -> measured RMSE with the default settings (see the module docstring), against the
# ground truth as of groundtruth 58dec3e (camera-to-q visibility from the near plane)
MEASURED_AO = {"ao-corner": 0.0214, "cornell": 0.0676}
MEASURED_SSDO = {  # (rmse vs indirect1.diffuse, rmse vs .visible.near, relmse vs .visible.near)
    "cornell": (0.1146, 0.0063, 0.0030),
    "corner-bleed": (0.0437, 0.0034, 0.0007),
    "far-wall": (0.0305, 0.0038, 0.0010),
}


@pytest.fixture(scope="module")
def renders(ctx, loaded):
    out = {}
    for name in set(MEASURED_AO) | set(MEASURED_SSDO):
        r = Renderer(loaded(name, RES).data)
        out[name] = (r, r.render("all"))
    return out


@pytest.mark.parametrize("name", sorted(MEASURED_AO))
def test_ssao_against_ground_truth_ao(loaded, gt_cache, renders, name):
    ref = groundtruth.get_reference(loaded(name, RES), "ao", spp=SPP, cache_dir=gt_cache)
    gt, var = ref.layer("ao")[..., :1], ref.variance("ao")[..., :1]
    ao = renders[name][1].outputs["ao"]
    assert ao.shape == (RES, RES, 1)
    bound = MEASURED_AO[name] * MARGIN
    assert np.sqrt(var.mean()) < 0.5 * bound
    assert metrics.rmse(gt, ao) <= bound
    # the radius is the scene's ground-truth radius
    assert renders[name][1].settings["ssao"]["radius"] == 0.5


@pytest.mark.parametrize("name", sorted(MEASURED_SSDO))
def test_ssdo_against_indirect1(loaded, gt_cache, renders, name):
    ref = groundtruth.get_reference(loaded(name, RES), "indirect1", spp=SPP, cache_dir=gt_cache)
    out = renders[name][1].outputs["indirect_diffuse"]
    full_rmse, near_rmse, near_relmse = (m * MARGIN for m in MEASURED_SSDO[name])
    g, v = ref.layer("indirect1.diffuse"), ref.variance("indirect1.diffuse")
    assert np.sqrt(v.mean()) < 0.5 * full_rmse
    assert metrics.rmse(g, out) <= full_rmse
    g, v = ref.layer("indirect1.diffuse.visible.near"), ref.variance("indirect1.diffuse.visible.near")
    assert np.sqrt(v.mean()) < 0.5 * near_rmse
    assert metrics.rmse(g, out) <= near_rmse
    assert metrics.relmse(g, out) <= near_relmse
    # SSDO's energy is that of the visible near-field part, not of the whole bounce
    assert 0.6 < out.mean() / g.mean() < 1.4


def test_cornell_floor_bleeds_green(loaded, gt_cache, renders):
    """Floor pixels next to the green wall (x > 0.75, y ~ 0) receive green-dominant indirect
    light, in SSDO and in the ground truth."""
    r, res = renders["cornell"]
    cam = r.camera
    pos = r.frame().read("position")
    inv = np.linalg.inv(cam.view_matrix())
    world = pos[..., :3] @ inv[:3, :3].T + inv[:3, 3]
    floor = (r.frame().read("normal")[..., 3] > 0.5) & (np.abs(world[..., 1]) < 1e-3) \
        & (world[..., 0] > 0.75)
    assert floor.sum() >= 10
    ref = groundtruth.get_reference(loaded("cornell", RES), "indirect1", spp=SPP,
                                    cache_dir=gt_cache)
    for img in (res.outputs["indirect_diffuse"], ref.layer("indirect1.diffuse")):
        mean = img[floor].mean(axis=0)
        assert mean[1] > 1.05 * mean[0] and mean[1] > 1.05 * mean[2], mean  # green-dominant
    # and SSAO does not: it only darkens
    assert res.outputs["ao"].shape[-1] == 1


def test_a_plastic_receiver_weighs_each_direction_by_its_own_diffuse_lobe():
    """roughplastic's diffuse lobe transmits less towards grazing, so its f_r cos / pdf changes
    with the direction; Ritschel's albedo weight rho, exact for a Lambertian lobe only, biased
    SSDO wherever the light's direction and strength are correlated. The library's rough-plastic
    comparison, at its defaults, through the product's budget: the algorithm term's mean is
    7.1 % of the screen-bound layer's with the per-direction weight, 8.5 % with the albedo (7.1
    and 8.6 % at 256 samples unblurred: the method's own noise is not what is measured). Bound:
    7.8 %, between the two; both are deterministic, and the 1.4 % between them is some thirty
    times the noise of the reference layer's mean (0.044 % of it)."""
    import scenes
    from groundtruth.reference import get_reference
    from reports.compare import compare

    ld = scenes.load("rough-plastic")
    c = compare(None, "ssdo", loaded=ld, repeats=1, warmup=0, metric_names=("rmse",),
                null_outputs=False, budget_footprint=False)
    budget = c.record["budget"]
    screen = get_reference(ld, "indirect1", footprint="centre").layer(budget["screen_layer"])
    algorithm = next(t for t in budget["terms"] if t["name"] == "algorithm")
    assert abs(algorithm["mean"]) <= 0.078 * float(screen.mean()), (algorithm, screen.mean())


ONE_SIDED_WALL = """<scene version="3.0.0">
  <sensor type="perspective">
    <float name="fov" value="40"/><float name="near_clip" value="0.05"/>
    <float name="far_clip" value="20"/>
    <transform name="to_world"><lookat origin="0, 1, 3" target="0, 0.5, 0" up="0, 1, 0"/>
    </transform>
    <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="48"/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle">
    <transform name="to_world"><scale value="2"/><rotate x="1" angle="-90"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
  </shape>
  <shape type="rectangle">
    <transform name="to_world"><scale value="2"/>TURN<translate y="1" z="-1"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
  </shape>
  <emitter type="point"><point name="position" x="0" y="2" z="1"/>
    <rgb name="intensity" value="5"/></emitter>
</scene>
"""


def test_ssao_before_a_one_sided_wall_seen_from_behind_is_as_before_its_front(ctx, tmp_path):
    """The occluder test took the G-buffer's normal as it was stored, and a one-sided surface
    seen from its back keeps one facing away: every sample before the wall read as behind it.
    A user's scene measured SSAO's mean bias at -0.71 (0.005 with the wall turned round). The
    same wall either way round has the same positions, so the same AO."""
    import scenes

    ao, normals = {}, {}
    for side, turn in (("front", ""), ("back", '<rotate y="1" angle="180"/>')):
        path = tmp_path / f"{side}.xml"
        path.write_text(ONE_SIDED_WALL.replace("TURN", turn))
        r = Renderer(scenes.load(path).data)
        ao[side] = r.render("ssao").outputs["ao"]
        normals[side] = r.frame().read("normal")
    wall = normals["front"][..., 2] > 0.5  # facing the camera
    assert wall.sum() > 200 and (normals["back"][wall, 2] < -0.5).all()  # seen from behind
    assert np.abs(ao["back"] - ao["front"]).max() < 1e-4
    assert ao["front"].mean() > 0.5  # mostly open: a wall that occluded everything is not
