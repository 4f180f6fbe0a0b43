"""A textured surface seen from above under a point light, and how much of the G-buffer's
albedo there is Mitsuba's: the uv and texture-lookup tests' shared scene and measure."""
from __future__ import annotations

from pathlib import Path

import numpy as np

import scenes
from tests.renderer.test_real_materials import _gbuffer, _keep, _mitsuba_albedo

SCENE = """<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 3.2, 0.8" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/></film>
    </sensor>
    {shape}
    <emitter type="point"><point name="position" x="0" y="3" z="0"/></emitter>
</scene>"""


def textured(texture: str, to_uv: str = "") -> str:
    """A diffuse BSDF whose reflectance is the raw bitmap ``texture``."""
    return (f'<bsdf type="diffuse"><texture type="bitmap" name="reflectance">'
            f'<string name="filename" value="{texture}"/><boolean name="raw" value="true"/>'
            f'{to_uv}</texture></bsdf>')


def albedo_agreement(folder: Path, shape: str, tolerance: float) -> tuple[float, np.ndarray]:
    """(the share of covered pixels off silhouettes whose G-buffer albedo is within
    ``tolerance`` of Mitsuba's aov albedo at the pixel centres, Mitsuba's albedo there)."""
    (folder / "view.xml").write_text(SCENE.format(shape=shape))
    L = scenes.load(folder / "view.xml")
    g = _gbuffer(L)
    keep = _keep(L, g)
    assert keep.sum() > 1000
    ref = _mitsuba_albedo(L)
    err = np.abs(g["albedo"][..., :3] - ref).max(axis=-1)
    return float((err[keep] <= tolerance).mean()), ref[keep]
