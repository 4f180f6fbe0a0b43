"""A scene outside the library gets its radius from its size, the same in the renderer, the
ground truth and the printed result."""
import pytest

import scenes
from groundtruth.render import component_params
from renderer.pipeline import resolve_settings
from scenes.registry import RADIUS_FRACTION, method_radius
from tests.helpers import run_ssgi

XML = """<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 0, {eye}" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
      <rfilter type="box"/></film></sensor>
  <shape type="sphere"><float name="radius" value="{size}"/><bsdf type="diffuse"/></shape>
  <emitter type="constant"/>
</scene>"""


@pytest.mark.parametrize("size", [1.0, 100.0])
def test_radius_follows_the_scene_size(tmp_path, size):
    path = tmp_path / "ball.xml"
    path.write_text(XML.format(size=size, eye=4 * size))
    loaded = scenes.load(path)
    assert loaded.data.info is None or not loaded.data.info
    lo, hi = loaded.data.bbox()
    bound = 0.5 * float(((hi - lo) ** 2).sum() ** 0.5)
    r = method_radius(None, loaded.data)
    assert r == pytest.approx(RADIUS_FRACTION * bound, rel=5e-3)  # 3 significant digits
    assert resolve_settings(loaded.data, "ssao", None)["ssao"]["radius"] == r
    assert component_params(loaded, "ao")["radius"] == r
    out = run_ssgi("compare", str(path), "--method", "ssao", "--spp", "8",
                   "--out", str(tmp_path / "out"), env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert out.code == 0, out.stderr
    assert f"radius r = {r:.4g} ({RADIUS_FRACTION:g} x the scene's bounding-sphere radius" \
        in out.stdout


def test_library_scenes_keep_their_declared_radius():
    loaded = scenes.load("cornell", resolution=(16, 16))
    assert method_radius(loaded.data.info, loaded.data) == 0.5


@pytest.mark.parametrize("size", [1.0, 100.0])
def test_other_lengths_follow_the_scene_size(tmp_path, size):
    from scenes.registry import SCENE_UNIT_FRACTIONS, bounding_radius

    path = tmp_path / "ball.xml"
    path.write_text(XML.format(size=size, eye=4 * size)
                    .replace('<bsdf type="diffuse"/>', '<bsdf type="conductor"/>'))
    loaded = scenes.load(path)
    bound = bounding_radius(loaded.data)
    ssr = resolve_settings(loaded.data, "ssr-hiz", None)["ssr"]
    for key, share in SCENE_UNIT_FRACTIONS.items():
        assert ssr[key] == pytest.approx(share * bound, rel=5e-3), key
    assert resolve_settings(loaded.data, "ssr-hiz", {"thickness": 0.5})["ssr"]["thickness"] == 0.5


def test_library_scenes_keep_the_passes_lengths():
    loaded = scenes.load("glossy-ramp", resolution=(16, 16))
    ssr = resolve_settings(loaded.data, "ssr-hiz", None)["ssr"]
    assert (ssr["thickness"], ssr["max_distance"]) == (0.05, 100.0)
