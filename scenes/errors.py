"""The error every package raises for bad input that a user can fix.

The CLI turns any :class:`InputError` into one line on stderr and exit code 2; anything else is
a bug and keeps its traceback.
"""


class InputError(ValueError):
    """Bad input: the message states the rule and echoes the offending value."""


class SceneError(InputError):
    """A scene file, plugin or parameter the suite cannot translate faithfully."""
