"""The translator's rules for the materials scenes exported from Blender use (scenes/bsdfs.py):
what it refuses (one error naming the plugin, the parameter and the file), what it warns about
(one warning line saying what the rasterizer does) and what it hands on."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import scenes
from scenes.bsdfs import MaterialWarning
from scenes.errors import SceneError
from scenes.translate import FilterWarning

from .test_translate_errors import write_scene

DIFFUSE = '<bsdf type="diffuse"/>'
OPAQUE = '<float name="opacity" value="1"/>'
WEIGHT = '<float name="weight" value="0.5"/>'
PRINCIPLED = '<bsdf type="principled"><float name="roughness" value="0.3"/></bsdf>'


def _sphere(bsdf: str) -> str:
    return f'<shape type="sphere">{bsdf}</shape><emitter type="point"/>'


@pytest.mark.parametrize("bsdf, fragments", [
    ('<bsdf type="dielectric"/>', ["'SmoothDielectric' (dielectric) is not supported",
                                   "no refraction", '<bsdf type="$glass">',
                                   "--scene-set glass=plastic"]),
    ('<bsdf type="thindielectric"/>', ["ThinDielectric", "not supported", "$glass"]),
    ('<bsdf type="roughdielectric"/>', ["RoughDielectric", "not supported", "$glass"]),
    (f'<bsdf type="blendbsdf">{WEIGHT}{DIFFUSE}<bsdf type="dielectric"/></bsdf>',
     ["blendbsdf's nested BSDF 'bsdf_1'", "SmoothDielectric", "$glass"]),
    (f'<bsdf type="blendbsdf">{WEIGHT}{DIFFUSE}<bsdf type="twosided">{DIFFUSE}</bsdf></bsdf>',
     ["'bsdf_1'", "'twosided' wrapper", "must be plain BSDFs"]),
    (f'<bsdf type="blendbsdf">{WEIGHT}{DIFFUSE}<bsdf type="blendbsdf">{WEIGHT}{DIFFUSE}{DIFFUSE}'
     '</bsdf></bsdf>',
     ["a blendbsdf inside a blendbsdf"]),
    ('<bsdf type="principled"><float name="clearcoat" value="0.5"/></bsdf>',
     ["'principled'", "'clearcoat'", "must be 0", "got 0.5"]),
    ('<bsdf type="principled"><float name="spec_trans" value="1"/></bsdf>',
     ["'spec_trans'", "no transmission"]),
    ('<bsdf type="principled"><float name="anisotropic" value="0.2"/></bsdf>',
     ["'anisotropic'", "tangent frame"]),
    ('<bsdf type="principled"><float name="sheen" value="0.2"/></bsdf>', ["'sheen'"]),
    ('<bsdf type="principled"><float name="flatness" value="0.2"/></bsdf>', ["'flatness'"]),
    ('<bsdf type="principled"><float name="metallic" value="1.5"/></bsdf>',
     ["'metallic'", "[0, 1]", "1.5"]),
    ('<bsdf type="principled"><float name="specular" value="2"/></bsdf>',
     ["'specular'", "[0, 1]", "got 2"]),
    ('<bsdf type="principled"><texture type="checkerboard" name="roughness"/></bsdf>',
     ["'roughness'", "bitmap"]),
    (f'<bsdf type="mask">{OPAQUE}<bsdf type="mask">{OPAQUE}{DIFFUSE}</bsdf></bsdf>',
     ["'mask' wraps this BSDF twice"]),
    ('<bsdf type="normalmap"><texture type="bitmap" name="normalmap">'
     '<string name="filename" value="n.exr"/></texture><bsdf type="bumpmap">'
     '<texture type="bitmap"><string name="filename" value="h.exr"/></texture>'
     f'{DIFFUSE}</bsdf></bsdf>', ["a normalmap and a bumpmap"]),
])
def test_unsupported_materials_are_refused_by_name(tmp_path, bsdf, fragments):
    _write_textures(tmp_path)
    path = write_scene(tmp_path, _sphere(bsdf))
    with pytest.raises(SceneError) as err:
        scenes.load(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message
    for f in fragments:
        assert f in message, (f, message)


def _write_textures(d):
    from scenes.assets import write_exr

    ramp = np.linspace(0, 1, 16, dtype=np.float32)
    write_exr(d / "ramp.exr", np.tile(ramp, (16, 1))[..., None])
    write_exr(d / "binary.exr", (np.tile(ramp, (16, 1)) > 0.5)[..., None].astype(np.float32))
    write_exr(d / "rgb.exr", np.stack([np.tile(ramp, (16, 1))] * 3, -1))
    write_exr(d / "n.exr", np.full((4, 4, 3), 0.5, np.float32))
    write_exr(d / "h.exr", np.tile(ramp, (16, 1))[..., None])


def _bitmap(name: str, file: str, extra: str = "") -> str:
    return (f'<texture type="bitmap" name="{name}"><string name="filename" value="{file}"/>'
            f'<boolean name="raw" value="true"/>{extra}</texture>')


def test_a_blend_of_textured_bsdfs_is_refused(tmp_path):
    _write_textures(tmp_path)
    body = _sphere(f'<bsdf type="blendbsdf"><float name="weight" value="0.5"/>{DIFFUSE}'
                   f'<bsdf type="diffuse">{_bitmap("reflectance", "rgb.exr")}</bsdf></bsdf>')
    with pytest.raises(SceneError, match="'bsdf_1'.*constant parameters.*got a bitmap"):
        scenes.load(write_scene(tmp_path, body))


def test_a_clamped_texture_wrap_is_refused(tmp_path):
    _write_textures(tmp_path)
    clamp = '<string name="wrap_mode" value="clamp"/>'
    body = _sphere(f'<bsdf type="diffuse">{_bitmap("reflectance", "rgb.exr", clamp)}</bsdf>')
    with pytest.raises(SceneError, match="'reflectance'.*lookup is not reproduced.*'repeat'"):
        scenes.load(write_scene(tmp_path, body))


def _load_warnings(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loaded = scenes.load(path)
    return loaded, [w for w in caught if issubclass(w.category, (MaterialWarning, FilterWarning))]


@pytest.mark.parametrize("opacity, fractional", [
    ('<float name="opacity" value="0.3"/>', "opacity 0.3"),
    (_bitmap("opacity", "ramp.exr"), "an opacity texture with texels in [0, 1]"),
    ('<float name="opacity" value="1"/>', None),
    (_bitmap("opacity", "binary.exr", '<string name="filter_type" value="nearest"/>'), None),
])
def test_fractional_opacity_is_one_warning(tmp_path, opacity, fractional):
    _write_textures(tmp_path)
    path = write_scene(tmp_path, _sphere(f'<bsdf type="mask" id="leaf">{opacity}{DIFFUSE}</bsdf>'))
    loaded, caught = _load_warnings(path)
    m = loaded.data.materials[0]
    assert m.opacity is not None and m.kind == "diffuse"
    if fractional is None:
        assert caught == []
        return
    assert len(caught) == 1
    text = str(caught[0].message)
    assert "\n" not in text and "bsdf 'leaf' (mask)" in text and fractional in text
    assert "alpha-tests it (opaque where opacity >= 0.5, a hole below)" in text


def test_nearest_filtering_is_probed(tmp_path):
    _write_textures(tmp_path)
    nearest = _bitmap("opacity", "binary.exr", '<string name="filter_type" value="nearest"/>')
    body = (_sphere(f'<bsdf type="mask">{_bitmap("opacity", "binary.exr")}{DIFFUSE}</bsdf>')
            + f'<shape type="sphere"><bsdf type="mask">{nearest}{DIFFUSE}</bsdf></shape>')
    loaded, _ = _load_warnings(write_scene(tmp_path, body))
    assert [m.opacity.filter for m in loaded.data.materials] == ["bilinear", "nearest"]


def test_gaussian_film_is_one_warning(tmp_path):
    path = write_scene(tmp_path, _sphere(DIFFUSE))
    path.write_text(path.read_text().replace('<rfilter type="box"/>', ""))  # Mitsuba's default
    _, caught = _load_warnings(path)
    assert len(caught) == 1 and caught[0].category is FilterWarning
    text = str(caught[0].message)
    assert "'GaussianFilter', not box" in text and "--footprint centre" in text
    assert "box film with every ray through its pixel's centre (within 1/256 of a pixel)" in text


def test_principled_and_wrappers_translate(tmp_path):
    """Mitsuba's own values reach the material: eta from specular as principled.cpp derives
    it, luminance for an RGB scalar texture (eval_1), wrappers in any order."""
    _write_textures(tmp_path)
    body = _sphere('<bsdf type="principled"><float name="specular" value="0.5"/>'
                   f'{_bitmap("metallic", "rgb.exr")}</bsdf>') + (
        '<shape type="sphere"><bsdf type="mask"><float name="opacity" value="1"/>'
        '<bsdf type="twosided"><bsdf type="bumpmap">'
        f'{_bitmap("height", "h.exr")}<float name="scale" value="0.5"/>{PRINCIPLED}'
        '</bsdf></bsdf></bsdf></shape>')
    loaded, caught = _load_warnings(write_scene(tmp_path, body))
    # the one thing said: the references cannot split a principled under a bumpmap and a mask
    said = [str(w.message).split(": ")[2] for w in caught]
    assert said == ["a principled inside bumpmap and mask"]
    a, b = loaded.data.materials
    assert a.kind == b.kind == "principled"
    assert a.params["eta"] == pytest.approx(2 / (1 - np.sqrt(0.08 * 0.5)) - 1, rel=1e-6)
    metal = a.params["metallic"]
    assert metal.channels == 1  # luminance of the RGB ramp: the ramp itself
    np.testing.assert_allclose(metal.data[0, :, 0], np.linspace(0, 1, 16), atol=1e-6)
    assert b.two_sided and b.opacity == 1.0 and b.bump_scale == 0.5
    assert b.bump_map is not None and b.params["roughness"] == pytest.approx(0.3)


@pytest.mark.parametrize("bsdf, hiding", [
    (f'<bsdf type="mask" id="m"><float name="opacity" value="1"/>{PRINCIPLED}</bsdf>', "mask"),
    (f'<bsdf type="blendbsdf" id="m"><float name="weight" value="0.5"/>{DIFFUSE}{PRINCIPLED}'
     '</bsdf>', "blendbsdf"),
    (f'<bsdf type="twosided" id="m">{PRINCIPLED}</bsdf>', None),
    (PRINCIPLED.replace('<bsdf type="principled">', '<bsdf type="principled" id="m">'), None),
])
def test_a_principled_the_references_cannot_split_is_one_warning(tmp_path, bsdf, hiding):
    """The references split principled's lobes from its attributes (Mitsuba's principled
    ignores the lobe mask); twosided passes them through, a mask or a blend does not."""
    loaded, caught = _load_warnings(write_scene(tmp_path, _sphere(bsdf)))
    if hiding is None:
        assert caught == []
        return
    assert len(caught) == 1, [str(w.message) for w in caught]
    text = str(caught[0].message)
    assert "\n" not in text and f"bsdf 'm': a principled inside {hiding}" in text
    assert "the references cannot split its lobes there" in text


@pytest.mark.parametrize("alpha, want", [
    # an RGB bitmap: its luminance, as Mitsuba's bitmap eval_1
    (_bitmap("alpha", "cyan.exr"), 0.212671 * 0.05 + (0.715160 + 0.072169) * 0.6),
    # an RGB constant: its channels' mean, as Mitsuba's constant eval_1 (not the luminance)
    ('<rgb name="alpha" value="0.05, 0.6, 0.6"/>', (0.05 + 0.6 + 0.6) / 3),
])
def test_a_roughconductors_rgb_alpha_is_the_one_value_mitsuba_evaluates(tmp_path, alpha, want):
    """roughconductor's alpha is a scalar texture. The G-buffer had read an RGB bitmap's red
    channel (0.05 where Mitsuba takes 0.48: a review measured a highlight 30x too bright) and
    the translator an RGB constant's first channel."""
    import mitsuba as mi

    from scenes.assets import write_exr

    write_exr(tmp_path / "cyan.exr", np.tile(np.float32([0.05, 0.6, 0.6]), (4, 4, 1)))
    path = write_scene(tmp_path, _sphere('<bsdf type="roughconductor"><string name='
                                         f'"distribution" value="ggx"/>{alpha}</bsdf>'))
    loaded = scenes.load(path)
    (material,) = loaded.data.materials
    got = material.params["alpha"]
    if not isinstance(got, float):  # a bitmap: one channel, the same value in every texel
        assert got.channels == 1
        got = float(got.data.mean())
    si = mi.SurfaceInteraction3f()
    si.uv = mi.Point2f(0.5, 0.5)
    (shape,) = loaded.mitsuba.shapes()
    mitsuba_value = float(np.ravel(shape.bsdf().eval_attribute_1("alpha", si))[0])
    assert mitsuba_value == pytest.approx(want, rel=1e-5)
    assert got == pytest.approx(mitsuba_value, rel=1e-5)


@pytest.mark.parametrize("raw", [True, False])
def test_an_8bit_mask_is_decoded_as_its_raw_flag_says(tmp_path, raw):
    """A mostly black-and-white 8-bit map (a disc with a soft edge): at random probe points both
    decodings give Mitsuba's values, black and white being 0 and 1 either way; the texel
    centres where they differ most tell them apart (sRGB had been taken for a raw map there,
    128 read as 0.216 for 0.502)."""
    import OpenImageIO as oiio

    from metrics.flip_numpy import srgb_to_linear  # not the translator's own: an oracle apart

    n = 256
    y, x = np.mgrid[0:n, 0:n] / (n - 1)
    r = np.hypot(x - 0.5, y - 0.5)
    disc = np.clip((0.3 - r) / 0.004, 0, 1)  # 1 inside, a one-pixel ramp at the edge
    texels = np.round(np.stack([disc] * 3, -1) * 255).astype(np.uint8)
    mid = (texels[..., 0] > 0) & (texels[..., 0] < 255)
    assert 0 < mid.mean() < 0.02
    out = oiio.ImageOutput.create(str(tmp_path / "disc.png"))
    assert out.open(str(tmp_path / "disc.png"), oiio.ImageSpec(n, n, 3, "uint8"))
    out.write_image(texels)
    out.close()
    flag = '<boolean name="raw" value="true"/>' if raw else ""
    bitmap = (f'<texture type="bitmap" name="reflectance"><string name="filename" '
              f'value="disc.png"/>{flag}</texture>')
    loaded = scenes.load(write_scene(tmp_path, _sphere(f'<bsdf type="diffuse">{bitmap}</bsdf>')))
    got = np.asarray(loaded.data.materials[0].params["reflectance"].data, np.float64)
    unit = texels / 255.0
    want = unit if raw else srgb_to_linear(unit)
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert np.abs(unit - srgb_to_linear(unit))[mid].max() > 0.2  # the other decoding differs
