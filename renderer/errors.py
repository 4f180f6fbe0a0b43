"""Renderer errors: bad input a user can fix, and GL failures that are bugs."""
from scenes.errors import InputError


class RendererError(InputError):
    """Bad input for the renderer (EGL missing, size beyond the GL limit, a bad setting)."""


class GLError(RuntimeError):
    """OpenGL reported an error: never swallowed, always a failure."""


class NonFiniteError(RuntimeError):
    """A pass wrote NaN or Inf: always a failure (checked in debug and test runs)."""


class NegativeOutputError(NonFiniteError):
    """A method's compared output holds negative radiance: a failure as NaN is (no metric's
    value means anything there), not bad input and not a statistic."""
