"""The ``graspsim`` command: a thin layer over the Python API.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``func(args) -> int`` on it (:func:`graspsim.cli.common.add_command`:
the module docstring's paragraphs after the first are the command's ``--help`` description; the
options several commands take are in :mod:`graspsim.cli.common`). ``main(argv)`` is callable from
tests.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Sequence

from graspsim import __version__
from graspsim.errors import GraspsimError

# Subcommand modules, in the order they appear in ``graspsim --help``.
COMMAND_MODULES = (
    "graspsim.cli.objects",
    "graspsim.cli.shake",
    "graspsim.cli.score",
    "graspsim.cli.hand",
    "graspsim.cli.validate",
    "graspsim.cli.generate",
    "graspsim.cli.export",
    "graspsim.cli.verify",
    "graspsim.cli.evaluate",
    "graspsim.cli.trust",
    "graspsim.cli.active",
    "graspsim.cli.render",
    "graspsim.cli.reproduce",
    "graspsim.cli.view",
    "graspsim.cli.physical",
)


def build_parser() -> argparse.ArgumentParser:
    """The ``graspsim`` parser with every subcommand of :data:`COMMAND_MODULES`."""
    parser = argparse.ArgumentParser(
        prog="graspsim",
        description="Grasp labels from simulated grasp-and-shake trials and GraspIt!-style "
        "energies.",
    )
    parser.add_argument("--version", action="version", version=f"graspsim {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 1 failure, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(None if argv is None else list(argv))
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except GraspsimError as exc:
        if getattr(args, "json", False):
            print(json.dumps({"error": type(exc).__name__, "message": str(exc)}))
        print(f"graspsim: error: {exc}", file=sys.stderr)
        return 2
