"""``graspsim generate``: a dataset of plausible grasps, scored and shaken, as resumable Parquet.

Sample plausible grasps of each object of the config, score them (eleven metrics, GraspIt!
energies) and shake them (perturbed trials, success rate, label), on local worker processes or a
Dask cluster. Results are saved as they arrive: run the same command again after an interruption
(even kill -9) to resume.
"""

from __future__ import annotations

import argparse
import json
import signal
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
from graspsim.errors import ConfigError


def register(subparsers) -> None:
    """Add ``graspsim generate`` to the command line."""
    p = add_command(
        subparsers, "generate", cmd_generate, __doc__,
        help="generate a grasp dataset (sample, score, shake) into a Parquet folder")
    add_config(p, "TOML config, e.g. experiments/thesis.toml or experiments/quick.toml",
               required=True)
    add_out(p, "dataset folder (created or resumed)", required=True)
    add_workers(p, "local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on an existing Dask cluster (dask scheduler / dask worker) instead")
    p.add_argument("--plan-tests", type=int, metavar="N", default=None,
                   help="score every grasp but shake only N, chosen by the test planner to "
                   "certify where the surrogate can stand in for the shake (sets [plan] tests; "
                   "the other [plan] keys configure it)")
    p.add_argument("--overwrite", action="store_true",
                   help="delete a dataset of another config in --out instead of refusing")
    add_backend(p)
    add_quiet(p, "no progress line")
    add_json(p, "print the summary as JSON on stdout")


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def cmd_generate(args: argparse.Namespace) -> int:
    """Generate or resume the dataset, print its summary (or JSON); 1 if a grasp failed."""
    from graspsim.data import generate, load_config
    from graspsim.data.summary import format_summary

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise ConfigError("--workers is for the local pool; with --scheduler the cluster's "
                          "workers run the grasps (start them with 'dask worker ... "
                          "--nworkers N')")
    config = load_config(args.config)
    if args.plan_tests is not None:
        if args.plan_tests < 0:
            raise ConfigError(f"--plan-tests must be >= 0 (0: shake every grasp), got "
                              f"{args.plan_tests}")
        config = config.replace_plan(tests=args.plan_tests)
    if args.plan_tests is None and not config.plan.enabled \
            and config.plan != type(config.plan)():
        print("graspsim: warning: [plan] has settings but tests = 0, so every grasp is shaken; "
              "pass --plan-tests N (or set [plan] tests) to shake only N planned grasps",
              file=sys.stderr)
    source = str(args.config) + (f" --plan-tests {args.plan_tests}"
                                 if args.plan_tests is not None else "")
    if backend_changes(args):
        config = config.replace_shake(**backend_changes(args))
        source += "".join(f" --{k.replace('_', '-')} {v}" for k, v in backend_changes(args).items())
    previous = signal.signal(signal.SIGTERM, _interrupt)  # a batch system's stop: as Ctrl-C
    try:
        result = generate(config, args.out, workers=args.workers, scheduler=args.scheduler,
                          overwrite=args.overwrite, config_source=source,
                          progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"graspsim: interrupted; the grasps done are saved in {args.out}: run the same "
              "command again to resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    errors = result.summary["total"]["error"]
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(f"{args.out}: {result.summary['total']['grasps']}/{result.total} grasps "
              f"({result.new} new, {result.resumed} resumed) in {result.seconds:.1f} s on a "
              f"{result.executor}")
        print(format_summary(result.summary))
        if result.plan is not None:
            plan = result.plan
            print(f"plan: {plan['spent']} of {plan['pool']} scored grasps shaken "
                  f"({plan['explore']} to explore, {plan['certify']} to certify); "
                  f"{plan['trusted']} ({100 * plan['trusted_share']:.0f}%) trusted: predicted "
                  f"successes in {plan['certified_leaves']} certified leaves, precision >= "
                  f"{plan['settings']['target']} with probability >= "
                  f"{1 - plan['settings']['delta']:.2f} (bound {plan['certified_bound']:.3f})")
    if errors:
        print(f"graspsim: {errors} grasp(s) failed with an error: see the 'reason' column of "
              f"{args.out}/_rejected.arrow (graspsim export {args.out} --csv FILE --all)",
              file=sys.stderr)
        return 1
    return 0
