"""``graspsim active``: replay the test planner on a labelled dataset, active against random.

Replay the ground-truth test planner (graspsim.learn.active) on a labelled dataset: per repeat a
seeded third of the rows is held out, the budget is spent on the other two thirds (their truth
revealed only for the grasps chosen), and the region certified at --target with probability
>= 1 - --delta is scored on the held-out grasps. Active choice runs beside random choice with
the same budget and the same certification.
"""

from __future__ import annotations

import argparse

from graspsim.cli.common import add_command, add_json, add_out, column_list, fraction, write_results
from graspsim.cli.trust import add_surrogate_arguments
from graspsim.errors import ConfigError
from graspsim.learn.surrogates import default_features


def _counts(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a whole number or comma-separated ones like 50,100,150, got {text!r}"
        ) from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"budgets must be >= 1, got {text!r}")
    return values


def register(subparsers) -> None:
    """Add ``graspsim active`` to the command line."""
    from graspsim.learn.active import STRATEGIES
    from graspsim.learn.classifiers import CLASSIFIER_LABELS

    parser = add_command(
        subparsers, "active", cmd_active, __doc__,
        help="where to test next: replay the test planner on a labelled dataset")
    add_surrogate_arguments(parser, multiple=False)
    parser.add_argument("--budget", type=_counts, required=True,
                        help="ground-truth tests to spend: N, or N1,N2,... for a curve")
    parser.add_argument("--batch", type=int, default=50, help="tests per batch (default 50)")
    parser.add_argument("--certify-fraction", type=fraction, default=0.5,
                        help="share of the budget (and of the pool) kept for certification")
    parser.add_argument("--repeats", type=int, default=20,
                        help="held-out thirds to replay (default 20)")
    parser.add_argument("--classifier", choices=sorted(CLASSIFIER_LABELS), default="local_lr",
                        help="classifier trained on the surrogate (default local_lr)")
    parser.add_argument("--strategies", type=column_list, default=("active", "random"),
                        help=f"comma-separated, of {', '.join(STRATEGIES)} "
                        "(default active,random)")
    parser.add_argument("--bin-size", type=int, default=30, help="kd-tree leaf size (default 30)")
    parser.add_argument("--seed", type=int, default=0)
    add_out(parser, "folder for active.json and active.md")
    add_json(parser, 'print {"results": [...], "ratios": [...]} only')


def cmd_active(args: argparse.Namespace) -> int:
    """Replay the planner and print (and with --out write) the active table or its JSON."""
    from graspsim.learn.active import STRATEGIES
    from graspsim.learn.active_replay import coverage_ratio, replay_records
    from graspsim.learn.dataset import read_grasps
    from graspsim.learn.surrogates import surrogate
    from graspsim.report.trust import active_table

    unknown = [s for s in args.strategies if s not in STRATEGIES]
    if unknown:
        raise ConfigError(f"--strategies: unknown {unknown}; choose from {list(STRATEGIES)}")
    if args.repeats < 1 or args.batch < 1 or args.bin_size < 2:
        raise ConfigError("--repeats and --batch must be >= 1 and --bin-size >= 2")
    defined = surrogate(args.surrogate, args.threshold, args.higher_is_success)
    features = default_features(args.features, args.surrogate)
    grasps = read_grasps(args.dataset, features=features, surrogate=args.surrogate,
                         truth=args.truth)
    records = replay_records(
        grasps, surrogate=args.surrogate, threshold=defined.threshold,
        higher_is_success=defined.higher_is_success, target=args.target, delta=args.delta,
        classifier=args.classifier, budgets=args.budget, batch_size=args.batch,
        repeats=args.repeats, seed=args.seed, bin_size=args.bin_size,
        certify_fraction=args.certify_fraction, strategies=args.strategies)
    others = [s for s in args.strategies if s != "active"]
    ratios = ([coverage_ratio(records, b, "active", s, seed=args.seed)
               for s in others for b in args.budget] if "active" in args.strategies else [])
    table = "\n".join(active_table(records, ratios)) + "\n"
    write_results(args, "active", {"results": records, "ratios": ratios}, table)
    return 0
