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
sending SIGINT to the main thread again from a helper thread that waits for it to leave (one
helper at a time, however often Ctrl-C is pressed; sent once more if the handler has not run
soon after, see :data:`RESEND_AFTER_S`). :func:`settle` ends that when the command
ends: it says whether an interrupt is still waiting, which the caller then reports instead, and
nothing is sent again after it (a late resend would land in the final flush of the output, as
a traceback after the command's last line).
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager

from .errors import clear_sigint, note_sigint

POLL_S = 0.001  # how often the helper thread looks whether the main thread is out of the way
#: When the handler has not run this long after a resend, SIGINT is sent again (these many
#: seconds apart, then no more): one that arrives as the main thread is about to enter a
#: blocking call (the sleep after an import) wakes nothing, and Python runs the handler only
#: once the call returns, 30 s later in a test. A second one interrupts the call.
RESEND_AFTER_S = (0.05, 0.25, 1.0)

_held = 0  # depth of held blocks on the main thread
_pending = False  # an interrupt that arrived and is not raised yet
_in_flight = False  # the helper has sent SIGINT again and the handler has not run for it yet
_closed = False  # the command has ended (settle): nothing is sent again
_helper: threading.Thread | None = None
_send_lock = threading.Lock()  # one helper sends at a time
_previous_hook = None  # the unraisable hook install() found, for everything but Ctrl-C


def install() -> None:
    """Take over SIGINT and unraisable exceptions for this process, if SIGINT still has
    Python's default handler (not ignored, as in a cluster's workers, nor someone else's), and
    start a command's tally afresh (a process may run several, as the fuzzer's worker does)."""
    global _pending, _in_flight, _closed, _previous_hook
    if signal.getsignal(signal.SIGINT) not in (signal.default_int_handler, _on_sigint):
        return
    _pending = _in_flight = _closed = False
    clear_sigint()  # a Ctrl-C of an earlier command is not this one's: its errors are errors
    signal.signal(signal.SIGINT, _on_sigint)
    if sys.unraisablehook is not _on_unraisable:
        _previous_hook = sys.unraisablehook
        sys.unraisablehook = _on_unraisable


def installed() -> bool:
    return signal.getsignal(signal.SIGINT) is _on_sigint


def settle() -> bool:
    """The command has ended: whether an interrupt arrived that no code has raised yet (for
    the caller to report). From here on Ctrl-C is raised where it lands, as Python's own
    handler does, and a resend already on its way is taken as the one reported."""
    global _closed, _pending
    _closed = True  # first: a helper that has not sent yet now will not
    waiting = _in_flight or _pending  # this order: the helper sets the first, then clears the second
    _pending = False
    return waiting


@contextmanager
def held():
    """Ctrl-C waits until the block is over, then is raised as KeyboardInterrupt (from the
    error the block is leaving with, if it is leaving with one: an error caught on the way up
    must not swallow the interrupt with it). Without :func:`install` (the packages used as a
    library) the handler is installed for the outermost block, where SIGINT has Python's
    default handler, and the interrupt, raised, is over (``errors.interrupted`` is False
    again: in a notebook, the errors of the next cell are errors); blocking the signal instead
    does not hold it once another thread is alive, since the kernel then hands it to that
    thread and Python still raises it on the main one."""
    global _held, _pending
    if threading.current_thread() is not threading.main_thread():
        yield  # Python raises Ctrl-C on the main thread only
        return
    borrowed = not _held and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    _held += 1  # first: a SIGINT the moment the handler is in is held already
    leaving = None
    try:
        if borrowed:
            signal.signal(signal.SIGINT, _on_sigint)
        yield
    except BaseException as exc:
        leaving = exc
        raise
    finally:
        came = False
        try:
            if borrowed:  # a second Ctrl-C from here on is raised where it lands
                signal.signal(signal.SIGINT, signal.default_int_handler)
        finally:  # ... and this still runs: no block is left held, no interrupt pending
            _held -= 1
            if not _held:
                # A SystemExit (or a KeyboardInterrupt) leaving the block is not replaced: the
                # interrupt waits for settle() to report it as the command ends (click's Exit
                # is a RuntimeError: the interrupt is raised from it, below)
                exiting = leaving is not None and not isinstance(leaving, Exception)
                came, _pending = _pending, _pending and exiting and not borrowed
                if borrowed:
                    clear_sigint()
                came = came and not exiting
        if came:
            raise KeyboardInterrupt from leaving


def _on_sigint(signum, frame):
    global _pending, _in_flight
    note_sigint()
    resent, _in_flight = _in_flight, False
    if _held:
        _pending = True  # raised as the held block ends
        return
    if _closed:
        if resent:
            return  # settle() reported it already
        signal.default_int_handler(signum, frame)
    if _unsafe(frame):  # a second Ctrl-C inside the unraisable hook would be dropped there too
        _pending = True
        _send_again_when_safe()
        return
    _pending = False
    signal.default_int_handler(signum, frame)


def _on_unraisable(unraisable) -> None:
    global _pending
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        if not _closed:  # once the command has ended there is nothing left to interrupt
            _pending = True  # raised in here, dropped the same way: sent once the hook returned
            _send_again_when_safe()
        return
    (_previous_hook or sys.__unraisablehook__)(unraisable)


def _send_again_when_safe() -> None:
    global _helper
    if _helper is not None and _helper.is_alive():
        return
    helper = threading.Thread(target=_send_again, name="ssgi-sigint-again", daemon=True)
    try:
        helper.start()
    except RuntimeError:
        # no thread to be had (a process limit): the interrupt stays pending for the end of a
        # held block or settle(); raised from here it would reach a module's initialisation
        return
    _helper = helper  # after start(): one that failed had kept every later helper from starting


def _send_again() -> None:
    global _helper, _pending, _in_flight
    main = threading.main_thread().ident
    with _send_lock:
        while _pending and not _closed:
            while _pending and not _held and not _closed and _unsafe(
                    sys._current_frames().get(main)):
                time.sleep(POLL_S)
            if _held:
                break  # the held block raises it itself as it ends
            _in_flight = True  # before the check: settle() reads it first
            if _pending and not _held and not _closed:
                # the handler checks the frame again, so one that lands somewhere unsafe
                # after all waits once more
                _pending = False
                signal.pthread_kill(main, signal.SIGINT)
                _wait_for_the_handler(main)
            else:
                _in_flight = False
    _helper = None
    if _pending and not _closed and not _held:  # it came again as this helper was leaving
        _send_again_when_safe()


def _wait_for_the_handler(main) -> None:
    resends, since = list(RESEND_AFTER_S), time.monotonic()
    while _in_flight and not _closed:
        time.sleep(POLL_S)  # at least POLL_S, more on a busy machine: the clock counts
        if resends and time.monotonic() - since >= resends[0]:
            resends.pop(0)
            since = time.monotonic()
            if _in_flight and not _closed:  # one SIGINT, however many were sent, runs it once
                signal.pthread_kill(main, signal.SIGINT)


def _unsafe(frame) -> bool:
    """Whether the main thread is creating or executing an extension module (one of its frames
    runs an ``ExtensionFileLoader`` method) or is in the unraisable hook: known by the frames'
    code objects, so no frame's locals are read (another thread must not read a running
    frame's) and none is kept (a kept hook frame would keep the object being finalised)."""
    from importlib.machinery import ExtensionFileLoader

    unsafe = {ExtensionFileLoader.create_module.__code__,
              ExtensionFileLoader.exec_module.__code__, _on_unraisable.__code__}
    while frame is not None:
        if frame.f_code in unsafe:
            return True
        frame = frame.f_back
    return False
