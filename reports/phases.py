"""Where a report's time goes: wall seconds per phase, summed over its comparisons.

``with phase("gl"): ...`` adds the block's wall time to the phase; :func:`collect` starts a
fresh tally for one run and returns it. The phases: ``references`` (cache reads, or Mitsuba when
one is missing, or waiting for a cluster's renders), ``gl`` (the rasterizer's renders, the cost
knob's included), ``metrics`` (image metrics, noise floors, budget, blame, broken outputs),
``flip`` (HDR-FLIP), ``images`` (PNGs), ``io`` (the report's JSON, HTML and Markdown). Nested
phases count in the inner one only.
"""
from __future__ import annotations

import time
from contextlib import contextmanager

PHASES = ("references", "gl", "metrics", "flip", "images", "io")
_tally: dict[str, float] | None = None
_stack: list[list] = []


@contextmanager
def phase(name: str):
    if name not in PHASES:
        raise ValueError(f"phase must be one of {', '.join(PHASES)}; got {name!r}")
    entry = [name, time.perf_counter(), 0.0]  # name, start, seconds spent in inner phases
    _stack.append(entry)
    try:
        yield
    finally:
        _stack.pop()
        spent = time.perf_counter() - entry[1]
        if _tally is not None:
            _tally[name] = _tally.get(name, 0.0) + spent - entry[2]
        if _stack:
            _stack[-1][2] += spent


@contextmanager
def collect():
    """A fresh tally for the block: yields the dict the phases fill (seconds)."""
    global _tally
    outer, _tally = _tally, {p: 0.0 for p in PHASES}
    try:
        yield _tally
    finally:
        _tally = outer
