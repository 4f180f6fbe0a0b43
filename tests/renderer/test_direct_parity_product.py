"""Direct-light parity through the product: ``ssgi compare SCENE --method direct``.

For every built-in scene lit by delta lights only (point, spot, directional: the renderer's
shadowed direct light is then exact up to shadow maps) and calling for ``direct``, the
comparison at default settings (the scene's own film, the ``direct`` spp a report renders:
the library's sample plan's or the default, the default method settings) against the pixel-centre reference, where the rasterizer samples,
has relMSE <= 0.005. The scenes are read from the registry and their XML, so a new built-in
scene is covered as soon as it exists. References render into the session's cache.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

import scenes
from reports.compare import compare
from scenes.errors import InputError

BOUND = 0.005
DELTA_KINDS = {"point", "spot", "directional"}
def _emitter_kinds(path) -> set[str]:
    return {e.get("type") for e in ET.parse(path).getroot().iter("emitter")}


def delta_lit() -> list[str]:
    return [s.name for s in scenes.SCENES
            if "direct" in s.methods and _emitter_kinds(s.path)
            and _emitter_kinds(s.path) <= DELTA_KINDS]


def _relmse(record: dict) -> dict:
    return next(m for m in record["metrics"] if m["name"] == "relmse")


def ssgi(*args, env=None) -> subprocess.CompletedProcess:
    full_env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-c", "from ssgi import main; main()", *args],
                          capture_output=True, text=True, env=full_env, timeout=300)


def _compare(loaded, cache):
    assert {e.kind for e in loaded.data.emitters} <= DELTA_KINDS  # what Mitsuba loaded, too
    # Only the metric asserted: the others and the broken outputs do not change it.
    cmp = compare(None, "direct", loaded=loaded, cache_dir=cache, metric_names=("relmse",),
                  null_outputs=False, repeats=1, warmup=0)
    rec = cmp.record
    assert rec["reference"]["footprint"] == "centre"
    assert rec["resolution"] == list(scenes.registry.get(loaded.name).resolution)
    assert _relmse(rec)["noise_floor"] <= 0.5 * BOUND, rec  # the reference can judge the bound
    return cmp


@pytest.mark.parametrize("name", delta_lit())
def test_direct_parity_at_pixel_centres(ctx, gt_cache, name):
    m = _relmse(_compare(scenes.load(name), gt_cache).record)
    assert m["value"] <= BOUND, (name, m["value"], m["noise_floor"])


def test_the_scene_list_is_the_delta_lit_library():
    names = delta_lit()
    assert "glossy-ramp" in names and "cornell" in names and "furnace" not in names
    assert "offscreen-pan" not in names  # delta-lit, but it does not call for direct
    # hard-depth-range was a known miss (relMSE 0.252: a 1 cm gap under a panel at depths
    # 0.02..5000) until the cascades were fitted to the visible points (renderer/shadows)
    assert "hard-depth-range" in names


def test_ssgi_compare_glossy_ramp_at_centres_and_area(ctx, gt_cache, tmp_path):
    """Through the CLI: the default is the pixel-centre reference and meets the bound; the
    box-filtered one (``--footprint area``) counts silhouettes and shadow edges as error
    (measured 0.0021 against 0.0077, noise floors 0.0012 and 0.0013)."""
    r = ssgi("compare", "glossy-ramp", "--method", "direct", "--json", "--out", str(tmp_path),
             env={"SSGI_CACHE_DIR": str(gt_cache)})
    assert r.returncode == 0, r.stderr
    centre = json.loads(r.stdout)
    assert centre["reference"]["footprint"] == "centre" and centre["resolution"] == [128, 128]
    assert _relmse(centre)["value"] <= BOUND
    area = compare("glossy-ramp", "direct", footprint="area", cache_dir=gt_cache,
                   metric_names=("relmse",), null_outputs=False, repeats=1, warmup=0).record
    assert area["reference"]["footprint"] == "area"
    assert area["reference"]["key"] != centre["reference"]["key"]
    assert _relmse(area)["value"] > 2 * _relmse(centre)["value"]


def test_bad_footprint_is_one_line_and_exit_2(tmp_path):
    r = ssgi("compare", "glossy-ramp", "--method", "direct", "--footprint", "middle",
             "--out", str(tmp_path), env={"SSGI_CACHE_DIR": str(tmp_path)})
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    (line,) = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert "footprint must be one of centre, area" in line and "got 'middle'" in line
    with pytest.raises(InputError, match="footprint must be one of centre, area.*got 'box'"):
        compare("glossy-ramp", "direct", footprint="box", cache_dir=tmp_path)
