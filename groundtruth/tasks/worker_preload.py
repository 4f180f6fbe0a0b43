"""Set-up of the workers ``--workers N`` starts (Dask's ``preload``): they ignore SIGINT.

Ctrl-C in a terminal reaches the whole process group, the embedded workers too: each printed a
KeyboardInterrupt traceback while the client, which alone handles it, closed the cluster. The
client's own handler is left alone, so a Ctrl-C while the cluster starts is never lost; a
worker that has not run this yet can still print one.
"""
from __future__ import annotations

import signal
import threading


def dask_setup(worker) -> None:  # noqa: ARG001 - Dask's preload interface
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
