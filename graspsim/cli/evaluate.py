"""``graspsim evaluate``: the thesis' precision-filtering experiment on a labelled dataset."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from graspsim.errors import ConfigError
from graspsim.schema import SURROGATE_COLUMN, TRUTH_COLUMN


def _column_list(text: str) -> tuple[str, ...]:
    names = tuple(name.strip() for name in text.split(","))
    if not names or any(not name for name in names):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated column names like a,b,c, got {text!r}"
        )
    return names


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        help="kd-tree precision-filtered prediction over random splits (thesis ch. 3-4)",
        description=(
            "Train the global GP, global LR and local LR on the surrogate label (energy below a "
            "threshold), calibrate the kd-tree precision filter on a second third with the ground "
            "truth (success rate >= 0.8) and score the test third, over many random splits. "
            "Writes Table 4.1, Table A.1 and the TPR-at-FPR sweep as Markdown, CSV and JSON."
        ),
    )
    parser.add_argument(
        "dataset", metavar="DATASET", type=Path,
        help="Parquet file, folder of Parquet shards (graspsim generate), or CSV file",
    )
    parser.add_argument(
        "--config", metavar="FILE", type=Path,
        help="TOML settings ([evaluate] table); default: the thesis' (experiments/evaluate.toml)",
    )
    parser.add_argument(
        "--features", metavar="COL,COL,...", type=_column_list,
        help="feature columns (default: the eleven metrics of graspsim.schema)",
    )
    parser.add_argument(
        "--surrogate", metavar="COL", default=SURROGATE_COLUMN,
        help=f"surrogate energy column (default: {SURROGATE_COLUMN})",
    )
    parser.add_argument(
        "--truth", metavar="COL", default=TRUTH_COLUMN,
        help=f"ground-truth success-rate column (default: {TRUTH_COLUMN})",
    )
    parser.add_argument("--out", metavar="DIR", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--n-jobs", metavar="N", type=int, default=None,
        help="parallel workers for the splits (overrides the config's n_jobs)",
    )
    parser.add_argument(
        "--json", action="store_true", help='print {"results": [...]} as JSON instead of tables'
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # Imported here so that `graspsim --help` stays fast.
    from graspsim.learn.config import ExperimentConfig, load_config
    from graspsim.learn.dataset import read_grasps
    from graspsim.learn.experiment import run_experiment
    from graspsim.learn.tables import check_output_dir, json_ready, thesis_tables, write_report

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
