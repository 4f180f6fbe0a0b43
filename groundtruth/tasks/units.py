"""The work units that travel: a scene by reference and one reference render.

A :class:`ReferenceTask` is small and picklable: the scene is named (built-in name or XML path,
resolution, parameters) and re-loaded by the worker, which checks that it computes the same
cache key as the client (same scene content hash, Mitsuba version and variant family), so a
worker with another copy of the scene or another Mitsuba never fills the client's cache with a
wrong entry. The result is the finished cache entry as EXR bytes (ZIP-compressed, metadata in
the header): about 12 MB for ``indirect1`` at 256x256, against 56 MB of raw float32 layers.
"""
from __future__ import annotations

import os
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

import scenes
from scenes.errors import InputError

#: Worker -> client event topic: {"key", "label", "done", "total", "pid", "worker"}.
PROGRESS_TOPIC = "ssgi-progress"
#: Overrides the Dr.Jit thread count of a worker process (set by ``--workers N``).
THREADS_ENV = "SSGI_DRJIT_THREADS"
#: Rough relative cost per sample, for the longest-first submission order.
COST = {"indirect1": 4, "full": 3, "ao": 1, "direct": 1}
#: One reference task at a time per process. Dr.Jit's thread count belongs to the process
#: (:func:`drjit_threads`), and Mitsuba 3.9 deadlocks reading an EXR texture while another task
#: of the same worker has set it to 1 (a plain ``dask worker`` runs 2 task threads on 2 cores);
#: two threads importing Mitsuba at once also found it half set up. A worker's other task
#: threads wait here: Dr.Jit's own pool is what renders in parallel.
_RENDER_LOCK = threading.Lock()


@dataclass(frozen=True)
class SceneRef:
    """How a worker loads the client's scene: by name or path, never by pickled Mitsuba state."""

    spec: str  # a built-in name or an absolute XML path
    resolution: tuple[int, int]
    parameters: tuple[tuple[str, str], ...]
    content_hash: str
    name: str

    @classmethod
    def of(cls, loaded) -> SceneRef:
        info = loaded.source.info
        spec = info.name if info is not None else str(loaded.source.path)
        return cls(spec, tuple(loaded.resolution), tuple(sorted(loaded.parameters.items())),
                   loaded.content_hash, loaded.name)

    def load(self):
        loaded = _load(self.spec, self.resolution, self.parameters)
        if loaded.content_hash != self.content_hash:
            raise RuntimeError(f"scene {self.spec} on this worker has content hash "
                               f"{loaded.content_hash[:12]}, the client's {self.content_hash[:12]}:"
                               " the worker has another copy of the scene or its files")
        return loaded


_SHELF = scenes.SceneShelf(maxsize=8)  # this worker process's scenes


def _load(spec, resolution, parameters):
    return _SHELF.get((spec, resolution, parameters), lambda: scenes.load(
        spec, resolution=resolution, parameters=dict(parameters)))


def forget_scenes() -> None:
    """Drop this worker's kept scenes (the next task loads its scene anew)."""
    _SHELF.clear()


@dataclass(frozen=True)
class ReferenceResult:
    key: str
    data: bytes  # the complete cache entry (EXR)
    seconds: float  # on the worker, load + render + encode
    worker: str
    pid: int


@dataclass(frozen=True)
class ReferenceTask:
    """One component of one scene; :meth:`run` executes on a worker (or anywhere)."""

    scene: SceneRef
    settings: object  # groundtruth.render.RenderSettings (frozen, picklable)
    key: str

    @classmethod
    def of(cls, prepared) -> ReferenceTask:
        return cls(SceneRef.of(prepared.loaded), prepared.settings, prepared.key)

    @property
    def label(self) -> str:
        w, h = self.scene.resolution
        return f"{self.scene.name} {self.settings.component} {w}x{h}x{self.settings.spp}"

    @property
    def cost(self) -> int:
        w, h = self.scene.resolution
        return w * h * self.settings.spp * COST.get(self.settings.component, 1)

    def run(self, renders_by_host: dict | None = None) -> ReferenceResult:
        with _RENDER_LOCK:  # the result's seconds are the task's own, not its wait here
            return self._run(renders_by_host, time.perf_counter())

    def _run(self, renders_by_host: dict | None, t0: float) -> ReferenceResult:
        from groundtruth.cache import cache_key, key_fields
        from groundtruth.reference import Prepared, render_exr_bytes
        from scenes.mitsuba_variant import choose_variant

        worker = _worker()
        # Loaded at the process's own thread count: Mitsuba 3.9 deadlocks reading an EXR
        # texture (its OpenEXR pool waits on Dr.Jit's) after drjit.set_thread_count(1). The
        # shelf may hand back a scene whose Mitsuba objects it released: those load here too,
        # not lazily inside the render below.
        loaded = self.scene.load()
        loaded.mitsuba  # noqa: B018 - the load, before the thread count drops
        fields = key_fields(loaded.content_hash, self.settings, choose_variant())
        if cache_key(fields) != self.key:
            raise RuntimeError(f"{self.label}: this worker would key the entry differently "
                               f"(mitsuba {fields['mitsuba_version']}, variant family "
                               f"{fields['variant_family']}): it must run the client's versions")
        address = worker.address if worker is not None else "local"

        def progress(done, total):
            _emit(worker, {"key": self.key, "label": self.label, "done": done, "total": total,
                           "pid": os.getpid(), "worker": address})

        progress(0, self.settings.passes)
        with drjit_threads(thread_limit(worker, renders_by_host)):
            data = render_exr_bytes(Prepared(loaded, self.settings, fields, self.key, None),
                                    progress=progress)
        return ReferenceResult(self.key, data, time.perf_counter() - t0, address, os.getpid())


def run_reference_task(task: ReferenceTask, renders_by_host=None) -> ReferenceResult:
    """The function submitted to Dask (a module-level function pickles by reference)."""
    return task.run(renders_by_host)


def _worker():
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None


def _emit(worker, msg: dict) -> None:
    if worker is not None:
        worker.log_event(PROGRESS_TOPIC, msg)


def host_of(address: str) -> str:
    """'tcp://127.0.0.1:4242' -> '127.0.0.1'."""
    rest = address.split("://", 1)[-1]
    return rest.rsplit(":", 1)[0].strip("[]")


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def thread_limit(worker, renders_by_host: dict | None) -> int | None:
    """Dr.Jit's pool for a render on a worker, so that renders x threads <= cores on each
    host: ``$SSGI_DRJIT_THREADS``, else cores // (the worker processes on this host, as the
    client saw the cluster: each renders one reference at a time, :data:`_RENDER_LOCK`), else
    all cores; None (leave it) outside a worker. Dr.Jit 1.5 reads no environment variable for
    this: ``drjit.set_thread_count`` sets it per process."""
    env = drjit_threads_env()
    if env is not None:
        return env
    if worker is None:
        return None
    busy = (renders_by_host or {}).get(host_of(worker.address)) or 1
    return max(1, cores() // max(1, int(busy)))


def drjit_threads_env() -> int | None:
    """``$SSGI_DRJIT_THREADS`` as a worker reads it: a whole number of threads >= 1, or None
    when unset (a word had been a ValueError inside the render, 0 silently 1). A LocalCluster
    sets it for its workers; a remote worker reads its own environment, never the client's."""
    text = os.environ.get(THREADS_ENV, "").strip()
    if not text:
        return None
    if not (text.isascii() and text.isdigit()) or int(text) < 1:  # int() refuses "²"
        raise InputError(f"${THREADS_ENV} must be a whole number of threads >= 1; "
                         f"got {text[:60]!r}")
    return int(text)


@contextmanager
def drjit_threads(n: int | None):
    """Dr.Jit's thread count set to ``n`` within the block (restored after it)."""
    if n is None:
        yield None
        return
    import drjit as dr

    before = dr.thread_count()
    dr.set_thread_count(n)
    try:
        yield n
    finally:
        dr.set_thread_count(before)
