"""twosided around a normalmap or bumpmap against Mitsuba, on the side the camera sees.

Mitsuba's twosided, when it wraps the map, decides the side in the unperturbed frame and
mirrors the directions there before the map perturbs that frame: its back side sees the mapped
normal mirrored through the tangent plane. The G-buffer negated the mapped normal, as it must
when the twosided is inside the map (normalmap(twosided(...))). Here the back of a panel whose
normal map tilts every normal by 40 degrees was at relMSE 0.063 against Mitsuba's direct light,
a bump-mapped one at 0.014; 1.3e-3 and 2.8e-4 now, and the other nesting and the front stay at
1.2e-3. Bound: test_direct_parity.py's 5e-3. (What remains on the normal-mapped panels is
Mitsuba 3.9's normalmap shadowing term, which the rasterizer does not model.)"""
from __future__ import annotations

import numpy as np
import pytest

import groundtruth
import metrics
import scenes
from renderer.pipeline import render
from scenes.assets import write_exr

RES, SPP, BOUND = 32, 256, 5e-3
CAMERA = """<sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0, 1.6, 4.2" target="0, 0.4, 0" up="0, 1, 0"/>
    </transform><film type="hdrfilm"><integer name="width" value="32"/>
    <integer name="height" value="32"/><rfilter type="box"/></film></sensor>"""
LIGHTS = """<emitter type="point"><point name="position" x="1.5" y="1" z="1"/>
    <rgb name="intensity" value="4"/></emitter><emitter type="point">
    <point name="position" x="-1.5" y="1" z="1"/><rgb name="intensity" value="4"/></emitter>"""
DIFFUSE = '<bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>'
NORMALMAP = ('<bsdf type="normalmap"><texture type="bitmap" name="normalmap"><string '
             'name="filename" value="tilt.exr"/><boolean name="raw" value="true"/></texture>{}'
             '</bsdf>')
BUMPMAP = ('<bsdf type="bumpmap"><float name="scale" value="1.0"/><texture type="bitmap">'
           '<string name="filename" value="ramp.exr"/><boolean name="raw" value="true"/>'
           '</texture>{}</bsdf>')
TWOSIDED = '<bsdf type="twosided">{}</bsdf>'


def _panel(bsdf: str, turn: float) -> str:
    return (f'<shape type="rectangle"><transform name="to_world"><scale x="0.8" y="0.6"/>'
            f'<rotate y="1" angle="{turn}"/><translate y="0.8"/></transform>{bsdf}</shape>')


@pytest.mark.parametrize("bsdf, turn", [
    (TWOSIDED.format(NORMALMAP.format(DIFFUSE)), 180),  # the back: mirrored
    (TWOSIDED.format(BUMPMAP.format(DIFFUSE)), 180),
    (NORMALMAP.format(TWOSIDED.format(DIFFUSE)), 180),  # inside the map: negated
    (TWOSIDED.format(NORMALMAP.format(DIFFUSE)), 0),    # the front: the map alone
], ids=["twosided-normalmap-back", "twosided-bumpmap-back", "normalmap-twosided-back",
        "twosided-normalmap-front"])
def test_the_side_a_twosided_map_shows_is_mitsubas(ctx, tmp_path, bsdf, turn):
    tilt = np.radians(40.0)  # every texel's normal 40 degrees off along the tangent
    write_exr(tmp_path / "tilt.exr", np.tile(np.float32([0.5 + 0.5 * np.sin(tilt), 0.5,
                                                         0.5 + 0.5 * np.cos(tilt)]), (4, 4, 1)))
    write_exr(tmp_path / "ramp.exr", np.tile(np.linspace(0, 0.5, 16, dtype=np.float32),
                                             (16, 1))[..., None])
    path = tmp_path / "panel.xml"
    path.write_text(f'<scene version="3.0.0">{CAMERA}{_panel(bsdf, turn)}{LIGHTS}</scene>')
    L = scenes.load(path)
    ref = groundtruth.get_reference(L, "direct", spp=SPP, footprint="centre",
                                    cache_dir=tmp_path / "cache")
    out = render(L.data, "direct").outputs["direct"]
    gt = ref.layer("direct")
    assert gt.mean() > 1e-3  # the side seen is lit
    value = metrics.relmse(gt, out)
    print(bsdf[:40], turn, "relMSE", value)
    assert value <= BOUND
