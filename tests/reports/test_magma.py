"""reports.magma against matplotlib's magma, which it replaces in the heat maps."""
from __future__ import annotations

import numpy as np
import pytest
from matplotlib import colormaps

from reports import images, magma


def _matplotlib(v):
    return (colormaps["magma"](v)[..., :3] * 255 + 0.5).astype(np.uint8)


def test_every_entry_and_the_values_between_them_are_matplotlibs():
    # Each entry's own value, both ends, the edges between entries (k / 256 and just below),
    # and random values: the index as matplotlib rounds it, the colour as it rounds it
    k = np.arange(256) / 256.0
    v = np.concatenate([k, np.nextafter(k[1:], 0.0), [0.0, 1.0, np.nextafter(1.0, 0.0)],
                        np.random.default_rng(0).random(10_000)])
    np.testing.assert_array_equal(magma.rgb8(v), _matplotlib(v))
    assert magma.MAGMA_RGB8.shape == (256, 3)


def test_a_heat_map_is_matplotlibs_for_values_out_of_range_and_non_finite():
    values = np.array([[-1.0, 0.0, 0.25, 0.5], [2.0, np.inf, np.nan, 1.0]])
    want = _matplotlib(np.clip(np.nan_to_num(values) / 2.0, 0, 1))
    np.testing.assert_array_equal(images.heatmap(values, vmax=2.0), want)


@pytest.mark.parametrize("bad", [np.nan, -0.1, 1.5])
def test_a_value_the_table_cannot_index_is_refused(bad):
    with pytest.raises(ValueError, match="finite and in"):
        magma.rgb8(np.array([0.5, bad]))
