"""What every ``ssgi`` command shares: bad-input handling, common options, output helpers."""
from __future__ import annotations

import json
import sys
import warnings

import click

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _input_errors() -> tuple[type[BaseException], ...]:
    from metrics.errors import MetricInputError
    from scenes.errors import InputError

    return InputError, MetricInputError


def _task_errors() -> tuple[type[BaseException], ...]:
    from groundtruth.tasks.pipeline import TaskError

    return (TaskError,)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def run_guarded(command: click.Command, argv: list[str] | None) -> int:
    """Run a click command; bad input becomes one stderr line and exit code 2."""
    # Our warnings (cache re-renders, a slower variant) reach the user; libraries' deprecation
    # notices are for their developers.
    warnings.filterwarnings("default")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
    warnings.showwarning = _show_warning
    try:
        command.main(args=argv, prog_name="ssgi", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("ssgi: aborted", err=True)
        return EXIT_FAILED
    except click.ClickException as exc:
        click.echo(f"ssgi: {_one_line(exc.format_message())}", err=True)
        return EXIT_BAD_INPUT
    except _input_errors() as exc:
        click.echo(f"ssgi: error: {_one_line(exc)}", err=True)
        return EXIT_BAD_INPUT
    except PermissionError as exc:
        click.echo(f"ssgi: error: permission denied: {exc.filename}", err=True)
        return EXIT_BAD_INPUT
    except Failed as exc:
        if str(exc):
            click.echo(f"ssgi: {_one_line(exc)}", err=True)
        return EXIT_FAILED
    except _task_errors() as exc:  # a cluster that stalled or lost every worker: the run failed
        click.echo(f"ssgi: {_one_line(exc)}", err=True)
        return EXIT_FAILED
    except SystemExit as exc:  # click's --help / --version
        return int(exc.code or 0)
    return EXIT_OK


class Failed(Exception):
    """A check or regression failed: exit code 1 (not bad input)."""


def _show_warning(message, category, filename, lineno, file=None, line=None):
    click.echo(f"ssgi: warning: {_one_line(message)}", err=True)


def emit_json(obj) -> None:
    click.echo(json.dumps(obj, indent=2, sort_keys=False))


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


def parse_sets(items: tuple[str, ...]) -> dict[str, str]:
    """``KEY=VALUE`` pairs; a malformed one is bad input."""
    from scenes.errors import InputError

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise InputError(f"--set takes KEY=VALUE; got {item!r}")
        out[key.strip()] = value.strip()
    return out


def is_terminal() -> bool:
    return sys.stderr.isatty()
