"""Where Ctrl-C may be raised, and where it waits.

Python raises KeyboardInterrupt between any two bytecodes of the main thread, and three places
cannot take it:

- **a native module's initialisation.** nanobind (Mitsuba, Dr.Jit, OpenImageIO) runs Python
  code while it creates its types; an exception there is a "Critical nanobind error" and an
  abort (exit -6, a core dump), caught once by CI when Ctrl-C came as a report's first
  reference arrived and OpenImageIO was being imported to read it;
- **a weakref callback or a ``__del__``**, run by a garbage collection in the middle of any
  code: Python prints "Exception ignored in ..." with the traceback and drops the interrupt, so
  the command went on;
- **a block that must finish once begun** (:func:`held`): the renames that put a set of images
  in place together.

The CLI's handler (:func:`install`) keeps the interrupt for later in those places and raises it
once the main thread is out of them: at the end of a held block, or, for the first two, by
sending SIGINT to the main thread again from a helper thread that waits for it to leave.
:func:`pending` says whether one is still waiting when a command ends.
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager

from .errors import note_sigint

POLL_S = 0.001  # how often the helper thread looks whether the main thread is out of the way

_held = 0  # depth of held blocks on the main thread
_pending = False  # an interrupt that arrived and is not raised yet


def install() -> None:
    """Take over SIGINT and unraisable exceptions for this process, if SIGINT still has
    Python's default handler (not ignored, as in a cluster's workers, nor someone else's)."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)
        sys.unraisablehook = _on_unraisable


def installed() -> bool:
    return signal.getsignal(signal.SIGINT) is _on_sigint


def pending() -> bool:
    """An interrupt arrived that no code has raised yet (the command ended first)."""
    return _pending


@contextmanager
def held():
    """Ctrl-C waits until the block is over, then is raised (unless the block is leaving with
    an error already, which is then taken for the interrupt, see ``errors.is_interrupt``).
    Without :func:`install`'s handler (the packages used as a library), SIGINT is blocked for
    the block on the main thread instead."""
    global _held, _pending
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if not installed():
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        return
    _held += 1
    try:
        yield
    finally:
        _held -= 1
    if not _held and _pending:
        _pending = False
        raise KeyboardInterrupt


def _on_sigint(signum, frame):
    global _pending
    note_sigint()
    if _held:
        _pending = True  # raised as the held block ends
        return
    if _initialising_native_module(frame):
        _pending = True
        _send_again_when_safe(avoid=None)
        return
    _pending = False
    signal.default_int_handler(signum, frame)


def _on_unraisable(unraisable) -> None:
    global _pending
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        _pending = True
        # raised in here, it would be dropped the same way: wait until the hook has returned
        _send_again_when_safe(avoid=sys._getframe())
        return
    sys.__unraisablehook__(unraisable)


def _send_again_when_safe(avoid) -> None:
    threading.Thread(target=_send_again, args=(avoid,), name="ssgi-sigint-again",
                     daemon=True).start()


def _send_again(avoid) -> None:
    main = threading.main_thread().ident
    while _pending and not _held and _unsafe(sys._current_frames().get(main), avoid):
        time.sleep(POLL_S)
    # a held block raises it itself as it ends; the handler checks the frame again, so
    # one that lands somewhere unsafe after all waits once more
    if _pending and not _held:
        signal.pthread_kill(main, signal.SIGINT)


def _unsafe(frame, avoid) -> bool:
    return _within(frame, avoid) or _initialising_native_module(frame)


def _within(frame, wanted) -> bool:
    while wanted is not None and frame is not None:
        if frame is wanted:
            return True
        frame = frame.f_back
    return False


def _initialising_native_module(frame) -> bool:
    """Whether the main thread is creating or executing an extension module: one of its
    frames runs an ``ExtensionFileLoader`` method (known by its code object, so no frame's
    locals are read, which another thread must not do to a running frame)."""
    from importlib.machinery import ExtensionFileLoader

    loading = {ExtensionFileLoader.create_module.__code__,
               ExtensionFileLoader.exec_module.__code__}
    while frame is not None:
        if frame.f_code in loading:
            return True
        frame = frame.f_back
    return False
