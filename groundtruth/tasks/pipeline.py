"""Running client steps once the references they need are resolved.

With :class:`~.executors.SerialExecutor` the steps simply run in order and each renders its own
missing reference in-process (the behaviour from before the task layer). With a distributed
executor:

1. every job's reference requests are prepared on the client (keys fixed, input validated);
2. the cache is checked for every distinct key, under that key's lock, *before* anything is
   submitted; only the misses become tasks;
3. as tasks finish, the client writes each entry into the cache (temporary, read back and
   checked field by field, rename) and serves it to the steps through
   :func:`groundtruth.reference.provided`, so ``get_reference`` inside a step is answered from
   memory; a task that failed is raised by the ``get_reference`` that asks for it, just where a
   serial render would have raised;
4. a step runs as soon as its references are in (``ordered=True``: also after every earlier
   step), so the client's GL work overlaps the cluster's renders -- unless a worker runs on
   this machine (``executor.overlap`` false, e.g. ``--workers N``): then the steps wait for
   every reference, so that the method timings they measure are not taken beside renders.

Every wait is bounded: a cluster that has had no worker for ``NO_WORKER_TIMEOUT_S``, or whose
tasks have reported no finished pass for ``STALL_TIMEOUT_S`` (``$SSGI_TASK_STALL_S``), ends the
run with a :class:`TaskError`.
"""
from __future__ import annotations

import math
import os
import time
from collections import Counter
from contextlib import nullcontext
from collections.abc import Callable, Sequence

from scenes.errors import InputError

from .executors import NO_WORKER_TIMEOUT_S
from .progress import NullMonitor
from .units import PROGRESS_TOPIC, ReferenceTask

POLL_S = 0.5
STALL_ENV = "SSGI_TASK_STALL_S"
#: A run whose tasks report no pass (and no result) for this long ends: a hung worker
#: (``$SSGI_TASK_STALL_S`` overrides it; :func:`stall_timeout_s`).
STALL_TIMEOUT_S = 1800.0


def stall_timeout_s() -> float:
    """``$SSGI_TASK_STALL_S`` or :data:`STALL_TIMEOUT_S`: a positive finite number of seconds.
    It had been read at import: a word there was an internal error in every command, and NaN
    switched the watchdog off without a word."""
    text = os.environ.get(STALL_ENV, "").strip()
    if not text:
        return STALL_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"${STALL_ENV} must be a positive finite number of seconds; "
                         f"got {text[:60]!r}")
    return value


class TaskError(RuntimeError):
    """A reference task failed on the cluster (raised, or its worker died too often)."""


def run_jobs(jobs: Sequence, step: Callable, *, executor, needs: Callable | None = None,
             ordered: bool = False, on_start: Callable | None = None, monitor=None,
             step_name: str = "steps", force: bool = False,
             waiting: Callable | None = None) -> list:
    """``[step(job) for job in jobs]``, with the references of ``needs(job)`` (a list of
    :class:`groundtruth.reference.Prepared`) resolved by ``executor`` first.

    ``waiting``: a context manager factory around the client's own reference work in a
    distributed run (the cache check, submitting, waiting for the cluster, storing what it
    sends), so a caller that tallies its time (``ssgi report``'s phases) books it as
    references, not as time unaccounted for."""
    if not getattr(executor, "distributed", False) or needs is None:
        out = []
        for i, job in enumerate(jobs):
            if on_start:
                on_start(i, job)
            out.append(step(job))
        return out
    return _distributed(list(jobs), step, executor, needs, ordered, on_start,
                        monitor or NullMonitor(), step_name, force, waiting or nullcontext)


def _precheck(unique: dict, force: bool) -> tuple[dict, list]:
    from groundtruth.reference import lookup

    table, misses = {}, []
    if force:
        return table, list(unique.values())
    for key, p in unique.items():
        with p.cache.locked(key):
            ref = lookup(p, stacklevel=4)
        if ref is None:
            misses.append(p)
        else:
            table[key] = ref
    return table, misses


def _distributed(jobs, step, executor, needs, ordered, on_start, monitor, step_name, force,
                 waiting):
    from groundtruth.reference import provided, store_exr_bytes

    stall_s = stall_timeout_s()  # bad input before any task is sent
    plans = [[p for p in needs(job)] for job in jobs]
    unique = {}
    for ps in plans:
        for p in ps:
            unique.setdefault(p.key, p)
    with waiting():
        table, misses = _precheck(unique, force)
    refcount = Counter(k for ps in plans for k in {p.key for p in ps})
    monitor.start(executor.description, hits=len(table), misses=len(misses),
                  steps=len(jobs), step_name=step_name)
    activity = [time.monotonic()]  # the last pass or result from the cluster

    def on_event(event):
        activity[0] = time.monotonic()
        monitor.event(event)

    executor.subscribe(PROGRESS_TOPIC, on_event)  # the workers' per-pass events
    with waiting():
        futures = executor.submit([ReferenceTask.of(p) for p in misses])
    results = [None] * len(jobs)
    pending = list(range(len(jobs)))
    done = 0
    idle_since = None

    def collect(fut):
        task = futures.pop(fut)
        try:
            res = fut.result()
            table[task.key] = store_exr_bytes(unique[task.key], res.data)
            monitor.ref_done(task, res.worker, res.seconds)
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 - re-raised where a step asks for it
            reason = " ".join(str(exc).split()) or type(exc).__name__
            table[task.key] = TaskError(f"{task.label} failed on the cluster: "
                                        f"{type(exc).__name__}: {reason}")
            table[task.key].__cause__ = exc
            monitor.ref_done(task, None, None)
        finally:
            fut.release()

    try:
        with provided(table):
            overlap = getattr(executor, "overlap", True)
            while pending:
                ready = [i for i in pending if all(p.key in table for p in plans[i])]
                if not overlap and futures:
                    ready = []  # workers on this machine: no timed step beside their renders
                if ordered:
                    ready = ready[:1] if ready and ready[0] == pending[0] else []
                for i in ready:
                    if on_start:
                        on_start(done, jobs[i])
                    monitor.step(done, len(jobs), jobs[i])
                    results[i] = step(jobs[i])
                    done += 1
                    pending.remove(i)
                    for key in {p.key for p in plans[i]}:
                        refcount[key] -= 1
                        if refcount[key] == 0:
                            table.pop(key, None)  # its last user is done: free the images
                    with waiting():
                        for fut in executor.wait(futures, 0):
                            collect(fut)  # store what came in meanwhile, early
                if ready:
                    continue
                if not futures:
                    raise RuntimeError("internal error: a step waits for a reference that was "
                                       "never submitted")
                with waiting():
                    finished = executor.wait(futures, POLL_S)
                    for fut in finished:
                        collect(fut)
                if finished:
                    idle_since = None
                    activity[0] = time.monotonic()
                elif time.monotonic() - activity[0] > stall_s:
                    raise TaskError(f"no reference task has finished a pass for "
                                    f"{stall_s:g} s (${STALL_ENV}); "
                                    f"{len(futures)} left: "
                                    f"{', '.join(t.label for t in futures.values())}")
                elif not executor.workers():
                    idle_since = idle_since or time.monotonic()
                    if time.monotonic() - idle_since > NO_WORKER_TIMEOUT_S:
                        raise TaskError(f"the cluster has had no worker for "
                                        f"{NO_WORKER_TIMEOUT_S:.0f} s; {len(futures)} "
                                        "reference task(s) left undone")
                else:
                    idle_since = None
        monitor.step(len(jobs), len(jobs), None)
        return results
    finally:
        if futures:
            try:
                executor.client.cancel(list(futures))
            except Exception:  # noqa: BLE001 - cleanup on the way out
                pass
        monitor.close()


def resolve_references(prepared: Sequence, *, executor, monitor=None, force=False) -> list:
    """The references of ``prepared`` (each a Reference, or the TaskError of its render), in
    order: cache hits read, misses rendered by ``executor`` (what ``ssgi reference`` runs)."""
    from groundtruth.reference import get_prepared

    def fetch(p):
        try:
            return get_prepared(p)
        except TaskError as exc:
            return exc

    return run_jobs(list(prepared), fetch, executor=executor, needs=lambda p: [p],
                    ordered=True, monitor=monitor, step_name="references", force=force)
