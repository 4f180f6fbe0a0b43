"""A worker with two task threads, as a plain ``dask worker`` on two cores starts: its reference
tasks render one at a time (groundtruth/tasks/units.py, ``_RENDER_LOCK``), at all its cores.

Two tasks at once had shared the process's Dr.Jit thread count: one task's
``drjit.set_thread_count(1)`` while the other read an EXR texture deadlocked Mitsuba 3.9 (a
review's report on env-sky, env-interior and glossy-ramp stalled until the 30-minute limit).
"""
from __future__ import annotations

import threading

import pytest

from groundtruth.reference import prepare
from groundtruth.tasks import pipeline
from groundtruth.tasks.executors import DaskExecutor
from groundtruth.tasks.units import thread_limit

pytestmark = pytest.mark.slow

RES = (32, 32)
SPP = 16
#: Scenes whose Mitsuba load reads an EXR (an environment map or a bitmap texture), and one
#: that does not: between them the worker's shelf releases and reloads the textured ones.
SCENES = ("env-sky", "env-interior", "glossy-ramp", "cornell")


def test_a_two_thread_worker_renders_exr_textured_scenes_one_at_a_time(tmp_path, monkeypatch):
    import logging

    import distributed

    monkeypatch.setattr(pipeline, "STALL_TIMEOUT_S", 120.0)  # a deadlock ends the run
    wanted = [prepare(name, comp, resolution=RES, spp=SPP, cache_dir=tmp_path / "cache",
                      footprint=fp)
              for name in SCENES for comp in ("direct", "ao", "indirect1")
              for fp in ("centre", "area")]
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                                       host="127.0.0.1", scheduler_port=0,
                                       dashboard_address="127.0.0.1:0",
                                       silence_logs=logging.CRITICAL)
    out = []
    try:
        with distributed.Client(cluster, timeout=30) as client:
            with DaskExecutor(client, overlap=False) as ex:
                assert ex.renders_by_host() == {"127.0.0.1": 1}
                th = threading.Thread(target=lambda: out.extend(
                    pipeline.resolve_references(wanted, executor=ex)), daemon=True)
                th.start()
                th.join(300)
                assert not th.is_alive(), "the worker's renders deadlocked"
    finally:
        cluster.close()
    assert [getattr(r, "path", r) for r in out] == [p.path for p in wanted]
    assert all(p.path.is_file() for p in wanted)


def test_the_thread_count_follows_the_worker_processes_not_their_threads(monkeypatch):
    """Two processes on a 2-core host: one Dr.Jit thread each; one process with two task
    threads renders one task at a time: both cores."""
    from groundtruth.tasks import units

    monkeypatch.delenv(units.THREADS_ENV, raising=False)
    monkeypatch.setattr(units, "cores", lambda: 2)

    class Worker:
        address = "tcp://10.0.0.1:4242"

    assert thread_limit(Worker(), {"10.0.0.1": 2}) == 1
    assert thread_limit(Worker(), {"10.0.0.1": 1}) == 2
    assert thread_limit(Worker(), None) == 2
    assert thread_limit(None, {"10.0.0.1": 2}) is None


def test_reference_tasks_of_one_process_run_one_at_a_time(monkeypatch):
    """Four threads run tasks at once: the most inside a task at any moment is one."""
    import time

    from groundtruth.tasks import units

    inside, most = [0], [0]
    lock = threading.Lock()

    def fake_run(self, renders_by_host, t0):  # the task's body: count who is inside
        with lock:
            inside[0] += 1
            most[0] = max(most[0], inside[0])
        time.sleep(0.05)
        with lock:
            inside[0] -= 1
        return "done"

    monkeypatch.setattr(units.ReferenceTask, "_run", fake_run)
    task = units.ReferenceTask.__new__(units.ReferenceTask)  # the body is replaced above
    threads = [threading.Thread(target=task.run) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(30)
    assert most[0] == 1
