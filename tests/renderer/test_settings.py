"""Setting values reach a shader as 32-bit uniforms: an int setting beyond 32 bits is refused
in one line (it had been a struct.error from moderngl, exit 70), except where only Python reads
the value (the area lights' sample seed, numpy's generator, which takes any size)."""
from __future__ import annotations

import pytest

from renderer.direct import DirectPass
from renderer.errors import RendererError
from renderer.settings import INT_MAX, Setting


def test_an_int_uniform_beyond_32_bits_is_refused():
    s = Setting("samples", 16, int, lo=1)
    assert s.parse(INT_MAX) == INT_MAX
    with pytest.raises(RendererError, match=r"'samples' must fit a 32-bit int .* got 3000000000"):
        s.parse(3_000_000_000)


def test_a_seed_only_python_reads_takes_any_size():
    assert DirectPass.SETTINGS["area_seed"].parse(3_000_000_000) == 3_000_000_000
    assert DirectPass.SETTINGS["area_seed"].parse(2 ** 70) == 2 ** 70
