"""Per-pass timing: warm-up, ``ctx.finish()``, median of repeats; GL timer queries where the
driver has them. NVIDIA's are GPU time. llvmpipe's are not a pass's cost: against the wall
time of the same pass in the library's report they read down to 0.0001x for the shadow maps,
0.05-0.14x for SSGI and 0.004-0.99x for SSR (0.98-0.99x for SSAO, GTAO and SSDO), so on
llvmpipe only the wall time counts."""
from __future__ import annotations

import statistics
import time
from contextlib import contextmanager


class Sample:
    """One run of a pass. A pass that reused its last result (the shadow atlas of an unchanged
    frame) calls :meth:`reused` with what that result cost when it was made: the run then
    counts that cost, not the near-zero time of reusing it, so a method's seconds stay the
    seconds it needs."""

    def __init__(self):
        self.cost: tuple[float, float | None] | None = None

    def reused(self, wall_ms: float, gpu_ms: float | None) -> None:
        self.cost = (wall_ms, gpu_ms)


class PassTimer:
    """Collects one wall-clock (and, where available, GPU) sample per pass per run."""

    def __init__(self, ctx, enabled: bool = True):
        self.ctx, self.enabled = ctx, enabled
        self.wall: dict[str, list[float]] = {}
        self.gpu: dict[str, list[float]] = {}
        self.reuses: dict[str, int] = {}
        self.last: dict[str, tuple[float, float | None]] = {}  # the latest measured run

    @contextmanager
    def measure(self, name: str, *, always: bool = False):
        """Time the block into the pass's samples (while enabled). ``always``: time it in a
        warm-up run too, into :attr:`last` only (what a pass that reuses its result is told
        its result cost)."""
        sample = Sample()
        if not (self.enabled or always):
            yield sample
            return
        self.ctx.finish()
        query = self.ctx.query(time=True)
        t0 = time.perf_counter()
        with query:
            yield sample
        self.ctx.finish()
        if sample.cost is not None:
            if self.enabled:
                wall, gpu = sample.cost
                self.reuses[name] = self.reuses.get(name, 0) + 1
                self.wall.setdefault(name, []).append(wall)
                if gpu is not None:
                    self.gpu.setdefault(name, []).append(gpu)
            return
        self.last[name] = ((time.perf_counter() - t0) * 1e3, gpu_ms(query))
        if self.enabled:
            self.wall.setdefault(name, []).append(self.last[name][0])
            if self.last[name][1] is not None:
                self.gpu.setdefault(name, []).append(self.last[name][1])

    def discard(self) -> None:
        """Forget the samples so far (a warm-up run's); :attr:`last` stays, as in a warm-up."""
        self.wall.clear()
        self.gpu.clear()
        self.reuses.clear()

    def medians(self) -> dict[str, dict[str, float]]:
        """{pass: {"wall_ms": median, "gpu_ms": median or None, "repeats": n}}, and
        ``"reused": k`` when k of the n runs reused the pass's last result at its recorded
        cost."""
        out = {}
        for name, samples in self.wall.items():
            gpu = self.gpu.get(name)
            out[name] = {"wall_ms": statistics.median(samples),
                         "gpu_ms": statistics.median(gpu) if gpu else None,
                         "repeats": len(samples)}
            if self.reuses.get(name):
                out[name]["reused"] = self.reuses[name]
        return out


def gpu_ms(query) -> float | None:
    # llvmpipe sometimes reports 2^32 - 1 ns (an unset 32-bit counter): not a time
    return query.elapsed / 1e6 if query.elapsed and query.elapsed != 0xFFFFFFFF else None
