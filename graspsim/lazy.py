"""Packages whose public names load on first use (PEP 562), so that importing a light part of a
package (``graspsim.scoring.quality``, ``graspsim.report.tables``) does not load the heavy
modules beside it (MuJoCo, the renderer).
"""

from __future__ import annotations

import importlib
import sys
import types


class _LazyPackage(types.ModuleType):
    """A package module that keeps a function where the import system would put the submodule
    of the same name (``graspsim.report.reproduce`` is the function, as it is when the package
    imports its modules eagerly; the module stays importable by its full name)."""

    _functions: frozenset[str] = frozenset()

    def __setattr__(self, name, value):
        if name in self._functions and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


def lazy_package(package: str, homes: dict[str, tuple]) -> list[str]:
    """Make ``package`` load each public name from its home module on first use.

    homes : module name -> the names it exports through ``package``, each a name or a pair
    ``(name in package, name in the module)``. A name that is also a submodule of ``package`` (a
    function named after its module) stays the function. Returns the names, sorted, for
    ``__all__``.
    """
    module = sys.modules[package]
    home = {}
    for source, names in homes.items():
        for entry in names:
            alias, attr = (entry, entry) if isinstance(entry, str) else entry
            home[alias] = (source, attr)

    def __getattr__(name):
        if name in home:
            source, attr = home[name]
            value = getattr(importlib.import_module(source), attr)
            setattr(module, name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(vars(module)) | set(home))

    module.__getattr__ = __getattr__
    module.__dir__ = __dir__
    submodules = {name for name in home if f"{package}.{name}" in homes}
    module.__class__ = type("LazyPackage", (_LazyPackage,), {"_functions": frozenset(submodules)})
    return sorted(home, key=str.lower)
