"""Ctrl-C in the places Python cannot raise it (``scenes.interrupts``), each forced without a
race: the interrupt is raised once the main thread is out of them, and the command ends with
exit 130 and its one line, with no traceback and no abort.

Each runs a small click command inside the real crash boundary (``ssgi.common.run_guarded``)
in a process of its own, as ``ssgi`` does; SIGINT is raised from within the place itself.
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


def run(script: str, *args: str) -> subprocess.CompletedProcess:
    # SIGINT's default action back: a job started in the background (CI's may be) inherits
    # it ignored, and Python then installs no handler of its own
    return subprocess.run([sys.executable, "-c", script, *args], cwd=REPO, capture_output=True,
                          text=True, timeout=120,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def interrupted(proc: subprocess.CompletedProcess) -> None:
    assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr
    assert "went on" not in proc.stdout


@pytest.mark.parametrize("then", [30.0, 0.0], ids=["working-on", "about-to-end"])
def test_ctrl_c_inside_a_weakref_callback_still_interrupts(then):
    """Python printed "Exception ignored in ..." with the KeyboardInterrupt's traceback and
    dropped it (CI caught it in the local-cluster test, from a WeakSet's callback). A command
    that ends before it is raised again still exits as interrupted."""
    proc = run(WEAKREF_CALLBACK, "--then", str(then))
    if then:
        interrupted(proc)
    else:
        assert (proc.returncode, proc.stderr) == (130, "ssgi: interrupted\n"), proc.stderr


def test_ctrl_c_while_a_nanobind_module_initialises_waits_for_it():
    """A KeyboardInterrupt inside nanobind's type creation is a "Critical nanobind error" and
    an abort (exit -6, a core dump): CI's local-cluster test met it as OpenImageIO was imported
    to read the first reference. The import now completes and the interrupt follows it."""
    proc = run(NATIVE_IMPORT)
    assert "Critical nanobind error" not in proc.stderr
    interrupted(proc)


def test_a_held_block_finishes_before_ctrl_c_is_raised():
    proc = run(HELD_BLOCK)
    assert "finished the held block" in proc.stdout, proc.stderr
    interrupted(proc)
