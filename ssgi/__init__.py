"""The ``ssgi`` command line.

Exit codes (:data:`ssgi.common.EXIT_CODES`): 0 ok, 1 a threshold or regression failed, 2 bad
input, 3 out of resources, 70 internal error, 130 interrupted, 141 stdout closed; at most one
line on stderr besides warnings, never a traceback (unless
``SSGI_DEBUG=1``). Each command lives in its own module; ``COMMANDS`` lists them.
"""
from __future__ import annotations

import importlib
import os
import sys

import click

from .common import run_guarded

# module name (in this package) -> the click command object it defines
COMMANDS = {
    "scenes_cmd": "scenes",
    "compare_cmd": "compare",
    "report_cmd": "report",
    "check_cmd": "check",
    "sweep_cmd": "sweep",
    "bench_cmd": "bench",
    "reference_cmd": "reference",
    "render_cmd": "render",
}


class _Commands(click.Group):
    """The commands of :data:`COMMANDS`, each module imported when its command is run or
    listed (``--help``): a command's imports (the method registry for its help, Dask's options,
    the benchmarks) had been every command's, some 0.2 s of each run's start."""

    def list_commands(self, ctx) -> list[str]:
        return sorted(COMMANDS.values())

    def get_command(self, ctx, name: str):
        module = next((m for m, n in COMMANDS.items() if n == name), None)
        if module is not None and name not in self.commands:
            self.add_command(getattr(importlib.import_module(f"{__name__}.{module}"), name))
        return self.commands.get(name)


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="ssgi-validate")
def cli() -> None:
    """Validate screen-space GI (SSAO, SSDO, SSR) against Mitsuba 3 references."""


def _write_interrupted() -> None:
    try:  # not through a stream that may be mid-flush
        os.write(2, b"ssgi: interrupted\n")
    except OSError:  # started with stderr closed
        pass


def main(argv: list[str] | None = None) -> None:
    from .common import EXIT_INTERRUPTED, EXIT_PIPE, told_interrupted

    try:
        code = run_guarded(cli, argv)
    except KeyboardInterrupt:  # between the boundary's own steps, after it settled
        code = EXIT_INTERRUPTED
        if not told_interrupted():  # it had exited 130 without a word
            _write_interrupted()
    for stream in (sys.stdout, sys.stderr):
        if stream is None:  # the shell started us with it closed (`ssgi scenes >&-`)
            continue
        try:
            stream.flush()
        except BrokenPipeError:  # `ssgi scenes --json | head -1`: the reader went away
            code = code or EXIT_PIPE
        except KeyboardInterrupt:  # Ctrl-C while a full pipe holds the last of the output
            if not code:
                code = EXIT_INTERRUPTED
                _write_interrupted()
        except (OSError, ValueError):
            pass
    # nanobind (Mitsuba, Dr.Jit, OpenImageIO) reports "leaked ..." objects at interpreter
    # shutdown; every file is closed and renamed by now, so skip the shutdown entirely.
    os._exit(code)
