"""Determinism: the rasterizer is bit-identical across runs and across processes, Mitsuba
references are identical for the same seed (forced re-renders), and metrics and comparison
records are byte-stable for the same inputs (timings live under ``timing`` and are left out,
as reports.schema.stable_view does)."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import scenes
from groundtruth import get_reference
from reports.compare import compare
from renderer.pipeline import render
from tests.helpers import REPO

SCENES = ("hard-depth-range", "hard-near-mirror")  # every pass: diffuse, glossy, shadows, hi-z
DIGEST = """
import sys, scenes
from renderer.pipeline import render
for name in sys.argv[1:]:
    print(name, render(scenes.load(name).data, "all").digest())
"""


@pytest.fixture(scope="module")
def digests_in_process() -> dict:
    out = {}
    for name in SCENES:
        data = scenes.load(name).data
        first, second = render(data, "all"), render(data, "all")
        assert first.digest() == second.digest(), name
        for k, v in first.outputs.items():
            assert np.isfinite(v).all(), (name, k)
        out[name] = first.digest()
    return out


def test_renderer_bit_identical_across_processes(digests_in_process):
    runs = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", DIGEST, *SCENES], cwd=REPO, text=True,
                              capture_output=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        runs.append(dict(line.split() for line in proc.stdout.splitlines() if line.strip()))
    assert runs[0] == runs[1] == digests_in_process


def test_digest_sees_a_one_bit_change(digests_in_process):
    data = scenes.load(SCENES[0]).data
    res = render(data, "all")
    res.outputs["direct"] = res.outputs["direct"].copy()
    flat = res.outputs["direct"].reshape(-1).view(np.uint32)
    flat[0] ^= 1
    assert res.digest() != digests_in_process[SCENES[0]]


@pytest.mark.parametrize("component", ["direct", "ao", "indirect1"])
def test_mitsuba_same_seed_same_reference(tmp_path, component):
    loaded = scenes.load("hard-near-mirror", resolution=(24, 24))
    kw = dict(spp=16, cache_dir=tmp_path, method_params={"radius": 0.5})
    a = get_reference(loaded, component, force=True, **kw)
    b = get_reference(loaded, component, force=True, **kw)
    assert not a.cache_hit and not b.cache_hit
    assert a.names == b.names
    for name in a.names:
        np.testing.assert_array_equal(a.layer(name), b.layer(name))
        np.testing.assert_array_equal(a.variance(name), b.variance(name))
    c = get_reference(loaded, component, force=True, seed=1, **kw)
    assert not np.array_equal(a.layer(), c.layer()), "the seed must change the noise"


def _stable(record: dict) -> str:
    return json.dumps({k: v for k, v in record.items() if k != "timing"}, sort_keys=True,
                      allow_nan=False)


@pytest.mark.parametrize("method", ["ssdo", "ssr-hiz"])
def test_comparison_record_byte_stable(cache_dir, method):
    """The same comparison twice (the first may render its reference, the second reads it from
    the cache: the two must not differ in a single byte)."""
    kw = dict(spp=16, cache_dir=cache_dir, repeats=1, warmup=0, resolution=(32, 32))
    a = compare("hard-depth-range", method, **kw)
    b = compare("hard-depth-range", method, **kw)
    assert b.record["timing"]["reference_cache_hit"]
    assert _stable(a.record) == _stable(b.record)
    assert a.output.tobytes() == b.output.tobytes()
