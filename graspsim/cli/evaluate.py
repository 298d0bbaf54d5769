"""``graspsim evaluate``: the thesis' precision-filtering experiment on a labelled dataset.

Train the global GP, global LR and local LR on the surrogate label (energy below a threshold),
calibrate the kd-tree precision filter on a second third with the ground truth (success rate >=
0.8) and score the test third, over many random splits. Writes Table 4.1, Table A.1 and the
TPR-at-FPR sweep as Markdown, CSV and JSON.
"""

from __future__ import annotations

import argparse
import json

from graspsim.cli.common import add_columns, add_command, add_config, add_json, add_out
from graspsim.errors import ConfigError


def register(subparsers) -> None:
    """Add ``graspsim evaluate`` to the command line."""
    parser = add_command(
        subparsers, "evaluate", cmd_evaluate, __doc__,
        help="kd-tree precision-filtered prediction over random splits (thesis ch. 3-4)")
    add_config(parser, "TOML settings ([evaluate] table); default: the thesis' "
               "(experiments/evaluate.toml)", metavar="FILE")
    add_columns(parser, features="feature columns (default: the eleven metrics of "
                "graspsim.schema)", surrogate="surrogate energy column")
    add_out(parser, "output folder", required=True, metavar="DIR")
    parser.add_argument(
        "--n-jobs", metavar="N", type=int, default=None,
        help="parallel workers for the splits (overrides the config's n_jobs)",
    )
    add_json(parser, 'print {"results": [...]} as JSON instead of tables')


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Run the experiment, write its report to --out and print its tables (or JSON)."""
    # Imported here so that `graspsim --help` stays fast.
    from graspsim.jsonfile import json_ready
    from graspsim.learn.config import ExperimentConfig, load_config
    from graspsim.learn.dataset import read_grasps
    from graspsim.learn.experiment import run_experiment
    from graspsim.report.tables import check_output_dir, thesis_tables, write_report

    config = load_config(args.config) if args.config else ExperimentConfig()
    if args.n_jobs is not None:
        if args.n_jobs == 0 or args.n_jobs < -1:
            raise ConfigError(f"--n-jobs: {args.n_jobs} is not a worker count; use N >= 1 or -1")
        config = config.replace(n_jobs=args.n_jobs)
    out_dir = check_output_dir(args.out)
    grasps = read_grasps(
        args.dataset, args.features, args.surrogate, args.truth,
        drop_nonfinite=config.drop_nonfinite,
    )
    result = run_experiment(grasps, config)
    paths = write_report(result, out_dir)
    if args.json:
        print(json.dumps(json_ready({
            "results": result.summary(),
            "tpr_at_fpr": result.tpr_summary(),
            "out": str(out_dir),
            "files": [str(p) for p in paths],
            "n_rows": result.n_rows,
            "n_dropped_nonfinite": result.n_dropped,
        })))
        return 0
    dropped = f", {result.n_dropped} non-finite row(s) left out" if result.n_dropped else ""
    print(
        f"{result.source}: {result.n_rows} grasps{dropped}, {config.n_splits} splits, "
        f"{result.elapsed_seconds:.1f} s\n"
    )
    for table in thesis_tables(result):
        print(table.to_markdown())
    print(f"wrote {len(paths)} files to {out_dir}")
    return 0
