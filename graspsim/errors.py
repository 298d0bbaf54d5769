"""Errors that graspsim raises for bad input, each naming the problem and the fix."""

import dataclasses


class GraspsimError(Exception):
    """Base class: a problem with the user's input or environment, with a message saying the fix.

    The CLI prints the message (no traceback) and exits with status 2.
    """


class UnknownObjectError(GraspsimError, KeyError):
    """An object name that is neither a built-in object nor a built user object."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class MeshError(GraspsimError, ValueError):
    """A mesh that cannot be simulated: not watertight, degenerate, or in the wrong units."""


class ConfigError(GraspsimError, ValueError):
    """A malformed configuration: unknown key, bad value or wrong type."""


def refuse_unknown_keys(data, cls, what: str) -> None:
    """ConfigError naming the keys of ``data`` that are not fields of dataclass ``cls``."""
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"unknown {what} setting(s) {unknown}: known are {sorted(known)}")


def check_field_types(obj, what: str) -> None:
    """ConfigError naming the first field of dataclass ``obj`` whose value does not have its
    default's kind: true/false for a bool, a whole number for an int, a finite number for a
    float, a string for a str (tuples and nested settings are left to the class)."""
    import math
    import numbers

    for f in dataclasses.fields(obj):
        default, value = f.default, getattr(obj, f.name)
        where = f"{what} {f.name}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ConfigError(f"{where}: expected true or false, got {value!r}")
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise ConfigError(f"{where}: expected a whole number, got {value!r}")
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        elif isinstance(default, str) and not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
