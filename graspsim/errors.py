"""Errors that graspsim raises for bad input, each naming the problem and the fix."""

import dataclasses
import math
import numbers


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


def refuse_unknown_keys(data, known, what: str, error: type[Exception] = ConfigError,
                        where: str = "") -> None:
    """Raise ``error`` naming the keys of ``data`` (a dict or any names) that are not known.

    known : a dataclass (its field names), or the names themselves (listed sorted in the
    message, except a tuple or list, whose order is kept). what : what the names are, as the
    message says them, e.g. "sampler setting(s)". where : a prefix such as a file name. The
    message: "[where: ]unknown <what> [...]: known are [...]".
    """
    if dataclasses.is_dataclass(known):
        known = [f.name for f in dataclasses.fields(known)]
        listed = sorted(known)
    else:
        listed = list(known) if isinstance(known, tuple | list) else sorted(known)
    unknown = sorted(set(data) - set(known))
    if unknown:
        prefix = f"{where}: " if where else ""
        raise error(f"{prefix}unknown {what} {unknown}: known are {listed}")


def whole_number(where: str, value, minimum: int | None = None) -> int:
    """``value`` as an int: ConfigError unless it is a whole number (true and false are not)
    of at least ``minimum``, the message starting with ``where``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(f"{where}: expected a whole number, got {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{where}: {value} is below the minimum {minimum}")
    return int(value)


def check_kind(where: str, default, value, finite: bool = True) -> None:
    """ConfigError naming ``where`` unless ``value`` has the kind of ``default``: true/false for
    a bool, a whole number for an int, a number for a float (a finite one if ``finite``), a
    string for a str; any other default takes any value."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    elif isinstance(default, int):
        whole_number(where, value)
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or (finite and not math.isfinite(value)):
            raise ConfigError(f"{where}: expected a {'finite ' if finite else ''}number, "
                              f"got {value!r}")
    elif isinstance(default, str) and not isinstance(value, str):
        raise ConfigError(f"{where}: expected a string, got {value!r}")


def check_field_types(obj, what: str) -> None:
    """ConfigError naming the first field of dataclass ``obj`` whose value does not have its
    default's kind (:func:`check_kind`: true/false for a bool, a whole number for an int, a
    finite number for a float, a string for a str; tuples and nested settings are left to the
    class)."""
    for f in dataclasses.fields(obj):
        check_kind(f"{what} {f.name}", f.default, getattr(obj, f.name))
