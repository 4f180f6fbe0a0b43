"""A report's comparisons in two halves, so that the second half of a scene's runs side by side.

The first half (:func:`reports.compare.stage` and the cost knob's renders) uses the GL context,
Mitsuba and the reference cache, all of them the calling thread's, and it times the renders.
The second (:func:`reports.compare.evaluate`, the knob's RMSEs, the PNGs) only reads arrays, so
a :class:`Batch` runs it on several threads once a scene's renders are all done.

Never beside a render: llvmpipe rasterizes on every core, so a metric computed during a timed
pass would slow the pass the report publishes. A scene's evaluations wait for the end of its
renders, and the next scene's renders for the end of its evaluations.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor, wait
from collections.abc import Callable

from .phases import busy, parallel

POLL_S = 0.05  # how often the waiting thread wakes for a signal


def default_threads() -> int:
    """One evaluation thread per core: numpy releases the GIL in its array work (HDR-FLIP's
    exposure groups, already threaded, share the cores)."""
    return max(1, os.cpu_count() or 1)


class Slot:
    """The value a queued evaluation returns, once its :class:`Batch` has run."""

    __slots__ = ("value", "done")

    def __init__(self):
        self.value, self.done = None, False

    def set(self, value) -> Slot:
        self.value, self.done = value, True
        return self


class Batch:
    """Evaluations queued by :meth:`add` and run together by :meth:`run`, on up to ``threads``
    threads while the caller waits (:func:`reports.phases.parallel` books their time)."""

    def __init__(self, threads: int | None = None):
        self.threads = default_threads() if threads is None else max(1, int(threads))
        self._queued: list[tuple[Slot, Callable, tuple]] = []

    def add(self, fn: Callable, *args) -> Slot:
        slot = Slot()
        self._queued.append((slot, fn, args))
        return slot

    def run(self) -> None:
        """Run what is queued; the first failure (in the order queued) is raised once every
        evaluation already started has ended, and those not started are dropped. On Ctrl-C the
        same: no other starts, and those running stop at their next phase
        (:func:`reports.phases.phase`)."""
        queued, self._queued = self._queued, []
        if not queued:
            return
        n = min(self.threads, len(queued))
        if n == 1:
            for slot, fn, args in queued:
                slot.set(fn(*args))
            return

        def work(fn, args):
            with busy():
                return fn(*args)

        with parallel(n):
            pool = ThreadPoolExecutor(n, thread_name_prefix="ssgi-evaluate")
            try:
                futures = [(slot, pool.submit(work, fn, args)) for slot, fn, args in queued]
                for slot, fut in futures:
                    # In short waits: a signal may land on any thread, and this one only runs
                    # the SIGINT handler (Ctrl-C) once it wakes.
                    while not wait([fut], timeout=POLL_S).done:
                        pass
                    slot.set(fut.result())
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
