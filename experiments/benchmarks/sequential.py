"""Benchmark: what sequential decision (``[shake] sequential_decision``) saves, and that it keeps
every label.

On a seeded set of sampled grasps over the nine objects (``--per-object`` each, sampled as
``label_cost.py`` samples them: with the reference protocol's closing, so the set is the same
whatever ``--preset``), every grasp is shaken under ``--preset`` twice with the same
trial seed, all trials and with sequential decision, the tasks interleaved on ``--workers``
processes. Prints one JSON line: ``speedup`` (CPU seconds of shake trials per grasp, all trials
/ sequential), ``trials_ratio`` (valid trials run, the same), ``label_agreement`` (share of the
grasps labelled by all their trials with the same label both ways: 1.0 by construction, so
anything else is a bug), and ``rate_change`` (mean
absolute change of the recorded success rate: what the option costs).

    .venv/bin/python experiments/benchmarks/sequential.py [--preset reference] [--per-object 6]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from label_cost import OBJECTS, sample_task, shake_task  # noqa: E402


def main() -> None:
    from graspsim.sim.config import preset_trials

    parser = argparse.ArgumentParser()
    parser.add_argument("--preset", default="reference")
    parser.add_argument("--per-object", type=int, default=6)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--seed", type=int, default=0, help="the grasp set's seed")
    args = parser.parse_args()
    start = time.perf_counter()
    trials = preset_trials(args.preset)
    full, early = {"preset": args.preset}, {"preset": args.preset, "sequential_decision": True}
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(args.workers, mp_context=context) as pool:
        reference = {"preset": "reference"}  # the same grasps whatever --preset
        sampled = list(pool.map(sample_task, [(name, i, args.seed, reference)
                                              for name in OBJECTS
                                              for i in range(args.per_object)]))
        tasks = [(s["grasp"], shake, trials, 1000) for s in sampled for shake in (full, early)]
        done = list(pool.map(shake_task, tasks, chunksize=2))
    runs = {"all": done[0::2], "sequential": done[1::2]}
    labelled = [(a, b) for a, b in zip(runs["all"], runs["sequential"], strict=True)
                if a[1] is not None]
    cpu = {k: sum(r[2] for r in v) for k, v in runs.items()}
    run_trials = {k: sum(len(r[3]) for r in v) for k, v in runs.items()}
    print(json.dumps({
        "benchmark": "sequential", "preset": args.preset, "trials": trials,
        "n_grasps": len(sampled), "n_labelled": len(labelled),
        "speedup": round(cpu["all"] / cpu["sequential"], 3),
        "trials_ratio": round(run_trials["all"] / run_trials["sequential"], 3),
        "label_agreement": round(float(np.mean([a[1] == b[1] for a, b in labelled])), 4),
        "rate_change": round(float(np.mean([abs(a[0] - b[0]) for a, b in labelled])), 4),
        "shake_cpu_s_per_grasp": {k: round(v / len(sampled), 4) for k, v in cpu.items()},
        "valid_trials_per_grasp": {k: round(v / len(sampled), 2) for k, v in run_trials.items()},
        "workers": args.workers, "wall_seconds": round(time.perf_counter() - start, 1),
        "cpu_count": os.cpu_count(), "load_average": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
