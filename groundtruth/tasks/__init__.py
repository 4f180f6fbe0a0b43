"""The task layer: reports, sweeps and references as work units run by an executor.

Work units (:mod:`.units`):

``ReferenceTask``
    one Mitsuba component of one scene at fixed settings (the heavy unit). It carries how to
    load the scene (a built-in name or an XML path, resolution, parameters) and the scene's
    content hash, never a loaded scene; it returns the finished cache entry as EXR bytes.
method render, comparison, sweep point
    the client steps (:func:`reports.compare.compare`, :func:`reports.sweep.run`'s point):
    the moderngl/EGL renderer, the metrics, the images. They run on the client, in the
    process that owns the GL context, once the references they need are resolved.

Executors (:mod:`.executors`):

``SerialExecutor``
    in-process and lazy (the default): nothing is resolved ahead, each client step's
    ``get_reference`` looks the cache up and renders a miss itself, under the key's file
    lock, exactly as before the task layer.
``DaskExecutor``
    a ``distributed.Client`` (``--scheduler ADDRESS`` or an embedded ``LocalCluster`` from
    ``--workers N``). The client checks the cache for every reference the run needs before
    anything is submitted, submits the misses only (``retries=``; tasks of a lost worker are
    rescheduled by the scheduler), and alone writes the cache: the EXR bytes that come back are
    written to a temporary, read back, checked field by field against the request and renamed
    into place. Client steps run as soon as their references have arrived
    (:mod:`.pipeline`), so the client's GL work overlaps the cluster's renders; with a worker
    on this machine (``--workers N``) they wait for all of them instead, so that the method
    timings are not measured beside Mitsuba renders.

Where the GL work runs: on the client. A GL context belongs to one process, workers need no
EGL driver, a method render costs milliseconds against seconds to minutes for a reference,
and the report's method timings (and a sweep's Mitsuba fit, timed against them) must come from
one machine to be comparable.
"""
from .executors import DaskExecutor, SerialExecutor, open_executor
from .pipeline import run_jobs
from .units import ReferenceResult, ReferenceTask, SceneRef

__all__ = ["DaskExecutor", "SerialExecutor", "open_executor", "run_jobs", "ReferenceTask",
           "ReferenceResult", "SceneRef"]
