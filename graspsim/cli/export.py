"""``graspsim export``: a generated dataset as one flat CSV row per grasp.

Flatten a graspsim generate folder: per-trial lists become one column per trial (trial_status_0,
...), name lists are joined with ';'.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from graspsim.cli.common import add_command, add_json


def register(subparsers) -> None:
    """Add ``graspsim export`` to the command line."""
    p = add_command(
        subparsers, "export", cmd_export, __doc__,
        help="write a generated dataset as a flat CSV file (one row per grasp)")
    p.add_argument("dataset", metavar="DIR", type=Path, help="folder written by graspsim generate")
    p.add_argument("--csv", metavar="FILE", type=Path, required=True, help="CSV file to write")
    p.add_argument("--all", action="store_true",
                   help="also the unlabelled, unsampled and error records, and the untested "
                   "ones of a planned dataset (default: the labelled grasps, the rows of the "
                   "Parquet shards)")
    add_json(p, "print {rows, csv} as JSON")


def cmd_export(args: argparse.Namespace) -> int:
    """Write the dataset as one flat CSV and print how many grasps it holds."""
    from graspsim.data import export_csv

    rows = export_csv(args.dataset, args.csv, rejected=args.all)
    if args.json:
        print(json.dumps({"rows": rows, "csv": str(args.csv)}))
    else:
        print(f"{args.csv}: {rows} grasps")
    return 0
