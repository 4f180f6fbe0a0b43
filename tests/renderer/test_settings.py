"""Setting values reach a shader as 32-bit uniforms: an int setting beyond 32 bits is refused
in one line (it had been a struct.error from moderngl, exit 70), except where only Python reads
the value (the area lights' sample seed, numpy's generator, which takes any size)."""
from __future__ import annotations

import pytest

from renderer.direct import DirectPass
from renderer.errors import RendererError
from renderer.settings import INT_MAX, Setting
from scenes.model import FLOAT32_MAX


def test_an_int_uniform_beyond_32_bits_is_refused():
    s = Setting("samples", 16, int, lo=1)
    assert s.parse(INT_MAX) == INT_MAX
    with pytest.raises(RendererError, match=r"'samples' must fit a 32-bit int .* got 3000000000"):
        s.parse(3_000_000_000)


def test_a_float_uniform_beyond_float32_is_refused():
    # A GLSL float holds at most FLOAT32_MAX: a radius of 1e39 became inf in the shader and SSDO
    # drew black, a "result" with exit 0.
    import numpy as np

    assert FLOAT32_MAX == float(np.finfo(np.float32).max)
    s = Setting("radius", 0.5, float, lo=1e-6)
    assert s.parse(FLOAT32_MAX) == FLOAT32_MAX and s.parse("3e38") == 3e38
    with pytest.raises(RendererError, match=r"'radius' must fit a 32-bit float .* got '1e39'"):
        s.parse("1e39")
    with pytest.raises(RendererError, match=r"'bias' must fit a 32-bit float .* got -1e\+39"):
        Setting("bias", 0.0, float).parse(-1e39)


def test_a_seed_only_python_reads_takes_any_size():
    assert DirectPass.SETTINGS["area_seed"].parse(3_000_000_000) == 3_000_000_000
    assert DirectPass.SETTINGS["area_seed"].parse(2 ** 70) == 2 ** 70


def test_one_setting_given_by_two_names_is_refused():
    """``stride`` and ``ssr.stride`` name one setting: the later had won without a word (and a
    sweep over one of them rendered the other's value at every point)."""
    from renderer.pipeline import split_settings

    declared = {"ssr": {"stride": None, "radius": None}, "hiz": {"radius": None}}
    assert split_settings(declared, {"radius": 1.0, "ssr.stride": 4}) == {
        "ssr": {"radius": 1.0, "stride": 4}, "hiz": {"radius": 1.0}}
    with pytest.raises(RendererError, match=r"settings 'stride' and 'ssr\.stride' both set "
                                            r"ssr\.stride; give it once"):
        split_settings(declared, {"stride": 1, "ssr.stride": 16})
    with pytest.raises(RendererError, match=r"'hiz\.radius' and 'radius' both set hiz\.radius"):
        split_settings(declared, {"hiz.radius": 2.0, "radius": 1.0})
