"""Method settings: declared once per pass with their defaults and bounds, set with --set.

A pass declares ``SETTINGS = declare(Setting("radius", 0.5, float, lo=1e-6, doc=...), ...)``;
``resolve(declared, overrides)`` validates user values (unknown key, wrong type, out of range,
non-finite: each a :class:`RendererError` that names the key and echoes the value).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scenes.model import FLOAT32_MAX

from .errors import RendererError

#: An int setting reaches its shader as a GLSL int: 32 bits.
INT_MIN, INT_MAX = -(2 ** 31), 2 ** 31 - 1


@dataclass(frozen=True)
class Setting:
    name: str
    default: object
    kind: type = float
    lo: float | None = None
    hi: float | None = None
    doc: str = ""
    choices: tuple = ()
    #: the value reaches a shader as a uniform (an int one: 32 bits); False for a setting only
    #: Python reads (a seed of numpy's generator)
    uniform: bool = True

    def parse(self, value):
        if self.kind is bool:
            if isinstance(value, bool):
                return value
            text = str(value).strip().lower()
            if text in ("1", "true", "yes", "on"):
                return True
            if text in ("0", "false", "no", "off"):
                return False
            raise RendererError(f"setting {self.name!r} must be true or false; got {value!r}")
        if self.kind is str:
            text = str(value)
            if self.choices and text not in self.choices:
                raise RendererError(f"setting {self.name!r} must be one of "
                                    f"{', '.join(self.choices)}; got {text!r}")
            return text
        try:
            as_float = float(value)
        except (TypeError, ValueError):
            raise RendererError(f"setting {self.name!r} must be {self.kind.__name__}; "
                                f"got {value!r}") from None
        except OverflowError:  # an integer beyond any float (a TOML default of 400 digits)
            raise RendererError(f"setting {self.name!r} must be finite; got an integer of "
                                f"{value.bit_length()} bits") from None
        if not math.isfinite(as_float):  # before int(): int(inf) overflows
            raise RendererError(f"setting {self.name!r} must be finite; got {value!r}")
        if self.kind is int and not as_float.is_integer():
            raise RendererError(f"setting {self.name!r} must be int; got {value!r}")
        number = int(as_float) if self.kind is int else as_float
        if self.lo is not None and number < self.lo or self.hi is not None and number > self.hi:
            raise RendererError(f"setting {self.name!r} must be {self._range()}; got {value!r}")
        if self.kind is int and self.uniform and not INT_MIN <= number <= INT_MAX:
            raise RendererError(f"setting {self.name!r} must fit a 32-bit int (its shader's), "
                                f"[{INT_MIN}, {INT_MAX}]; got {value!r}")
        if self.kind is float and self.uniform and abs(number) > FLOAT32_MAX:
            raise RendererError(f"setting {self.name!r} must fit a 32-bit float (its shader's), "
                                f"at most {FLOAT32_MAX!r} in size; got {value!r}")
        return number

    def _range(self) -> str:
        if self.hi is None:
            return f">= {self.lo}"
        if self.lo is None:
            return f"<= {self.hi}"
        return f"in [{self.lo}, {self.hi}]"


def declare(*settings: Setting) -> dict[str, Setting]:
    return {s.name: s for s in settings}


def resolve(declared: dict[str, Setting], overrides: dict | None) -> dict:
    """Defaults updated with validated overrides; unknown keys are errors."""
    values = {k: s.default for k, s in declared.items()}
    for key, value in (overrides or {}).items():
        if key not in declared:
            raise RendererError(f"unknown setting {key!r} (known: {', '.join(sorted(declared))})")
        values[key] = declared[key].parse(value)
    return values
