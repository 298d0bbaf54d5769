"""Benchmark of graspsim.learn: seconds per split of the GP and LR, and the thesis grid's wall time.

    .venv/bin/python experiments/benchmarks/learn.py [--dataset PATH] [--n-jobs 2] [--splits 100]

Prints one JSON line. The grid is the thesis' Table 4.1 / A.1 setting: three classifiers, six
precision cutoffs (none, 0.5 ... 0.9), 100 splits, bin size 30, energy threshold 30, run with
``n_jobs`` workers (2 cores: target ``grid_seconds <= 30``). ``gp_seconds_per_split`` and
``lr_seconds_per_split`` are the mean fit-and-predict times of the global GP and global LR in one
split, measured inside the grid's workers (the thesis measured 1.07 s and 0.171 s on its 522
grasps). Without ``--dataset`` the data are 522 synthetic grasps with 11 features
(:func:`graspsim.learn.make_surrogate_grasps`), the thesis' size.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from graspsim.learn import ExperimentConfig, make_surrogate_grasps, read_grasps, run_experiment


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", help="Parquet file or folder, or CSV (schema column names)")
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--splits", type=int, default=100)
    args = parser.parse_args()

    grasps = read_grasps(args.dataset) if args.dataset else make_surrogate_grasps(522, 11, seed=0)
    config = ExperimentConfig(
        n_splits=args.splits,
        bin_sizes=(30,),
        energy_thresholds=(30.0,),
        precision_cutoffs=(None, 0.5, 0.6, 0.7, 0.8, 0.9),
        n_jobs=args.n_jobs,
    )
    start = time.perf_counter()
    result = run_experiment(grasps, config)
    grid_seconds = time.perf_counter() - start  # includes starting the joblib workers
    print(json.dumps({
        "gp_seconds_per_split": round(result.seconds_per_split("global_gp"), 4),
        "lr_seconds_per_split": round(result.seconds_per_split("global_lr"), 4),
        "local_lr_seconds_per_split": round(result.seconds_per_split("local_lr"), 4),
        "grid_seconds": round(grid_seconds, 2),
        "grid_target_seconds": 30,
        "thesis_gp_seconds_per_split": 1.07,
        "thesis_lr_seconds_per_split": 0.171,
        "n_splits": config.n_splits,
        "n_jobs": config.n_jobs,
        "cpu_count": os.cpu_count(),
        "n_rows": grasps.n_rows,
        "n_features": len(grasps.feature_names),
        "dataset": grasps.source,
    }))


if __name__ == "__main__":
    main()
