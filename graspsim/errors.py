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
