"""``graspsim verify DIR``: check a dataset folder against its manifest's checksums and provenance.

Check every shard of a graspsim generate folder against the SHA-256, size and row count its
manifest recorded, that no shard is unknown to the manifest, that the journal agrees with the
manifest, and that the objects and hand it was made with are the ones here (their digests, as the
manifest recorded them). Exit status 0 when the folder is sound, 1 when something is wrong or an
object or hand changed (the message names it and says what to do), 2 when it is no dataset.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from graspsim.cli.common import add_command, add_json


def register(subparsers) -> None:
    """Add ``graspsim verify`` to the command line."""
    p = add_command(
        subparsers, "verify", cmd_verify, __doc__,
        help="check a dataset folder's shards against its manifest")
    p.add_argument("dataset", type=Path, help="the dataset folder")
    add_json(p)


def cmd_verify(args: argparse.Namespace) -> int:
    """Check the dataset folder and print what is sound and what is not; 1 if damaged."""
    from graspsim.data.verify import verify

    report = verify(args.dataset)
    if args.json:
        print(json.dumps(report.to_dict()))
        return 0 if report.ok else 1
    for name, entry in report.files.items():
        print(f"{'ok ' if entry['ok'] else 'BAD'} {name}: {entry['rows']} rows, "
              f"{entry['bytes']} bytes")
    for note in report.notes:
        print(f"note: {note}")
    for problem in report.problems:
        print(f"problem: {problem}")
    summary = report.to_dict()
    verdict = "sound" if report.ok else (
        "DAMAGED: " if len(report.problems) > len(report.changed) else "CHANGED: ")
    print(f"{args.dataset}: {verdict}" + ("" if report.ok else summary["fix"]))
    return 0 if report.ok else 1
