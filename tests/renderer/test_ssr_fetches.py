"""Cost counters: exact depth-fetch counts (never wall time) of the walk against the march."""
import pytest

from renderer.ssr_harness import fetch_stats

N = 2000


@pytest.fixture(scope="module")
def stats():
    out = {}
    for field in ("boxes", "smooth"):
        for size, length in ((512, 128), (1024, 256)):
            out[field, size] = fetch_stats(size, size, N, length, seed=0, field=field)
    for k, v in out.items():
        print(k, v)
    return out


def test_walk_reads_a_tenth_of_the_march_on_long_rays(stats):
    s = stats["boxes", 1024]
    assert s["rays"] == N and s["agree"] == 1.0
    assert s["mean_length_px"] >= 256
    assert s["hiz"] <= 0.1 * s["linear"], s
    t = stats["smooth", 1024]  # rays skimming a wavy surface: the harder case
    assert t["agree"] == 1.0 and t["mean_length_px"] >= 256
    assert t["hiz"] <= 0.1 * t["linear"], t


@pytest.mark.parametrize("field", ["boxes", "smooth"])
def test_march_doubles_and_walk_grows_little_from_512_to_1024(stats, field):
    lo, hi = stats[field, 512], stats[field, 1024]
    assert 1.8 <= hi["linear"] / lo["linear"] <= 2.2, (lo, hi)
    assert hi["hiz"] / lo["hiz"] <= 1.15, (lo, hi)


def test_counts_are_deterministic():
    a = fetch_stats(256, 256, 300, 64, seed=4, field="boxes")
    b = fetch_stats(256, 256, 300, 64, seed=4, field="boxes")
    assert a == b
