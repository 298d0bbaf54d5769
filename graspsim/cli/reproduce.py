"""``graspsim reproduce``: the thesis end to end (objects, dataset, experiment, figures, report).

Build the objects, generate the dataset into OUT/dataset (or reuse/resume the one there), run the
precision-filtering experiment and write Figures 3.3, 4.1, 4.2 and 4.3 (PNG and PDF), Tables 4.1
and A.1 beside the thesis' numbers, the thesis' findings and OUT/report.md. --quick exercises
every step on a small dataset.
"""

from __future__ import annotations

import argparse
import json
import sys

from graspsim.cli.common import (
    add_backend,
    add_command,
    add_config,
    add_json,
    add_out,
    add_quiet,
    add_workers,
    backend_changes,
)


def register(subparsers) -> None:
    """Add ``graspsim reproduce`` to the command line."""
    parser = add_command(
        subparsers, "reproduce", cmd_reproduce, __doc__,
        help="regenerate the thesis' figures and tables from simulated data, with report.md")
    add_config(parser, "generation TOML ([dataset], [sampler], [shake]; optional [evaluate] "
               "for the experiment); default: experiments/thesis.toml, with --quick "
               "experiments/quick.toml", metavar="FILE")
    parser.add_argument(
        "--quick", action="store_true",
        help="a small dataset (at least 20 grasps per object) and a reduced experiment "
             "(10 splits, bin sizes 10 and 30)",
    )
    add_out(parser, "output folder (new, empty, or an earlier reproduction)", required=True,
            metavar="DIR")
    add_workers(parser, "worker processes for the dataset and the experiment (default: one per "
                "core for the dataset, the config's n_jobs for the experiment)", metavar="N")
    add_backend(parser)
    add_quiet(parser, "no progress lines")
    add_json(parser, 'print {"out", "files", "findings", "seconds"} as JSON on stdout')


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Reproduce the thesis into --out and print its findings (or JSON)."""
    from graspsim.report.reproduce import reproduce

    try:
        result = reproduce(args.out, args.config, quick=args.quick, workers=args.workers,
                           progress=not args.quiet, shake=backend_changes(args))
    except KeyboardInterrupt:
        print(f"graspsim: interrupted; the grasps generated so far are saved in "
              f"{args.out / 'dataset'}: run the same command again to resume", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps({
            "out": str(result.out), "files": [str(p) for p in result.files],
            "n_grasps": result.n_grasps, "quick": result.quick,
            "findings": [{"key": f.key, "outcome": f.outcome, "evidence": f.evidence}
                         for f in result.findings],
            "seconds": result.seconds,
        }))
        return 0
    for f in result.findings:
        print(f"{f.outcome:>13}  {f.claim}")
    print(f"report: {result.out / 'report.md'} ({len(result.files)} files)")
    return 0
