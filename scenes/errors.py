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
