"""The error every package raises for bad input that a user can fix.

The CLI turns any :class:`InputError` into one line on stderr and exit code 2; anything else is
a bug and keeps its traceback.
"""
import sys

#: Why a JSON or TOML file is refused whose integer has more digits than Python converts (its
#: parsers raise a plain ValueError there, not their decode error).
TOO_MANY_DIGITS = f"a number in it has more than {sys.get_int_max_str_digits()} digits"
#: What a JSON or TOML reader says of a file nested deeper than its parser recurses.
TOO_DEEP = "its arrays or tables nest too deeply to be read"


class InputError(ValueError):
    """Bad input: the message states the rule and echoes the offending value."""


class SceneError(InputError):
    """A scene file, plugin or parameter the suite cannot translate faithfully."""


_sigint_seen = False


def note_sigint() -> None:
    """The CLI's SIGINT handler calls this: from then on any error is taken for the interrupt."""
    global _sigint_seen
    _sigint_seen = True


def clear_sigint() -> None:
    """The interrupt is over (a new command begins, or a library's held block raised it)."""
    global _sigint_seen
    _sigint_seen = False


def interrupted() -> bool:
    """Whether SIGINT has arrived (:func:`note_sigint`): what a thread other than the main one,
    which the signal never reaches, checks while it waits."""
    return _sigint_seen


def is_interrupt(exc: BaseException) -> bool:
    """Ctrl-C that surfaced as another error: a KeyboardInterrupt raised inside a library's
    callback (Dr.Jit wraps one raised in a custom operation in a RuntimeError), or any error
    once SIGINT arrived. A loop that records one item's error and goes on must re-raise
    these, or Ctrl-C becomes a failed item and the run goes on."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return _sigint_seen
