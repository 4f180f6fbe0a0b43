"""A worker SIGKILLed in the middle of a reference render: the task is rescheduled on another
worker, ``ssgi reference`` completes, and the cache holds only valid, complete entries."""
from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import time
import warnings

import pytest

from groundtruth import exr
from groundtruth.reference import META_FIELDS, lookup, prepare
from groundtruth.tasks.units import PROGRESS_TOPIC
from tests.helpers import REPO, SSGI

pytestmark = pytest.mark.slow
RES, SPP, PASSES = 48, 4096, 16  # several seconds on one thread: caught mid-render


def test_killed_worker_task_is_retried_and_the_cache_stays_valid(dask_cluster, tmp_path):
    from distributed import Client

    sched_file, _, _ = dask_cluster
    cache = tmp_path / "cache"
    events: queue.Queue = queue.Queue()
    env = {**os.environ, "SSGI_CACHE_DIR": str(cache)}
    env.pop("PYTEST_CURRENT_TEST", None)
    with Client(scheduler_file=str(sched_file), timeout=30) as client:
        client.subscribe_topic(PROGRESS_TOPIC, lambda ev: events.put(ev[1]))
        proc = subprocess.Popen([*SSGI, "reference", "cornell", "--component", "indirect1",
                                 "--res", str(RES), "--spp", str(SPP), "--passes", str(PASSES),
                                 "--scheduler", str(sched_file), "--json"], cwd=REPO, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            victim, deadline = None, time.monotonic() + 120
            while victim is None:  # running: the worker has finished a pass, not all of them
                msg = events.get(timeout=max(0.1, deadline - time.monotonic()))
                if 1 <= msg["done"] < msg["total"]:
                    victim = msg
            os.kill(victim["pid"], signal.SIGKILL)
            out, err = proc.communicate(timeout=240)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    [summary] = json.loads(out)["references"]
    assert summary["cache"] == "miss" and summary["spp"] == SPP
    seen = []
    while not events.empty():
        seen.append(events.get_nowait())
    rerun = [m for m in seen if m["key"] == victim["key"] and m["pid"] != victim["pid"]]
    assert rerun and rerun[-1]["done"] == PASSES, "the task was not rendered again elsewhere"
    # the cache: exactly the one entry, complete, its header matching the request
    p = prepare("cornell", "indirect1", resolution=(RES, RES), spp=SPP, passes=PASSES,
                cache_dir=cache, footprint="centre")  # what `ssgi reference` renders by default
    entries = sorted(p.cache.dir.glob("*.exr"))
    assert [e.stem for e in entries] == [p.key] == [victim["key"]]
    assert not list(p.cache.dir.glob(".tmp-*"))
    means, variances, meta = exr.read(entries[0], META_FIELDS)
    assert meta["key"] == p.key and meta["passes"] == PASSES and len(means) == 45
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert lookup(p) is not None
    # warm: the client finds the entry before submitting anything; no worker renders
    with Client(scheduler_file=str(sched_file), timeout=30) as client:
        client.subscribe_topic(PROGRESS_TOPIC, lambda ev: events.put(ev[1]))
        again = subprocess.run([*SSGI, "reference", "cornell", "--component", "indirect1",
                                "--res", str(RES), "--spp", str(SPP), "--passes", str(PASSES),
                                "--scheduler", str(sched_file), "--json"], cwd=REPO, env=env,
                               capture_output=True, text=True, timeout=120)
        time.sleep(1.0)  # events would be forwarded well within this
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["references"][0]["cache"] == "hit"
    assert events.empty(), "a cache hit was rendered on the cluster"
