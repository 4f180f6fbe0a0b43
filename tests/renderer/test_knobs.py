"""Each built-in method's cost knob (``Method.knob``) moves the output the report compares.

The report times a method at its knob's values against one reference, to plot its speed
against its error; a knob that leaves the compared output as it is plots points that differ
only in noise. ``ssdo-do`` had SSDO's ``samples`` as its knob, while its environment term is
marched over the environment's regions (``env_directions``): on the three environment-lit
scenes its RMSE was the same to every digit at 4, 16 and 64 samples."""
from __future__ import annotations

import numpy as np
import pytest

import scenes
from renderer import pipeline, registry

RES = 32
BUILT_IN = [m for m in registry.names() if registry.get(m).knob is not None]


def _output(data, ms, value) -> np.ndarray:
    res = pipeline.render(data, ms.name, {ms.knob.name: value}, lighting=False)
    return res.outputs[ms.output]


@pytest.mark.parametrize("method", BUILT_IN)
def test_the_knob_moves_the_compared_output_on_a_library_scene(loaded, method):
    ms = registry.get(method)
    low, high = ms.knob.values[0], ms.knob.values[-1]
    tried = []
    for info in scenes.SCENES:
        data = loaded(info.name, RES).data
        if method not in registry.for_scene(data):
            continue
        a, b = _output(data, ms, low), _output(data, ms, high)
        change = float(np.abs(a - b).max())
        tried.append(f"{info.name}: {change:.3g}")
        if change > 1e-4 * max(float(np.abs(b).max()), 1e-6):
            return
    pytest.fail(f"{method}'s knob {ms.knob.name} at {low} and {high} gives the same "
                f"{ms.output} on every library scene it applies to ({'; '.join(tried)})")
