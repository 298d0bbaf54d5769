"""What the commands share: their parser (:func:`add_command`), the options several take (the
output, workers, quiet and JSON flags, the dataset and its columns), the grasp a command
simulates (shake, score, render) and the result files of trust and active.

Nothing here imports MuJoCo at import time, so that the learning commands stay light.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from graspsim.schema import SURROGATE_COLUMN, TRUTH_COLUMN

if TYPE_CHECKING:
    from graspsim.sim.grasp import Grasp


def add_command(subparsers, name: str, func, doc: str | None,
                help: str) -> argparse.ArgumentParser:
    """The parser of ``graspsim NAME``, which runs ``func(args) -> int``: ``help`` is its line
    in ``graspsim --help``, the paragraphs of ``doc`` (the command module's docstring) after
    the first are its description."""
    description = (doc.partition("\n\n")[2].strip() or None) if doc else None
    parser = subparsers.add_parser(name, help=help, description=description)
    parser.set_defaults(func=func)
    return parser


def column_list(text: str) -> tuple[str, ...]:
    """argparse type: comma-separated names (``a,b,c``) as a tuple."""
    names = tuple(name.strip() for name in text.split(","))
    if not names or any(not name for name in names):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated column names like a,b,c, got {text!r}"
        )
    return names


def fraction(text: str) -> float:
    """argparse type: a number strictly between 0 and 1."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}")
    return value


def add_config(parser, help: str, *, required: bool = False, metavar: str | None = None) -> None:
    """``--config FILE``: a TOML file (a pathlib.Path), relative to the current folder, or the
    name of a config graspsim ships (``quick``, ``thesis``: :func:`graspsim.paths.config_path`)."""
    from graspsim.paths import config_path

    parser.add_argument("--config", type=config_path, required=required, metavar=metavar,
                        help=help + " (a file, or a shipped config's name: quick, thesis, ...)")


def add_backend(parser) -> None:
    """``--backend mujoco|warp`` and ``--warp-device DEVICE``: what steps the shake trials
    (``[shake] backend`` / ``warp_device``; None: the config's)."""
    from graspsim.sim.config import BACKENDS

    parser.add_argument("--backend", choices=BACKENDS, default=None,
                        help="what steps the shake trials: mujoco (MuJoCo's C library, the "
                        "default) or warp (MuJoCo Warp batches on a GPU; graspsim's gpu extra); "
                        "sets [shake] backend")
    parser.add_argument("--warp-device", default=None, metavar="DEVICE",
                        help="Warp's device for --backend warp: cuda (default), cuda:N, or cpu "
                        "(slow: tests and debugging); sets [shake] warp_device")


def backend_changes(args) -> dict:
    """The [shake] settings ``--backend`` / ``--warp-device`` set ({} when neither)."""
    out = {}
    if getattr(args, "backend", None) is not None:
        out["backend"] = args.backend
    if getattr(args, "warp_device", None) is not None:
        out["warp_device"] = args.warp_device
    return out


def add_json(parser, help: str = "print JSON") -> None:
    """``--json``: print the result as JSON on stdout instead of text."""
    parser.add_argument("--json", action="store_true", help=help)


def add_out(parser, help: str, *, required: bool = False, metavar: str | None = None) -> None:
    """``--out PATH`` (a pathlib.Path)."""
    parser.add_argument("--out", type=Path, required=required, metavar=metavar, help=help)


def add_workers(parser, help: str, metavar: str | None = None) -> None:
    """``--workers N``: local worker processes (default None: the command's own default)."""
    parser.add_argument("--workers", metavar=metavar, type=int, default=None, help=help)


def add_quiet(parser, help: str) -> None:
    """``--quiet``: no progress output."""
    parser.add_argument("--quiet", action="store_true", help=help)


def add_dataset(parser, help: str = "Parquet file, folder of Parquet shards (graspsim "
                "generate), or CSV file") -> None:
    """The positional ``DATASET`` (a pathlib.Path)."""
    parser.add_argument("dataset", metavar="DATASET", type=Path, help=help)


def add_columns(parser, features: str, surrogate: str, multiple: bool = False) -> None:
    """``DATASET --features --surrogate --truth``: the labelled dataset a learning command reads
    and its columns; ``features`` and ``surrogate`` are their help texts, ``multiple`` lets
    ``--surrogate`` name several columns (a tuple) instead of one."""
    add_dataset(parser)
    parser.add_argument("--features", metavar="COL,COL,...", type=column_list, default=None,
                        help=features)
    parser.add_argument("--surrogate", metavar="COL,COL,..." if multiple else "COL",
                        type=column_list if multiple else str,
                        default=(SURROGATE_COLUMN,) if multiple else SURROGATE_COLUMN,
                        help=f"{surrogate} (default: {SURROGATE_COLUMN})")
    parser.add_argument("--truth", metavar="COL", default=TRUTH_COLUMN,
                        help=f"ground-truth success-rate column (default: {TRUTH_COLUMN})")


def write_results(args: argparse.Namespace, stem: str, document: dict, table: str) -> None:
    """``document`` and its Markdown ``table`` as ``STEM.json`` and ``STEM.md`` in ``--out``
    (each replaced whole, if given), then one of them on stdout (the JSON with ``--json``)."""
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        for name, text in ((f"{stem}.json", json.dumps(document, indent=1)),
                           (f"{stem}.md", table)):
            with tempfile.NamedTemporaryFile("w", dir=args.out, delete=False) as handle:
                handle.write(text)
            os.replace(handle.name, args.out / name)
    if args.json:
        print(json.dumps(document))
    else:
        print(table, end="")


def add_grasp_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--object NAME] (--grasp FILE.json | --reference NAME)``: a grasp file names its object,
    so ``--object`` is needed only with ``--reference`` (given with a file, it must match)."""
    parser.add_argument("--object", help="object name (graspsim objects list); needed with "
                        "--reference, optional with --grasp (the file names its object)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--grasp", metavar="FILE.json", help="a grasp as JSON (see README)")
    source.add_argument("--reference", metavar="NAME",
                        help="one of the object's reference grasps (objects/NAME/grasps.json)")
    parser.add_argument("--hand", default=None, metavar="NAME",
                        help="the hand (graspsim hand list); default: the grasp file's hand, "
                        "for --reference the Barrett (another hand's reference grasps are "
                        "objects/NAME/grasps_<hand>.json)")


def grasp_from_args(args: argparse.Namespace) -> Grasp:
    """The grasp the arguments name; a grasp file's object must match ``--object`` and its hand
    ``--hand`` if given, and ``--hand`` must name a known hand (UnknownHandError otherwise)."""
    from graspsim.assets.hands import DEFAULT_HAND, get_hand
    from graspsim.sim.grasp import GraspError, load_grasp, reference_grasp

    if args.hand is not None:
        get_hand(args.hand)
    if args.reference:
        if not args.object:
            raise GraspError(f"--reference {args.reference} needs the object: pass --object NAME "
                             "(graspsim objects list)")
        return reference_grasp(args.object, args.reference, args.hand or DEFAULT_HAND)
    grasp = load_grasp(args.grasp)
    if args.object and grasp.object != args.object:
        raise GraspError(f"{args.grasp} grasps {grasp.object!r}, not --object {args.object!r}: "
                         "pass the grasp's own object")
    if args.hand and grasp.hand != args.hand:
        raise GraspError(f"{args.grasp} is a {grasp.hand!r} grasp, not --hand {args.hand!r}: "
                         "drop --hand or pass the grasp's own hand")
    return grasp
