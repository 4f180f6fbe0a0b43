"""What every ``ssgi`` command shares: the crash boundary and its exit codes, common options,
the checks on output paths, output helpers.

Exit codes (README, "Exit codes"): 0 ok; 1 a threshold or regression failed; 2 bad input;
3 out of resources (memory, disk space, the file size limit, GPU memory); 70 an internal error
(a bug: one line, the traceback with ``SSGI_DEBUG=1``); 130 interrupted (Ctrl-C); 141 stdout
was closed by its reader. Other signals keep their default action (SIGTERM ends the process at
once, even inside Mitsuba or a GL driver; a killed writer's temporaries are removed by the next
write into its folder, see :mod:`scenes.atomic`). Whatever happens, stderr holds at most one line that is not a warning
(``ssgi: warning: ...``, one line each), and never a traceback unless ``SSGI_DEBUG`` asks.
"""
from __future__ import annotations

import errno
import json
import os
import re
import sys
import traceback
import warnings
import click

from scenes.atomic import RESOURCE_ERRNOS  # errno values: the machine ran out, not the input
# Output paths: of the right kind, never an input, checked before any work (re-exported).
from scenes.outputs import (LONGEST_IMAGE_KIND, check_name_length, check_not_input,  # noqa: F401
                            check_output_file, check_outputs, scene_inputs)


class NamedPath(click.Path):
    """A path option that must name something: an empty one would be the working directory
    (``--out ""`` wrote a report into it)."""

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            self.fail("must name a file or folder; got an empty path", param, ctx)
        return super().convert(value, param, ctx)


EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_RESOURCES = 3
EXIT_INTERNAL = 70  # sysexits' EX_SOFTWARE
EXIT_INTERRUPTED = 130  # 128 + SIGINT
EXIT_PIPE = 141  # 128 + SIGPIPE: the reader of stdout went away (`ssgi ... | head -1`)
EXIT_CODES = {EXIT_OK: "ok", EXIT_FAILED: "a threshold or regression failed",
              EXIT_BAD_INPUT: "bad input", EXIT_RESOURCES: "out of resources",
              EXIT_INTERNAL: "internal error", EXIT_INTERRUPTED: "interrupted",
              EXIT_PIPE: "stdout closed"}
#: Set (to anything but "" or "0") to print the full traceback of an internal error.
DEBUG_VAR = "SSGI_DEBUG"

#: errno values of a path the user named that cannot be used as asked.
PATH_ERRNOS = {errno.EACCES, errno.EPERM, errno.EROFS, errno.EISDIR, errno.ENOTDIR,
               errno.EEXIST, errno.ENOENT, errno.ENAMETOOLONG, errno.ELOOP, errno.ETXTBSY}


class Failed(Exception):
    """A check or regression failed: exit code 1 (not bad input)."""


def _input_errors() -> tuple[type[BaseException], ...]:
    from metrics.errors import MetricInputError
    from scenes.errors import InputError

    return InputError, MetricInputError


def _task_errors() -> tuple[type[BaseException], ...]:
    from groundtruth.tasks.pipeline import TaskError

    return (TaskError,)


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _debug() -> bool:
    return os.environ.get(DEBUG_VAR, "") not in ("", "0")


def _gl_out_of_memory(exc: BaseException) -> bool:
    return "OUT_OF_MEMORY" in str(exc).upper().replace(" ", "_")


def _os_error(exc: OSError) -> tuple[int, str]:
    """(exit code, message) for an OSError that reached the boundary."""
    what = exc.strerror or _one_line(exc) or type(exc).__name__
    where = f": {exc.filename}" if exc.filename else ""
    if exc.errno in RESOURCE_ERRNOS:
        return EXIT_RESOURCES, f"ssgi: out of resources: {what}{where}"
    if exc.errno in PATH_ERRNOS or isinstance(exc, (PermissionError, IsADirectoryError,
                                                     NotADirectoryError, FileExistsError)):
        return EXIT_BAD_INPUT, f"ssgi: error: {what}{where}"
    return EXIT_INTERNAL, f"ssgi: internal error: {type(exc).__name__}: {_one_line(exc)}"


def _is_budget_error(exc: BaseException) -> bool:
    if not isinstance(exc, RuntimeError):  # numpy and the metrics load only for one that may be
        return False
    from reports.budget import BudgetError

    return isinstance(exc, BudgetError)


def _classify(exc: BaseException) -> tuple[int, str | None]:
    """(exit code, the one stderr line) for anything a command raised."""
    from renderer.errors import GLError, NonFiniteError
    from scenes.atomic import WriteError

    if isinstance(exc, click.exceptions.Abort):  # click's form of Ctrl-C (and EOF at a prompt)
        return EXIT_INTERRUPTED, "ssgi: interrupted"
    if isinstance(exc, click.exceptions.Exit):
        return int(exc.exit_code or 0), None
    if isinstance(exc, getattr(click.exceptions, "NoArgsIsHelpError", ())):  # a bare `ssgi`
        ctx = exc.ctx
        names = ctx.command.list_commands(ctx) if isinstance(ctx.command, click.Group) else []
        return EXIT_BAD_INPUT, (f"ssgi: error: a command is needed: {', '.join(names)} "
                                "(`ssgi --help` says what each does)")
    if isinstance(exc, click.ClickException):
        return EXIT_BAD_INPUT, f"ssgi: error: {_one_line(exc.format_message())}"
    if isinstance(exc, WriteError):  # a write that could not complete (see scenes.atomic)
        return (EXIT_RESOURCES if exc.errno in RESOURCE_ERRNOS else EXIT_BAD_INPUT,
                f"ssgi: {'out of resources' if exc.errno in RESOURCE_ERRNOS else 'error'}: "
                f"{_one_line(exc.strerror or exc)}")
    if isinstance(exc, _input_errors()):
        return EXIT_BAD_INPUT, f"ssgi: error: {_one_line(exc)}"
    if isinstance(exc, Failed):
        return EXIT_FAILED, (f"ssgi: {_one_line(exc)}" if str(exc) else None)
    if isinstance(exc, NonFiniteError) or _is_budget_error(exc):  # failed, as a report says
        return EXIT_FAILED, f"ssgi: failed: {_one_line(exc)}"
    if isinstance(exc, _task_errors()):  # a cluster that stalled or lost every worker
        return EXIT_FAILED, f"ssgi: {_one_line(exc)}"
    if isinstance(exc, MemoryError):
        return EXIT_RESOURCES, ("ssgi: out of resources: out of memory"
                                + (f" ({_one_line(exc)})" if str(exc) else "")
                                + "; try a smaller --res or --spp")
    if isinstance(exc, BrokenPipeError):
        return EXIT_PIPE, None
    if isinstance(exc, OSError):
        return _os_error(exc)
    try:
        import moderngl
        gl_errors = (GLError, moderngl.Error)
    except ImportError:  # pragma: no cover - moderngl is a dependency
        gl_errors = (GLError,)
    if isinstance(exc, gl_errors) and _gl_out_of_memory(exc):
        return EXIT_RESOURCES, f"ssgi: out of resources: GPU memory ({_one_line(exc)})"
    if isinstance(exc, RuntimeError) and re.search(r"out of memory|bad_alloc|cannot allocate",
                                                   str(exc), re.IGNORECASE):
        # Dr.Jit and Mitsuba report a failed allocation as a RuntimeError
        return EXIT_RESOURCES, f"ssgi: out of resources: out of memory ({_one_line(exc)[:200]})"
    return EXIT_INTERNAL, f"ssgi: internal error: {type(exc).__name__}: {_one_line(exc)}"


def kernel_cache_dir() -> None:
    """Dr.Jit keeps compiled kernels in ``$HOME/.drjit`` and, when it cannot (no HOME, a
    read-only or full home folder), prints a line to stderr as it is imported, before any code
    of ours can silence it. So before it is imported: where that folder cannot be used (and
    ``DRJIT_CACHE_DIR`` is unset), the kernels go to a folder of this user's in the temporary
    directory instead; where neither can, the kernel cache is simply not used."""
    if "drjit" in sys.modules or os.environ.get("DRJIT_CACHE_DIR"):
        return
    import tempfile

    home = os.environ.get("HOME")
    candidates = ([os.path.join(home, ".drjit")] if home else []) + [
        os.path.join(tempfile.gettempdir(), f"ssgi-drjit-{os.getuid()}")]
    for folder in candidates:
        try:
            os.makedirs(folder, mode=0o700, exist_ok=True)
            if os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
                if folder != candidates[0] or not home:
                    os.environ["DRJIT_CACHE_DIR"] = folder
                return
        except OSError:
            continue


def run_guarded(command: click.Command, argv: list[str] | None) -> int:
    """Run a click command inside the crash boundary: every outcome is an exit code of
    :data:`EXIT_CODES` and at most one stderr line (warnings aside)."""
    global _told_interrupted
    _told_interrupted = False  # this command's (a process may run several: the fuzz worker)
    kernel_cache_dir()
    with warnings.catch_warnings():
        # Our warnings (cache re-renders, a slower variant) reach the user; libraries'
        # deprecation notices are for their developers.
        warnings.filterwarnings("default")
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
        warnings.showwarning = _show_warning
        return _run(command, argv)


def _run(command: click.Command, argv) -> int:
    from scenes import interrupts

    interrupts.install()
    exited = None  # the code of a click Exit or a SystemExit, once the pending check is done
    try:
        # click's main() without its handlers: it echoed a blank line to stderr before every
        # KeyboardInterrupt it turned into Abort, a second line beside ours
        with command.make_context("ssgi", list(sys.argv[1:] if argv is None else argv)) as ctx:
            rv = command.invoke(ctx)
    except click.exceptions.Exit as exc:  # --help, --version, a command's ctx.exit(code)
        exited = int(exc.exit_code or 0)
    except SystemExit as exc:
        exited = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except (KeyboardInterrupt, EOFError):
        # on a terminal, the newline closes its echo of ^C, as click's did
        _echo_interrupted(_stderr_is_terminal())
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - the one crash boundary
        from scenes.errors import is_interrupt

        if is_interrupt(exc):
            _echo_interrupted(False)
            return EXIT_INTERRUPTED
        try:
            code, line = _classify(exc)
        except Exception:  # noqa: BLE001 - classifying must never crash either
            code, line = EXIT_INTERNAL, f"ssgi: internal error: {type(exc).__name__}: {_one_line(exc)}"
        if code == EXIT_INTERNAL:
            if _debug():
                traceback.print_exception(exc, file=sys.stderr)
            else:
                line += f" (set {DEBUG_VAR}=1 for the traceback)"
        if line:
            _echo(line)
        return code
    finally:
        waiting = interrupts.settle()  # on every way out: nothing is sent again after it
    if waiting:  # Ctrl-C came where it had to wait, and the command ended first
        _echo_interrupted(_stderr_is_terminal())
        return EXIT_INTERRUPTED
    if exited is not None:
        return exited
    # click returns the code of a ctx.exit() (--help: 0); commands themselves return None
    return rv if isinstance(rv, int) and not isinstance(rv, bool) else EXIT_OK


_told_interrupted = False  # this command's "ssgi: interrupted" is written


def _echo_interrupted(newline: bool) -> None:
    global _told_interrupted
    _echo(("\n" if newline else "") + "ssgi: interrupted")
    _told_interrupted = True


def told_interrupted() -> bool:
    """Whether the command's interrupted line is written: ``ssgi.main`` writes it for a Ctrl-C
    that came once the boundary had settled, and only then."""
    return _told_interrupted


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def _echo(line: str) -> None:
    try:
        click.echo(line, err=True)
    except (OSError, ValueError):  # stderr itself is gone (closed pipe): nothing to tell
        pass


def _show_warning(message, category, filename, lineno, file=None, line=None):
    _echo(f"ssgi: warning: {_one_line(message)}")


def first_of(names, shown: int = 6) -> str:
    """The first ``shown`` of ``names``, comma-separated, and ``...`` when there are more."""
    return ", ".join(names[:shown]) + (", ..." if len(names) > shown else "")


def emit_json(obj) -> None:
    click.echo(json.dumps(obj, indent=2, sort_keys=False, allow_nan=False))


def method_help(extra: str = "") -> str:
    """``--method`` help from the registry: the built-in names, or a user method's folder."""
    from renderer import registry

    return (f"{' | '.join(registry.builtin())}{extra}, or the folder (or method.toml) of a "
            "user method, or an installed ssgi.methods entry point's name")


def resolution_option(f):
    return click.option("--res", "res", metavar="N|WxH", default=None,
                        help="Film size (default: the scene's own).")(f)


def parse_res(text: str | None):
    if text is None:
        return None
    from scenes import parse_resolution

    return parse_resolution(text)


def parse_sets(items: tuple[str, ...], flag: str = "--set") -> dict[str, str]:
    """``KEY=VALUE`` pairs; a malformed one, or a key given twice, is bad input."""
    from scenes.errors import InputError

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise InputError(f"{flag} takes KEY=VALUE; got {item!r}")
        key = key.strip()
        if key in out:
            raise InputError(f"{flag} {key!r} is given twice ({out[key]!r} and "
                             f"{value.strip()!r}); give each key once")
        out[key] = value.strip()
    return out


def check_count(name: str, value, low: int, high: int):
    """A whole-number option within ``low..high`` (None passes: the default applies)."""
    from scenes.errors import InputError

    if value is not None and not low <= value <= high:
        raise InputError(f"--{name} must be in {low}..{high}; got {value}")
    return value


def is_terminal() -> bool:
    return sys.stderr.isatty()

