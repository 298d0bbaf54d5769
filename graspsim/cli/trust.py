"""``graspsim trust``: the thesis' precision filter beside a guaranteed one, over random splits.

Over seeded train / calibration / test thirds, train each classifier on a surrogate label
(success when the column is below --threshold, or above it with --higher-is-success), then
accept test points as predicted successes with no filter, with the thesis' kd-tree leaf filter
at cutoff = --target (and with its undefined-precision leaves abstained), and with the
guaranteed filter (precision >= target with probability >= 1 - delta: pooled leaves,
Learn-then-Test fixed-sequence Clopper-Pearson bounds). Reports coverage, realized precision
and the violation rate of each.
"""

from __future__ import annotations

import argparse

from graspsim.cli.common import (
    add_columns,
    add_command,
    add_json,
    add_out,
    fraction,
    write_results,
)
from graspsim.errors import ConfigError
from graspsim.learn.surrogates import default_features


def add_surrogate_arguments(parser: argparse.ArgumentParser, multiple: bool) -> None:
    """``DATASET [--features] [--surrogate] [--truth] [--threshold] [--higher-is-success]
    [--target] [--delta]``, shared by ``trust`` and ``active`` (``multiple``: a comma-separated
    list of surrogate columns, else one)."""
    add_columns(parser, features="comma-separated feature columns (default: the eleven "
                "metrics, less a metric used as the surrogate)",
                surrogate="surrogate column(s), comma-separated" if multiple
                else "surrogate column", multiple=multiple)
    parser.add_argument("--threshold", type=float, default=None,
                        help="surrogate success: the column below this; default: each "
                        "column's documented threshold (graspsim.learn.surrogates: "
                        "energy_contact 30, the thesis' table setting; force closure for the "
                        "quality energies, epsilon and wrench_volume)")
    parser.add_argument("--higher-is-success", action="store_true", default=None,
                        help="surrogate success is the column above --threshold (default: "
                        "each column's documented direction)")
    parser.add_argument("--target", type=fraction, default=0.9, help="precision to certify")
    parser.add_argument("--delta", type=fraction, default=0.1,
                        help="allowed probability that the certified precision is below target")


def register(subparsers) -> None:
    """Add ``graspsim trust`` to the command line."""
    parser = add_command(
        subparsers, "trust", cmd_trust, __doc__,
        help="promised vs delivered precision: the thesis' filter beside a guaranteed one")
    add_surrogate_arguments(parser, multiple=True)
    parser.add_argument("--splits", type=int, default=100, help="random splits (default 100)")
    parser.add_argument("--bin-size", type=int, default=30, help="kd-tree leaf size (default 30)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--drop-nonfinite", action="store_true",
                        help="leave out rows with a missing or non-finite value (a physical "
                        "comparison's grasps that could not be replayed) instead of refusing")
    add_out(parser, "folder for trust.json and trust.md")
    add_json(parser, 'print {"results": [...]} only')


def cmd_trust(args: argparse.Namespace) -> int:
    """Run the splits and print (and with --out write) the trust table or its JSON."""
    from graspsim.learn.dataset import read_grasps
    from graspsim.learn.surrogates import surrogate
    from graspsim.learn.trust import trust_records
    from graspsim.report.trust import trust_table

    if args.splits < 1 or args.bin_size < 2:
        raise ConfigError("--splits must be >= 1 and --bin-size >= 2")
    defined = {column: surrogate(column, args.threshold, args.higher_is_success)
               for column in args.surrogate}
    tables = {column: read_grasps(args.dataset, features=default_features(args.features, column),
                                  surrogate=column, truth=args.truth,
                                  drop_nonfinite=args.drop_nonfinite)
              for column in args.surrogate}  # every column checked before any work
    records = []
    for column, grasps in tables.items():
        records += trust_records(grasps, surrogate=column, threshold=defined[column].threshold,
                                 higher_is_success=defined[column].higher_is_success,
                                 targets=(args.target,),
                                 delta=args.delta, n_splits=args.splits, seed=args.seed,
                                 bin_size=args.bin_size)
    table = "\n".join(trust_table(records)) + "\n"
    write_results(args, "trust", {"results": records}, table)
    return 0
