"""The task layer without a cluster: an inline executor runs each ReferenceTask in this
process, so the client side (cache pre-check, storing what comes back, errors) is exercised
exactly as with Dask."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from groundtruth import exr
from groundtruth.reference import META_FIELDS, get_prepared, get_reference, lookup, prepare
from groundtruth.tasks.pipeline import TaskError, resolve_references, run_jobs
from groundtruth.tasks.units import (ReferenceResult, ReferenceTask, SceneRef, drjit_threads,
                                    forget_scenes, thread_limit)

RES = (16, 16)
SPP = 16


class _Done:
    def __init__(self, fn):
        try:
            self._value, self._error = fn(), None
        except Exception as exc:  # noqa: BLE001 - kept for result(), like a Dask future
            self._value, self._error = None, exc

    def done(self):
        return True

    def result(self):
        if self._error is not None:
            raise self._error
        return self._value

    def release(self):
        pass


class InlineExecutor:
    """The DaskExecutor interface, run at submission in this process."""

    distributed = True
    description = "inline"
    client = None

    def __init__(self, run=None):
        self.submitted = []
        self.run = run or (lambda task: task.run())

    def submit(self, tasks):
        self.submitted += tasks
        return {_Done(lambda t=t: self.run(t)): t for t in tasks}

    def wait(self, futures, timeout):
        return [f for f in futures if f.done()]

    def workers(self):
        return {"inline": {}}

    def subscribe(self, topic, handler):
        pass


def _prep(cache, component, **kw):
    return prepare("cornell", component, resolution=RES, spp=SPP, cache_dir=cache, **kw)


def test_cache_hits_are_found_before_anything_is_submitted(tmp_path):
    cache = tmp_path / "cache"
    hit = get_reference("cornell", "direct", resolution=RES, spp=SPP, cache_dir=cache)
    ex = InlineExecutor()
    p_direct, p_ao = _prep(cache, "direct"), _prep(cache, "ao")
    refs = resolve_references([p_direct, p_ao, p_ao], executor=ex)
    assert [t.key for t in ex.submitted] == [p_ao.key]  # the miss, once
    assert refs[0].cache_hit and not refs[1].cache_hit and refs[2] is refs[1]
    assert np.array_equal(refs[0].layer(), hit.layer())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stored = lookup(p_ao)  # what the client wrote is a valid entry, read back
    assert stored is not None and np.array_equal(stored.layer(), refs[1].layer())
    # ... and the same images as a serial render of that request in another cache
    serial = get_reference("cornell", "ao", resolution=RES, spp=SPP, cache_dir=tmp_path / "c2")
    assert np.array_equal(serial.layer(), refs[1].layer())
    assert np.array_equal(serial.variance(), refs[1].variance())


def test_a_failed_task_raises_where_a_step_asks_for_it(tmp_path):
    cache = tmp_path / "cache"

    def boom(task):
        raise RuntimeError("worker exploded")

    p = _prep(cache, "direct")
    with pytest.raises(TaskError, match="cornell direct .* failed on the cluster: "
                                        "RuntimeError: worker exploded"):
        run_jobs([p], lambda q: get_prepared(q), executor=InlineExecutor(boom),
                 needs=lambda q: [q])
    assert not p.path.exists()


def test_bytes_that_are_not_the_requested_entry_never_reach_the_cache(tmp_path):
    cache = tmp_path / "cache"
    p, other = _prep(cache, "direct"), _prep(cache, "direct", seed=7)
    good_other = ReferenceTask.of(other).run()

    def send(task, data):
        return lambda t: ReferenceResult(task.key, data, 0.0, "inline", 0)

    for data, why in ((good_other.data, "header key="), (good_other.data[:len(good_other.data) // 2], ""),
                      (b"", "")):
        ex = InlineExecutor(send(ReferenceTask.of(p), data))
        [ref] = resolve_references([p], executor=ex)
        assert isinstance(ref, TaskError) and "unusable" in str(ref) and why in str(ref)
        assert not p.path.exists()
        assert not list(p.cache.dir.glob(".tmp-*"))


def test_a_worker_refuses_a_task_it_would_key_differently(tmp_path):
    p = _prep(tmp_path, "direct")
    with pytest.raises(RuntimeError, match="key the entry differently"):
        ReferenceTask(SceneRef.of(p.loaded), p.settings, "0" * 64).run()
    ref = SceneRef.of(p.loaded)
    other = SceneRef(ref.spec, ref.resolution, ref.parameters, "f" * 64, ref.name)
    with pytest.raises(RuntimeError, match="another copy of the scene"):
        ReferenceTask(other, p.settings, p.key).run()


def test_worker_result_is_a_complete_cache_entry(tmp_path):
    p = _prep(tmp_path, "ao")
    res = ReferenceTask.of(p).run()
    path = tmp_path / "entry.exr"
    path.write_bytes(res.data)
    means, variances, meta = exr.read(path, META_FIELDS)
    assert meta["key"] == p.key and meta["spp"] == SPP and list(means) == ["ao"]


def test_dr_jit_threads_follow_the_environment(monkeypatch):
    import drjit as dr

    before = dr.thread_count()
    monkeypatch.delenv("SSGI_DRJIT_THREADS", raising=False)
    assert thread_limit(None, None) is None  # not on a worker: left alone
    monkeypatch.setenv("SSGI_DRJIT_THREADS", "1")
    assert thread_limit(None, None) == 1
    with drjit_threads(1):
        assert dr.thread_count() == 1
    assert dr.thread_count() == before


def test_one_thread_worker_loads_an_exr_textured_scene(tmp_path, monkeypatch):
    """Mitsuba 3.9 deadlocks loading an EXR texture after drjit.set_thread_count(1); a worker
    limited to one thread loads at the process's own count and renders at one."""
    import threading

    monkeypatch.setenv("SSGI_DRJIT_THREADS", "1")
    p = prepare("glossy-ramp", "direct", resolution=RES, spp=SPP, cache_dir=tmp_path)
    task = ReferenceTask(SceneRef.of(p.loaded), p.settings, p.key)
    forget_scenes()
    out = []
    for _ in range(2):  # the second load comes after a one-thread render
        th = threading.Thread(target=lambda: out.append(task.run()), daemon=True)
        th.start()
        th.join(120)
        assert not th.is_alive(), "deadlocked"
        forget_scenes()
    assert [r.key for r in out] == [p.key, p.key]


def test_one_thread_worker_reloads_a_released_exr_textured_scene(tmp_path, monkeypatch):
    """A worker keeps its scenes on a shelf and releases the Mitsuba objects of all but the
    last one; the next task on a released scene loads it again, and that load too must come
    before the thread count drops (found as a cold ``ssgi report --workers 2`` that hung on
    env-sky)."""
    import threading

    monkeypatch.setenv("SSGI_DRJIT_THREADS", "1")
    textured = prepare("glossy-ramp", "direct", resolution=RES, spp=SPP, cache_dir=tmp_path)
    other = prepare("cornell", "direct", resolution=RES, spp=SPP, cache_dir=tmp_path)
    tasks = [ReferenceTask(SceneRef.of(q.loaded), q.settings, q.key)
             for q in (textured, other, textured)]
    forget_scenes()
    out = []
    # glossy-ramp, then cornell (which releases glossy-ramp's Mitsuba scene), then glossy-ramp
    th = threading.Thread(target=lambda: out.extend(t.run() for t in tasks), daemon=True)
    th.start()
    th.join(120)
    forget_scenes()
    assert not th.is_alive(), "deadlocked"
    assert [r.key for r in out] == [textured.key, other.key, textured.key]


def test_report_and_sweep_through_the_task_layer_equal_serial(tmp_path, monkeypatch):
    """The client side of a distributed run (steps out of order as references arrive, records
    put back in job order) gives the serial report and sweep."""
    from reports import report, schema, sweep

    kw = {"resolution": RES, "spp": SPP, "repeats": 1}
    a = report.build(["cornell"], tmp_path / "a", cache_dir=tmp_path / "ca", **kw)
    ex = InlineExecutor()
    b = report.build(["cornell"], tmp_path / "b", cache_dir=tmp_path / "cb", executor=ex, **kw)
    assert len(ex.submitted) == 6  # direct, ao, indirect1; each at pixel centres and area
    assert schema.dumps(schema.stable_view(a)) == schema.dumps(schema.stable_view(b))
    grid = {"samples": ["4", "8"]}
    kw = {"resolution": RES, "spp": SPP, "repeats": 1, "with_mitsuba": False}
    monkeypatch.setenv("SSGI_CACHE_DIR", str(tmp_path / "sa"))
    sa = sweep.run("cornell", "ssao", grid, **kw)
    monkeypatch.setenv("SSGI_CACHE_DIR", str(tmp_path / "sb"))
    ex = InlineExecutor()
    sb = sweep.run("cornell", "ssao", grid, executor=ex, **kw)
    assert len(ex.submitted) == 1  # both points share the ao reference
    def strip(r):  # timings (and the Pareto flags that follow from them) aside
        return [{k: v for k, v in p.items()
                 if "seconds" not in k and k not in ("passes", "pareto", "speedup")}
                for p in r["points"]]

    assert strip(sa) == strip(sb)


def test_a_distributed_report_books_its_reference_work_as_references(tmp_path):
    """A cold report on a cluster waits for its references in the task layer, outside any
    comparison: that wait is the references phase of the report's breakdown, not "other"
    (a cold `ssgi report --workers 2` had shown references 0.07 s and other 144 s)."""
    from reports import phases, report

    seen = []

    def run(task):  # the inline executor renders as it is handed the task
        seen.append(phases.current())
        return task.run()

    ex = InlineExecutor(run)
    rep = report.build(["cornell"], tmp_path / "out", cache_dir=tmp_path / "cache",
                       executor=ex, resolution=RES, spp=SPP, repeats=1)
    assert len(seen) == len(ex.submitted) == 6
    assert all(stack == ["references"] for stack in seen), seen
    assert set(rep["generated"]["phases"]) >= set(phases.PHASES)


def test_terminal_progress_follows_worker_events(capsys):
    """The rich view: a row per reference being rendered, from the workers' pass events."""
    from groundtruth.tasks.progress import RichMonitor

    class T:
        key, label = "k" * 64, "cornell indirect1 32x32x16"

    mon = RichMonitor(lambda job: f"job {job}")
    mon.start("LocalCluster", hits=1, misses=1, steps=2, step_name="comparisons")
    mon.event((0.0, {"key": T.key, "label": T.label, "done": 3, "total": 8, "pid": 1,
                     "worker": "tcp://127.0.0.1:1"}))
    assert T.key in mon.rows
    mon.step(0, 2, "a")
    mon.ref_done(T, "tcp://127.0.0.1:1", 1.0)
    assert not mon.rows
    mon.step(2, 2, None)
    mon.close()
    assert "1 reference(s) from the cache, 1 to render" in capsys.readouterr().err
