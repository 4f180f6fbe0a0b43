"""A pass built for one scene leaves out the code of the material kinds its table lacks
(``materials.kind_defines``, bsdf.glsl's ``KIND_PRESENT``) and, in the direct pass, of the light
kinds its records lack (``lights.kind_defines``, lights.glsl's ``LIGHT_PRESENT``); on llvmpipe
the direct pass took 0.45-0.66x as long (README, "What makes it that fast"). Leaving code out
may never change a pixel: each pass here renders bit-for-bit what the same pass built with every
kind renders, on scenes that hold each material kind (a blend's nested BSDFs included) and each
light kind between them."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

import scenes
from renderer import lights, materials
from renderer.pipeline import Renderer
from tests.renderer.test_real_materials import XML, _textures

pytestmark = pytest.mark.filterwarnings(
    "ignore:.*a principled inside:scenes.bsdfs.MaterialWarning")

SIZE = 48
# scene -> methods whose passes read the material table per pixel (materials; lights)
CASES = {
    "cornell": ("direct", "ssdo", "ssgi"),              # diffuse only; a point light
    "mirror-floor": ("direct", "ssdo"),                  # diffuse, conductor; point
    "hard-roughness": ("direct", "ssdo", "ssgi"),       # diffuse, roughconductor, roughplastic
    "rough-plastic": ("direct", "ssdo"),                 # roughplastic only; a spot
    "glossy-ramp": ("direct",),                          # point and spot
    "corner-bleed": ("direct",),                         # directional
    "env-interior": ("direct", "ssdo", "ssao-ibl"),      # principled; environment regions
    "blendbsdf.xml": ("direct", "ssdo", "ssgi"),         # blends of five kinds; point, spot
    "materials.xml": ("direct", "ssdo", "ssgi"),         # diffuse, plastic, roughconductor,
                                                         # roughplastic; point, spot
    "principled.xml": ("direct", "ssdo", "ssgi"),        # principled only, textured
    "cornell-area.xml": ("direct",),                     # area-light samples
}


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("material-kinds")
    _textures(folder / "textures")
    for name in ("blendbsdf.xml", "cornell-area.xml", "materials.xml", "principled.xml"):
        shutil.copy(XML / name, folder / name)
    return {name: scenes.load(folder / name if name.endswith(".xml") else name,
                              resolution=(SIZE, SIZE)) for name in CASES}


def _bits(*kinds: str) -> int:
    return sum(1 << materials.MATERIAL_KINDS[k] for k in kinds)


def test_the_kinds_of_a_table_include_a_blends_nested_bsdfs(loaded):
    got = materials.kinds_present(loaded["blendbsdf.xml"].data.materials)
    assert got == _bits("blendbsdf", "diffuse", "roughplastic", "principled", "roughconductor",
                        "plastic")
    assert materials.kinds_present(loaded["cornell"].data.materials) == _bits("diffuse")
    assert materials.kind_defines([]) == {}  # no table: every kind stays


def test_the_light_kinds_are_the_records_kinds(ctx, loaded):
    got = {}
    for name in ("cornell", "glossy-ramp", "corner-bleed", "cornell-area.xml", "env-interior"):
        r = Renderer(loaded[name].data)
        r.render("direct")
        got[name] = lights.kind_defines(r._direct.records)["LIGHT_KINDS_PRESENT"]
    assert got == {"cornell": 1 << lights.POINT,
                   "glossy-ramp": 1 << lights.POINT | 1 << lights.SPOT,
                   "corner-bleed": 1 << lights.DIRECTIONAL,
                   "cornell-area.xml": 1 << lights.AREA_SAMPLE,
                   "env-interior": 1 << lights.ENV_SAMPLE}
    assert lights.kind_defines([]) == {}


@pytest.mark.parametrize("name", list(CASES))
def test_leaving_out_absent_kinds_changes_no_pixel(ctx, loaded, name, monkeypatch):
    data = loaded[name].data
    lean = Renderer(data)
    lean_outputs = {m: lean.render(m).outputs for m in CASES[name]}
    monkeypatch.setattr(materials, "kind_defines", lambda table: {})
    monkeypatch.setattr(lights, "kind_defines", lambda records: {})
    every = Renderer(data)
    for method in CASES[name]:
        full = every.render(method).outputs
        assert full.keys() == lean_outputs[method].keys()
        for key, image in full.items():
            assert np.array_equal(image, lean_outputs[method][key]), (method, key)
    # not vacuous: the two renderers ran different programs wherever the table lacks a kind
    lean_programs = {id(p.program) for p in lean._passes.values() if hasattr(p, "program")}
    every_programs = {id(p.program) for p in every._passes.values() if hasattr(p, "program")}
    if materials.kinds_present(data.materials) != _bits(*materials.MATERIAL_KINDS):
        assert lean_programs != every_programs
