"""Per-pass timing: warm-up, ``ctx.finish()``, median of repeats; GL timer queries where the
driver has them (llvmpipe's are CPU-side and still meaningful; NVIDIA's are GPU time)."""
from __future__ import annotations

import statistics
import time
from contextlib import contextmanager


class PassTimer:
    """Collects one wall-clock (and, where available, GPU) sample per pass per run."""

    def __init__(self, ctx, enabled: bool = True):
        self.ctx, self.enabled = ctx, enabled
        self.wall: dict[str, list[float]] = {}
        self.gpu: dict[str, list[float]] = {}

    @contextmanager
    def measure(self, name: str):
        if not self.enabled:
            yield
            return
        self.ctx.finish()
        query = self.ctx.query(time=True)
        t0 = time.perf_counter()
        with query:
            yield
        self.ctx.finish()
        self.wall.setdefault(name, []).append((time.perf_counter() - t0) * 1e3)
        # llvmpipe sometimes reports 2^32 - 1 ns (an unset 32-bit counter): not a time
        if query.elapsed and query.elapsed != 0xFFFFFFFF:
            self.gpu.setdefault(name, []).append(query.elapsed / 1e6)

    def medians(self) -> dict[str, dict[str, float]]:
        """{pass: {"wall_ms": median, "gpu_ms": median or None, "repeats": n}}."""
        out = {}
        for name, samples in self.wall.items():
            gpu = self.gpu.get(name)
            out[name] = {"wall_ms": statistics.median(samples),
                         "gpu_ms": statistics.median(gpu) if gpu else None,
                         "repeats": len(samples)}
        return out
