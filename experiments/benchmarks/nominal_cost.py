"""Benchmark: the extra cost of the nominal trial (``[shake] nominal_trial``), a surrogate.

On the first "hold" reference grasp of each of the nine objects (``objects/<name>/grasps.json``:
every trial runs every phase), or with ``--dataset DIR`` on ``--n`` grasps of a dataset (its
mix of holding and failing grasps; a grasp whose perturbed trials stop at the lift while its
nominal trial holds costs more than a tenth), the same ten perturbed trials run with and without
the nominal trial, one thread, best of ``--repeats``. The generator hands the sampler's closing
of the grasp (which it simulates anyway, to score the closed hand) to the nominal trial, which
goes on from it (``TrialRunner.shake(..., closing=)``); so does the benchmark, with the closing
simulated before the timing. Prints one JSON line: ``extra_cost`` (CPU seconds with / without,
minus 1; issue target <= 0.10), ``extra_cost_reclosing`` (the same when the nominal trial
simulates its closing again, as a standalone ``graspsim shake`` does), ``seconds_without``,
``seconds_with``, ``seconds_with_reclosing`` (summed over the grasps), ``n_grasps`` and
``source``.

    .venv/bin/python experiments/benchmarks/nominal_cost.py [--dataset DIR --n 40]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from graspsim.objects import builtin_names
from graspsim.sim import ShakeConfig, TrialRunner, reference_grasps, shake_scene


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--dataset", help="a dataset folder: shake its grasps instead")
    parser.add_argument("--n", type=int, default=40, help="grasps of --dataset (evenly spaced)")
    args = parser.parse_args()
    plain, nominal = ShakeConfig(), ShakeConfig(nominal_trial=True)
    totals = {"without": 0.0, "with": 0.0, "with_reclosing": 0.0}
    grasps = 0
    for name, grasp in _grasps(args):
        scene = shake_scene(name, plain.scene)
        with_nominal = TrialRunner(scene, nominal)
        trial = with_nominal.nominal_trial(grasp)
        closing = None if trial.invalid else with_nominal.closing(trial)  # the sampler's
        runs = {"without": (TrialRunner(scene, plain), None),
                "with": (with_nominal, closing), "with_reclosing": (with_nominal, None)}
        for key, (runner, handed) in runs.items():
            runner.shake(grasp, args.trials, 0, nthread=1, with_closed=False)  # warm caches
            best = float("inf")
            for _ in range(args.repeats):
                start = time.process_time()
                runner.shake(grasp, args.trials, 0, nthread=1, with_closed=False, closing=handed)
                best = min(best, time.process_time() - start)
            totals[key] += best
        grasps += 1
    print(json.dumps({"benchmark": "nominal_cost", "n_grasps": grasps, "trials": args.trials,
                      "source": args.dataset or "reference hold grasps",
                      "seconds_without": round(totals["without"], 3),
                      "seconds_with": round(totals["with"], 3),
                      "seconds_with_reclosing": round(totals["with_reclosing"], 3),
                      "extra_cost": round(totals["with"] / totals["without"] - 1.0, 4),
                      "extra_cost_reclosing": round(
                          totals["with_reclosing"] / totals["without"] - 1.0, 4)}))


def _grasps(args):
    """(object, grasp) pairs: the reference hold grasps, or evenly spaced rows of a dataset."""
    if not args.dataset:
        for name in builtin_names():
            yield name, next(g for g in reference_grasps(name) if g.expect == "hold")
        return
    from graspsim.data import read_dataset
    from graspsim.data.record import record_grasp

    rows = read_dataset(args.dataset).to_pylist()
    for k in np.linspace(0, len(rows) - 1, min(args.n, len(rows))).astype(int):
        yield rows[k]["object"], record_grasp(rows[k])


if __name__ == "__main__":
    main()
