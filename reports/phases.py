"""Where a report's time goes: wall seconds per phase, summed over its comparisons.

``with phase("gl"): ...`` adds the block's wall time to the phase; :func:`collect` starts a
fresh tally for one run and returns it. The phases: ``references`` (cache reads, or Mitsuba when
one is missing, or waiting for a cluster's renders), ``gl`` (the rasterizer's renders, the cost
knob's included), ``metrics`` (image metrics, noise floors, budget, blame, broken outputs),
``flip`` (HDR-FLIP), ``images`` (PNGs), ``io`` (the report's JSON, HTML and Markdown). Nested
phases count in the inner one only.

Threads. The tally is the wall time of the thread that called :func:`collect`. Work it hands
to other threads runs inside :func:`parallel`, which that thread waits in: there the others'
phases are thread-seconds, and the block's wall time is shared among them in proportion to
what each thread spent in each (the rest of their busy time, outside any phase, stays
"other"). So the phases still add up to no more than the run, and :attr:`Tally.parallel` keeps
what the threads spent themselves.
"""
from __future__ import annotations

import threading
import time
from contextlib import contextmanager

from scenes.errors import interrupted

PHASES = ("references", "gl", "metrics", "flip", "images", "io")


class Tally(dict):
    """Wall seconds per phase; ``parallel``: the :func:`parallel` blocks' threads, wall time,
    busy thread-seconds and thread-seconds per phase (summed over the blocks)."""

    def __init__(self):
        super().__init__({p: 0.0 for p in PHASES})
        self.parallel = {"blocks": 0, "threads": 0, "wall": 0.0, "busy": 0.0,
                         "phases": {p: 0.0 for p in PHASES}}


_tally: Tally | None = None
_owner: int | None = None  # the thread whose wall time the tally is
_worker: dict[str, float] | None = None  # other threads' phase seconds inside parallel()
_busy = [0.0]  # other threads' busy seconds inside parallel()
_lock = threading.Lock()
_local = threading.local()  # each thread's open phases: [name, start, seconds in inner ones]


def _stack() -> list[list]:
    stack = getattr(_local, "stack", None)
    if stack is None:
        stack = _local.stack = []
    return stack


def current() -> list[str]:
    """The phases open on this thread, outermost first."""
    return [entry[0] for entry in _stack()]


@contextmanager
def phase(name: str):
    if name not in PHASES:
        raise ValueError(f"phase must be one of {', '.join(PHASES)}; got {name!r}")
    if interrupted() and threading.current_thread() is not threading.main_thread():
        # Ctrl-C reaches the main thread only: a worker stops at its next phase instead of
        # finishing its evaluation (HDR-FLIP at 1024x1024 takes seconds)
        raise KeyboardInterrupt
    stack = _stack()
    entry = [name, time.perf_counter(), 0.0]
    stack.append(entry)
    try:
        yield
    finally:
        stack.pop()
        spent = time.perf_counter() - entry[1]
        with _lock:
            if threading.get_ident() == _owner:
                target = _tally
            else:
                target = _worker
            if target is not None:
                target[name] = target.get(name, 0.0) + spent - entry[2]
        if stack:
            stack[-1][2] += spent


@contextmanager
def parallel(threads: int):
    """A block in which this thread waits for ``threads`` others to do work that books phases
    (each piece of it inside :func:`busy`); see the module docstring."""
    global _worker
    with _lock:
        if _worker is not None:
            raise RuntimeError("parallel() blocks do not nest")
        _worker, _busy[0] = {}, 0.0
    t0 = time.perf_counter()
    try:
        yield
    finally:
        wall = time.perf_counter() - t0
        with _lock:
            spent, busy, _worker = _worker, _busy[0], None
        stack = _stack()
        if stack:
            stack[-1][2] += wall  # an enclosing phase of this thread: not its own time
        if _tally is not None and threading.get_ident() == _owner:
            par = _tally.parallel
            par["blocks"] += 1
            par["threads"] = max(par["threads"], int(threads))
            par["wall"] += wall
            par["busy"] += busy
            for name, seconds in spent.items():
                par["phases"][name] += seconds
                if busy > 0:
                    _tally[name] += wall * min(seconds / busy, 1.0)


@contextmanager
def busy():
    """One piece of a :func:`parallel` block's work, on one of its threads."""
    t0 = time.perf_counter()
    try:
        yield
    finally:
        with _lock:
            _busy[0] += time.perf_counter() - t0


@contextmanager
def collect():
    """A fresh tally for the block, of this thread's wall time: yields the :class:`Tally`."""
    global _tally, _owner
    outer = _tally, _owner
    _tally, _owner = Tally(), threading.get_ident()
    try:
        yield _tally
    finally:
        _tally, _owner = outer
