"""Ctrl-C in the places Python cannot raise it (``scenes.interrupts``), each forced without a
race: the interrupt is raised once the main thread is out of them, and the command ends with
exit 130 and its one line, with no traceback and no abort.

Each runs a small click command inside the real crash boundary (``ssgi.common.run_guarded``,
or ``ssgi.main`` where its final flush matters) in a process of its own, as ``ssgi`` does, or
the packages as a library with no handler installed; SIGINT is raised from within the place
itself.
"""
from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from tests.helpers import REPO

PRELUDE = """
import enum, os, signal, sys, threading, time, weakref
import click
from ssgi.common import run_guarded
from scenes import interrupts
"""
RUN = "\nsys.exit(run_guarded(command, sys.argv[1:]))\n"

WEAKREF_CALLBACK = PRELUDE + """
@click.command()
@click.option("--then", type=float)
def command(then):
    class Thing:
        pass
    thing = Thing()
    # as a garbage collection runs a WeakSet's callback in the middle of other code
    keep = weakref.ref(thing, lambda ref: signal.raise_signal(signal.SIGINT))
    del thing
    time.sleep(then)
    print("went on")
""" + RUN

NATIVE_IMPORT = PRELUDE + """
create = enum.EnumType._create_

def create_with_ctrl_c(*args, **kwargs):
    if "<frozen importlib" in sys._getframe(2).f_code.co_filename:
        signal.raise_signal(signal.SIGINT)  # as nanobind creates one of its enum types
    return create(*args, **kwargs)

enum.EnumType._create_ = create_with_ctrl_c

@click.command()
def command():
    import OpenImageIO
    print("imported", OpenImageIO.__name__)
    time.sleep(30)
    print("went on")
""" + RUN

HELD_BLOCK = PRELUDE + """
@click.command()
def command():
    # a thread that does not block SIGINT: the kernel gives a process-wide signal to it while
    # the main thread blocks it, so a held block cannot rely on the main thread's mask
    threading.Thread(target=time.sleep, args=(30,), daemon=True).start()
    with interrupts.held():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)
        print("finished the held block")
    print("went on")
""" + RUN

# Through the real entry point, with stdout buffered and its pipe full: main()'s final flush
# waits for the reader, and an interrupt that settle() reported must not be sent again there
AT_THE_END = PRELUDE + """
import ssgi

@click.command()
def command():
    os.write(1, b"x" * 65536)  # the output so far fills the pipe
    sys.stdout.write("the end of the table")  # buffered: main()'s final flush writes it
    class Thing:
        pass
    thing = Thing()
    keep = weakref.ref(thing, lambda ref: signal.raise_signal(signal.SIGINT))
    del thing  # Ctrl-C in a collection's callback as the command ends

ssgi.cli = command
ssgi.main([])
"""

# A fresh Ctrl-C once the command is over, while main()'s final flush waits for the reader
IN_THE_FLUSH = PRELUDE + """
import ssgi

@click.command()
def command():
    os.write(1, b"x" * 65536)  # the output so far fills the pipe
    sys.stdout.write("the end of the table")  # buffered: main()'s final flush writes it

ssgi.cli = command
ssgi.main([])
"""

# The helper, waiting for a main thread that is in a held block: the block raises the
# interrupt itself as it ends, so the helper leaves (it had polled without sleeping)
HELPER_IN_A_HELD_BLOCK = """
import threading, time
from scenes import interrupts
interrupts.install()

def helpers():
    return [t for t in threading.enumerate() if t.name == "ssgi-sigint-again" and t.is_alive()]

try:
    with interrupts.held():
        interrupts._pending = True  # as the handler leaves it for an unsafe place
        interrupts._send_again_when_safe()
        end = time.monotonic() + 2.0
        while helpers() and time.monotonic() < end:
            time.sleep(0.01)
        print("helper alive" if helpers() else "helper gone")
except KeyboardInterrupt:
    print("raised as the block ended")
"""

# Ctrl-C held down while a native module initialises: many signals, one helper
MANY_DURING_INIT = PRELUDE + """
create = enum.EnumType._create_
helpers = []

def create_with_ctrl_c(*args, **kwargs):
    if "<frozen importlib" in sys._getframe(2).f_code.co_filename and not helpers:
        for _ in range(20):
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.005)
            helpers.append(sum(t.name == "ssgi-sigint-again" for t in threading.enumerate()))
    return create(*args, **kwargs)

enum.EnumType._create_ = create_with_ctrl_c

@click.command()
def command():
    try:
        import OpenImageIO
        time.sleep(30)
    finally:
        print("helpers", max(helpers))
""" + RUN

# Unraisable exceptions that are not Ctrl-C go to the hook that was there before
OTHER_UNRAISABLE = PRELUDE + """
import gc
sys.unraisablehook = lambda u: print("earlier hook:", u.exc_type.__name__)

@click.command()
def command():
    class Noisy:
        def __del__(self):
            raise ValueError("in __del__")
    Noisy()
    gc.collect()
""" + RUN

# A held block in a library use of the packages (no install()), with another thread alive and
# a nested block: the signal waits for the outer block's end
LIBRARY_HELD = """
import os, signal, threading, time
from scenes import interrupts
threading.Thread(target=time.sleep, args=(30,), daemon=True).start()
try:
    with interrupts.held():
        with interrupts.held():
            pass
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)
        print("finished the held block")
except KeyboardInterrupt:
    print("raised after it")
"""

# Ctrl-C between the renames that put a set of images in place (reports/staging.py)
RENAMES = PRELUDE + """
from pathlib import Path
from reports import staging

replace = os.replace
def replace_with_ctrl_c(src, dst):
    replace(src, dst)
    signal.raise_signal(signal.SIGINT)  # after the first rename, as every later one
os.replace = replace_with_ctrl_c

@click.command()
@click.argument("where", type=Path)
@click.argument("how")
def command(where, how):
    out = where / "out"
    out.mkdir()
    (out / "images").mkdir()
    (out / "images" / "old.png").write_text("old")
    if how == "together":
        def write(stage):
            for name in ("a.png", "b.png", "c.png"):
                (stage / name).write_text("new")
        staging.write_together(out, write)
    else:
        stage = where / "stage"
        stage.mkdir()
        (stage / "new.png").write_text("new")
        staging.swap_in(stage, out / "images")
    print("went on")
""" + RUN


# A second Ctrl-C while the unraisable hook runs (a key held down, or one landing as the hook
# hands another unraisable to the hook before it): raised there, Python dropped it as well
SECOND_IN_THE_HOOK = PRELUDE + """
import gc

@click.command()
def command():
    interrupts._previous_hook = lambda u: (signal.raise_signal(signal.SIGINT), time.sleep(0.05))
    class Noisy:
        def __del__(self):
            raise ValueError("in __del__")
    Noisy()
    gc.collect()
    time.sleep(30)
    print("went on")
""" + RUN

# A held block leaving with an error after Ctrl-C came: the interrupt leaves with it, and
# neither it nor the flag that makes every error an interrupt outlives it (a library's use)
HELD_THEN_ERROR = """
import os, signal, time
from scenes import errors, interrupts
for how in ("error", "clean"):
    try:
        with interrupts.held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)
            if how == "error":
                raise OSError("the rename failed")
    except KeyboardInterrupt as exc:
        print(how, "raised KeyboardInterrupt", type(exc.__cause__).__name__)
    except OSError:
        print(how, "raised the error alone")
    print(how, "after:", errors.interrupted(), errors.is_interrupt(ValueError()))
with interrupts.held():  # a later block: nothing stale is raised at its end
    pass
print("later block clean")
"""

# No thread to be had when the handler wants its helper (a process limit): the interrupt
# waits for settle(), and a later one still gets a helper
NO_THREAD = PRELUDE + """
start = threading.Thread.start
refused = []
def no_thread(self):
    if self.name == "ssgi-sigint-again" and not refused:
        refused.append(self)
        raise RuntimeError("can't start new thread")
    start(self)
threading.Thread.start = no_thread

@click.command()
@click.option("--again", is_flag=True)
def command(again):
    interrupts._pending = True  # as the handler leaves it where it must wait
    interrupts._send_again_when_safe()  # refused: nothing escapes, the interrupt waits
    print("refused", len(refused))
    if again:
        interrupts._send_again_when_safe()  # a helper now: it sends the interrupt
        time.sleep(30)
    print("went on")
""" + RUN

# The boundary's own steps after settle(): a Ctrl-C there had exited 130 without a word; one
# after the command's own line is not told twice
AFTER_SETTLE = PRELUDE + """
import ssgi
settle = interrupts.settle

def settle_then_ctrl_c():
    waiting = settle()
    raise KeyboardInterrupt

interrupts.settle = settle_then_ctrl_c

@click.command()
@click.option("--interrupted", is_flag=True)
def command(interrupted):
    if interrupted:
        raise KeyboardInterrupt

ssgi.cli = command
ssgi.main(sys.argv[1:])
"""

# click's Exit (ssgi compare --watch ends so) while an interrupt waits: it had exited with
# the command's code and no line
EXIT_WHILE_WAITING = PRELUDE + """
@click.command()
def command():
    interrupts._pending = True  # a Ctrl-C that came where it had to wait
    raise click.exceptions.Exit(1)
""" + RUN


# ... and a SystemExit leaving a held block after Ctrl-C came in it: the block had dropped it
# (click's Exit is a RuntimeError: the block raises the interrupt from it)
EXIT_FROM_A_HELD_BLOCK = PRELUDE + """
@click.command()
def command():
    with interrupts.held():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.1)
        sys.exit(1)
""" + RUN


def run(script: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    # SIGINT's default action back: a job started in the background (CI's may be) inherits
    # it ignored, and Python then installs no handler of its own
    return subprocess.run([sys.executable, "-c", script, *args], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def interrupted(proc: subprocess.CompletedProcess) -> None:
    assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr
    assert "went on" not in proc.stdout


@pytest.mark.parametrize("then", [30.0, 0.0], ids=["working-on", "about-to-end"])
def test_ctrl_c_inside_a_weakref_callback_still_interrupts(then):
    """Python printed "Exception ignored in ..." with the KeyboardInterrupt's traceback and
    dropped it (CI caught it in the local-cluster test, from a WeakSet's callback). A command
    that ends before it is raised again still exits as interrupted."""
    proc = run(WEAKREF_CALLBACK, "--then", str(then), timeout=20)  # not after the 30 s sleep
    if then:
        interrupted(proc)
    else:
        assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr


def test_ctrl_c_while_a_nanobind_module_initialises_waits_for_it():
    """A KeyboardInterrupt inside nanobind's type creation is a "Critical nanobind error" and
    an abort (exit -6, a core dump): CI's local-cluster test met it as OpenImageIO was imported
    to read the first reference. The import now completes and the interrupt follows it."""
    # within 20 s: the command sleeps 30 s after the import, and a resend that reached the
    # main thread just before the sleep had waited for it to end
    proc = run(NATIVE_IMPORT, timeout=20)
    assert "Critical nanobind error" not in proc.stderr
    interrupted(proc)


def test_a_held_block_finishes_before_ctrl_c_is_raised():
    proc = run(HELD_BLOCK)
    assert "finished the held block" in proc.stdout, proc.stderr
    interrupted(proc)


def test_an_interrupt_reported_as_the_command_ends_is_not_raised_again():
    """The helper thread sent it again once the command was over: into main()'s final flush of
    a full pipe, a KeyboardInterrupt traceback after the one line (and SIGINT's exit, skipping
    os._exit, so nanobind's "leaked" lines could follow)."""
    import os
    import time

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    proc = subprocess.Popen([sys.executable, "-c", AT_THE_END], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(1.0)  # the reader is late: the flush waits, and a resend would land in it
    out, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (130, "ssgi: interrupted\n"), err
    assert out.endswith("the end of the table")


def test_ctrl_c_held_down_during_a_module_initialisation_starts_one_helper():
    proc = run(MANY_DURING_INIT, timeout=20)  # not after the 30 s sleep (see above)
    interrupted(proc)
    assert "helpers 1\n" in proc.stdout, proc.stdout  # was 20: each polling at 1 kHz


def test_other_unraisable_exceptions_reach_the_hook_installed_before():
    proc = run(OTHER_UNRAISABLE)
    assert (proc.returncode, proc.stderr) == (0, ""), proc.stderr
    assert "earlier hook: ValueError" in proc.stdout


def test_a_held_block_holds_without_the_cli_handler_too():
    """Blocking SIGINT on the main thread does not hold it once another thread is alive (the
    kernel hands it to that one), and a nested block unblocked it for the rest of the outer."""
    proc = run(LIBRARY_HELD)
    assert proc.stdout.split("\n")[:2] == ["finished the held block", "raised after it"], (
        proc.stdout, proc.stderr)


@pytest.mark.parametrize("how", ["together", "swap-in"])
def test_ctrl_c_between_the_renames_of_a_set_of_images_waits_for_the_last(tmp_path, how):
    """swap_in's two renames (the old folder aside, the new one in place) were not held: a
    Ctrl-C between them left no images folder, and the next run removed the old one."""
    proc = run(RENAMES, str(tmp_path), how)
    interrupted(proc)
    out = tmp_path / "out"
    if how == "together":
        assert sorted(p.name for p in out.glob("*.png")) == ["a.png", "b.png", "c.png"]
    else:
        assert sorted(p.name for p in (out / "images").iterdir()) == ["new.png"]


def test_ctrl_c_in_the_final_flush_is_one_line():
    """Once the command is over, a Ctrl-C while the output waits for a slow reader: exit 130
    and the line (it had been a KeyboardInterrupt traceback, then a silent 130)."""
    import os
    import time

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    proc = subprocess.Popen([sys.executable, "-c", IN_THE_FLUSH], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # the command has begun writing once a byte arrives (the pipe, full, keeps main() waiting
    # in its flush after one byte is taken); it is over milliseconds later
    assert os.read(proc.stdout.fileno(), 1) == b"x"  # one byte, past any buffering
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (130, "ssgi: interrupted\n"), err


def test_the_helper_leaves_a_held_block_to_raise_the_interrupt():
    proc = run(HELPER_IN_A_HELD_BLOCK)
    assert proc.stdout.split("\n")[:2] == ["helper gone", "raised as the block ended"], (
        proc.stdout, proc.stderr)


def test_a_second_ctrl_c_inside_the_unraisable_hook_still_interrupts():
    proc = run(SECOND_IN_THE_HOOK, timeout=20)  # not after the 30 s sleep
    assert "Exception ignored" not in proc.stderr
    interrupted(proc)


def test_a_held_block_leaving_with_an_error_takes_the_interrupt_with_it():
    proc = run(HELD_THEN_ERROR)
    assert proc.stdout.splitlines() == [
        "error raised KeyboardInterrupt OSError", "error after: False False",
        "clean raised KeyboardInterrupt NoneType", "clean after: False False",
        "later block clean"], (proc.stdout, proc.stderr)


@pytest.mark.parametrize("again", [False, True])
def test_no_thread_for_the_helper_leaves_the_interrupt_waiting(again):
    """Started into ``_helper`` before ``start()``, a refused thread had kept every later
    helper from starting, and its RuntimeError had left the signal handler."""
    proc = run(NO_THREAD, *(["--again"] if again else []), timeout=20)
    assert "refused 1" in proc.stdout, proc.stderr
    if again:
        interrupted(proc)
    else:  # nothing to send it: the command ends, and settle() reports it
        assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr


@pytest.mark.parametrize("interrupted_first", [False, True])
def test_ctrl_c_after_the_boundary_settled_is_told_once(interrupted_first):
    proc = run(AFTER_SETTLE, *(["--interrupted"] if interrupted_first else []))
    assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr


@pytest.mark.parametrize("script", [EXIT_WHILE_WAITING, EXIT_FROM_A_HELD_BLOCK],
                         ids=["waiting", "from-a-held-block"])
def test_an_exit_while_an_interrupt_waits_is_interrupted(script):
    interrupted(run(script))
