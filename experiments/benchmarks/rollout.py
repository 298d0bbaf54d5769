"""Benchmark: our shake-trial loop against bare ``mj_step`` on the same compiled model.

The baseline steps exactly the trials' physics (same models, initial states and controls) with
``mj_step`` one step at a time from Python; our loop is the whole ``TrialRunner.shake`` (model
copies, perturbations, trajectories, one ``mujoco.rollout`` call, outcome evaluation). Prints one
JSON line: ``steps_per_s`` (ours, 1 thread), ``raw_steps_per_s``, ``harness_ratio`` (target >=
0.9), ``trials_per_s_1`` and ``trials_per_s_2`` (1 and 2 threads, closed state included) and
``realtime_factor`` (simulated seconds per wall second, 1 thread).

    .venv/bin/python experiments/benchmarks/rollout.py [--object soda_can] [--grasp wrap]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np

from graspsim.sim import ShakeConfig, TrialRunner, reference_grasp, shake_scene
from graspsim.sim.trajectory import perturbation


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--object", default="soda_can")
    parser.add_argument("--grasp", default="wrap")
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    config = ShakeConfig()
    grasp = reference_grasp(args.object, args.grasp)
    scene = shake_scene(args.object, config.scene)
    runner = TrialRunner(scene, config)
    steps = runner.line.steps * args.trials

    # baseline: the same trials' physics, stepped by bare mj_step
    model, hand, palm = runner.grasp_model(grasp)
    prepared = [runner.prepare(grasp, model, hand, palm,
                               perturbation(np.random.default_rng([0, i]), config))
                for i in range(args.trials)]
    raw = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        for p in prepared:
            data = mujoco.MjData(p.model)
            mujoco.mj_setState(p.model, data, p.state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            for ctrl in p.ctrl:
                data.ctrl[:] = ctrl
                mujoco.mj_step(p.model, data)
        raw.append(steps / (time.perf_counter() - start))

    def timed(nthread: int, with_closed: bool) -> float:
        best = np.inf
        for _ in range(args.repeats):
            start = time.perf_counter()
            result = runner.shake(grasp, trials=args.trials, seed=0, nthread=nthread,
                                  with_closed=with_closed)
            best = min(best, time.perf_counter() - start)
        assert result.statuses["unstable"] == 0
        return best

    ours = steps / timed(1, with_closed=False)
    raw_best = max(raw)
    print(json.dumps({
        "benchmark": "rollout",
        "object": args.object,
        "grasp": args.grasp,
        "trial_seconds": runner.line.steps * runner.line.dt,
        "steps_per_trial": runner.line.steps,
        "steps_per_s": round(ours),
        "raw_steps_per_s": round(raw_best),
        "harness_ratio": round(ours / raw_best, 3),
        "trials_per_s_1": round(args.trials / timed(1, with_closed=True), 3),
        "trials_per_s_2": round(args.trials / timed(2, with_closed=True), 3),
        "realtime_factor": round(ours * runner.line.dt, 1),
        "cpu_count": os.cpu_count(),
    }))


if __name__ == "__main__":
    main()
