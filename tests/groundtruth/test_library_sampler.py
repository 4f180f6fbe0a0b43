"""The references' sampler: the library's scenes declare one, its error bars stay honest, and
the count a reference records is the count its sampler rendered."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import scenes
from groundtruth import render
from groundtruth.reference import get_reference
from scenes.registry import LIBRARY_SAMPLER, SCENES, method_radius

from .conftest import CORNER_XML


def _sampler_of(path) -> str:
    return ET.parse(path).getroot().find("sensor/sampler").get("type")


def test_every_builtin_scene_declares_the_library_sampler():
    found = {s.name: _sampler_of(s.path) for s in SCENES}
    assert found == {name: LIBRARY_SAMPLER for name in found}


@pytest.mark.parametrize("sampler, asked, rendered_per_pass", [
    ("independent", 100, 13),  # 100 / 8 passes, rounded up so that every pass gets as many
    ("multijitter", 256, 35),  # 32 per pass is no whole grid: 5 x 7
    ("multijitter", 64, 8),    # 2 x 4
    ("ldsampler", 100, 16),    # a square power of two
])
def test_the_recorded_count_is_the_count_the_sampler_renders(tmp_path, sampler, asked,
                                                             rendered_per_pass):
    path = tmp_path / "corner.xml"
    path.write_text(CORNER_XML.replace('<sampler type="independent">',
                                       f'<sampler type="{sampler}">'))
    ref = get_reference(path, "direct", spp=asked, resolution=(8, 8), cache_dir=tmp_path / "c")
    assert int(ref.meta["spp_per_pass"]) == rendered_per_pass
    assert int(ref.meta["spp"]) == 8 * rendered_per_pass
    # What Mitsuba itself holds after the passes: the sampler rendered exactly that many.
    loaded = scenes.load(path, resolution=(8, 8))
    s = render.settings(loaded, "direct", spp=asked)
    render.render(loaded, s)
    assert loaded.mitsuba.sensors()[0].sampler().sample_count() == rendered_per_pass


def _cornell_indirect1(tmp_path, sampler: str, seed: int):
    """cornell's pixel-centre indirect1 reference at 32x32 from a copy of its file with
    ``sampler`` (the copy sits beside the original's folders: cornell reads none)."""
    info = scenes.registry.get("cornell")
    path = tmp_path / f"cornell-{sampler}.xml"
    path.write_text(info.path.read_text().replace(f'<sampler type="{LIBRARY_SAMPLER}">',
                                                  f'<sampler type="{sampler}">'))
    loaded = scenes.load(path, resolution=(32, 32))
    s = render.settings(loaded, "indirect1", spp=512, seed=seed, footprint="centre",
                        method_params={"radius": method_radius(info)})
    out = render.render(loaded, s)
    return out.means["indirect1"].astype(np.float64), out.variances["indirect1"].astype(np.float64)


def _chi(a, b) -> float:
    """Summed squared difference of two means over their summed variances of the mean: 1 for
    two unbiased references whose variances are honest."""
    return float(((a[0] - b[0]) ** 2).sum() / (a[1] + b[1]).sum())


def test_library_sampler_references_are_unbiased_with_honest_variance(tmp_path):
    """Two seeds of the library sampler, and the library sampler against independent samples,
    differ as their own variances say. The bounds: the figure's spread over 3,072 pixel
    channels of skewed light is about 0.08 (measured 0.96-1.07 between the samplers at 128x128,
    ``python -m reports.sampler_gain``); a sampler whose passes shared their pattern would have
    no variance between them (chi far above 2), and a biased pixel pattern would add its squared
    bias."""
    own0 = _cornell_indirect1(tmp_path, LIBRARY_SAMPLER, 0)
    own1 = _cornell_indirect1(tmp_path, LIBRARY_SAMPLER, 1)
    ind = _cornell_indirect1(tmp_path, "independent", 2)
    assert 0.75 < _chi(own0, own1) < 1.33
    assert 0.75 < _chi(own0, ind) < 1.33
    # And it is the point of it: less variance at equal samples (x5.5 at 128x128, 2048 spp).
    assert ind[1].sum() > 2.0 * own0[1].sum()


@pytest.mark.parametrize("args, words", [
    (["no-such-scene"], ("unknown scene(s) 'no-such-scene'", "cornell")),
    (["cornell", "--spp", "16"], ("--spp must leave 8", "got 16")),
    (["cornell", "--component", "glow"], ("--component must be one of", "'glow'")),
])
def test_the_gain_tool_refuses_bad_input_in_one_line(args, words):
    import subprocess
    import sys

    from tests.helpers import REPO, CliResult, assert_bad_input

    p = subprocess.run([sys.executable, "-m", "reports.sampler_gain", *args],
                       capture_output=True, text=True, cwd=REPO)
    assert_bad_input(CliResult(p.returncode, p.stdout, p.stderr), *words)
