"""Mitsuba's microfacet distributions raise alpha to 1e-4 (MicrofacetDistribution); the
G-buffer, which every pass reads alpha from, and the material table (a blend's parts) do the
same. Below it the renderer's lobe had been 96x Mitsuba's at the mirror direction."""
from __future__ import annotations

import numpy as np
import pytest

import scenes
from renderer import materials
from renderer.pipeline import Renderer

SCENE = """<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="4"/></transform>
        <bsdf type="{kind}"><string name="distribution" value="ggx"/>
            <float name="alpha" value="{alpha}"/></bsdf>
    </shape>
    <emitter type="point"><point name="position" x="0" y="0" z="4"/></emitter>
</scene>"""


@pytest.mark.parametrize("kind", ["roughconductor", "roughplastic"])
@pytest.mark.parametrize("alpha, stored", [(0.0, 1e-4), (1e-6, 1e-4), (1e-5, 1e-4), (0.3, 0.3)])
def test_alpha_below_mitsubas_clamp_is_raised_to_it(ctx, tmp_path, kind, alpha, stored):
    path = tmp_path / "scene.xml"
    path.write_text(SCENE.format(kind=kind, alpha=alpha))
    loaded = scenes.load(path)
    r = Renderer(loaded.data)
    r.render("direct")
    frame = r.frame()
    covered = frame.read("normal")[..., 3] > 0.5
    assert covered.all()
    np.testing.assert_allclose(frame.read("material")[..., 0][covered], stored, rtol=1e-6)
    record = materials.pack(loaded.data.materials[0])
    assert record[1, 3] == pytest.approx(stored, rel=1e-6)


def test_ssr_traces_one_mirror_ray_at_the_clamped_alpha(ctx):
    """hard-roughness's alpha-0 half is stored at 1e-4 now: SSR still takes it for the delta lobe
    it is at any footprint (one mirror ray, whatever the ray count), as it did at alpha 0; it
    had traced u_rays GGX rays there, 3x the iterations."""
    loaded = scenes.load("hard-roughness")
    r = Renderer(loaded.data, 32, 32)
    one = r.render("ssr-hiz", {"rays": 1}).outputs
    mirror = np.isclose(r.frame().read("material")[..., 0], 1e-4)
    many = r.render("ssr-hiz", {"rays": 8}).outputs
    assert mirror.sum() > 50 and (one["hit_mask"][mirror] > 0).any()
    np.testing.assert_array_equal(one["iterations"][mirror], many["iterations"][mirror])
    np.testing.assert_array_equal(one["specular_indirect"][mirror],
                                  many["specular_indirect"][mirror])
    assert not np.array_equal(one["iterations"][~mirror], many["iterations"][~mirror])
