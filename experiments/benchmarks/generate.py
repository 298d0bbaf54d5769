"""Benchmark: ``graspsim generate`` throughput with 1 and 2 local workers, and the projected wall
time of the thesis' dataset on this machine.

Runs the first ``--grasps`` grasps of every object of ``--config`` (default
experiments/thesis.toml: nine objects, ten trials; 3 grasps each = 27 grasps, the same grasps as
the thesis run's first three per object) end to end through :func:`graspsim.data.generate`
(worker start-up, sampling, scoring, shaking, journal, shards), once per worker count, each into
a fresh folder. Prints one JSON line:

- ``grasps_per_s_1``, ``grasps_per_s_2``: grasps per wall second with 1 and 2 workers;
- ``scaling``: their ratio (the label-cost target: >= 1.6 on two free cores);
- ``projected_thesis_seconds``: the config's full task count divided by the throughput with one
  worker per core (the label-cost target: <= 300 on a 2-core machine);
- ``seconds_per_grasp``: mean wall seconds per grasp of sampling, scoring and shaking (1-worker
  run, so they are not inflated by two workers sharing the machine);
- ``load_average``: the 1-minute load before and after (other jobs make the numbers noisy).

    .venv/bin/python experiments/benchmarks/generate.py [--config FILE] [--grasps 3]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from graspsim.data import generate, load_config, read_dataset
from graspsim.paths import EXPERIMENTS_DIR


def run(config, workers: int, root: Path) -> tuple[float, dict]:
    out = root / f"workers-{workers}"
    start = time.perf_counter()
    result = generate(config, out, workers=workers, progress=False)
    seconds = time.perf_counter() - start
    table = read_dataset(out, rejected=True)
    split = {k: float(sum(v for v in table.column(k).to_pylist() if v is not None)
                      / max(1, table.num_rows))
             for k in ("sample_seconds", "score_seconds", "shake_seconds")}
    return result.new / seconds, split


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--config", type=Path, default=EXPERIMENTS_DIR / "thesis.toml")
    parser.add_argument("--grasps", type=int, default=3, help="grasps per object to time")
    args = parser.parse_args()

    full = load_config(args.config)
    config = full.replace_dataset(grasps_per_object=min(args.grasps,
                                                        full.dataset.grasps_per_object))
    cores = os.cpu_count() or 1
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="graspsim-bench-") as tmp:
        root = Path(tmp)
        rate1, split1 = run(config, 1, root)
        rate2, _ = run(config, 2, root)
        rate_all = rate2 if cores <= 2 else run(config, cores, root)[0]
    print(json.dumps({
        "config": str(args.config), "grasps_timed": config.n_tasks,
        "trials": config.dataset.trials,
        "grasps_per_s_1": round(rate1, 4), "grasps_per_s_2": round(rate2, 4),
        "scaling": round(rate2 / rate1, 3),
        "projected_thesis_seconds": round(full.n_tasks / rate_all, 1),
        "projected_workers": min(cores, 2) if cores <= 2 else cores,
        "seconds_per_grasp": {k.split("_")[0]: round(v, 3) for k, v in split1.items()},
        "cpu_count": cores,
        "load_average": [round(load_before, 2), round(os.getloadavg()[0], 2)],
    }))


if __name__ == "__main__":
    main()
