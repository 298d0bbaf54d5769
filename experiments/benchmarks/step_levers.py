"""Benchmark: what the physics-step levers of the label-cost issue buy, one at a time.

For reference grasps on three objects (the soda can, the coil with its 75 hulls, the pitcher)
it steps the nominal trial (the whole 3,750-step reference protocol) with bare ``mj_step``, once
with the scene's settings (the baseline) and once per lever, each repeated and timed with
``time.process_time`` (the fastest repeat counts), and reports per lever the step-time ratio
(``speedup``: baseline seconds / lever seconds), the mean Newton iterations per step, and how
far the object's final position moved from the baseline's (``object_moved_mm``: a lever that
moves it is not free). MuJoCo's own ``data.timer`` split of the baseline step is printed beside.

Levers: solver ``tolerance`` 1e-6 and 1e-5 (scene: 1e-8), ``iterations`` 20 (100),
``ls_tolerance`` 0.1 (0.01), ``ccd_iterations`` 10 (50), the pyramidal friction cone (elliptic),
and MuJoCo's default ``impratio = 1`` with ``noslip_iterations = 10`` in place of impratio 100.
The last two change the contact model itself and fail ``graspsim validate`` checks (impratio 1:
10 of 21), so they are measured, not offered. Prints one JSON line.

    .venv/bin/python experiments/benchmarks/step_levers.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import json
import time

import mujoco
import numpy as np

from graspsim.sim import ShakeConfig, TrialRunner, reference_grasp, shake_scene
from graspsim.sim.rollout import STATE_SPEC

CASES = (("soda_can", "wrap"), ("coil", "wrap"), ("pitcher", "wrap"))


def _opt(**values):
    def apply(model: mujoco.MjModel) -> None:
        for key, value in values.items():
            setattr(model.opt, key, value)
    return apply


LEVERS = {
    "tolerance_1e-6": _opt(tolerance=1e-6),
    "tolerance_1e-5": _opt(tolerance=1e-5),
    "iterations_20": _opt(iterations=20),
    "ls_tolerance_0.1": _opt(ls_tolerance=0.1),
    "ccd_iterations_10": _opt(ccd_iterations=10),
    "pyramidal_cone": _opt(cone=mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "impratio_1_noslip_10": _opt(impratio=1.0, noslip_iterations=10),
}


def step_all(model: mujoco.MjModel, state: np.ndarray, ctrl: np.ndarray, body: int):
    """(CPU seconds, mean solver iterations, final object position, timer split)."""
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, STATE_SPEC)
    iters = 0
    start = time.process_time()
    for row in ctrl:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        iters += int(data.solver_niter[0])
    seconds = time.process_time() - start
    step = data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration or 1.0
    split = {mujoco.mjtTimer(i).name.removeprefix("mjTIMER_").lower():
             round(data.timer[i].duration / step, 3)
             for i in range(mujoco.mjtTimer.mjNTIMER)
             if data.timer[i].number and i != mujoco.mjtTimer.mjTIMER_STEP}
    return seconds, iters / len(ctrl), data.xpos[body].copy(), split


def moved_mm(a: np.ndarray, b: np.ndarray) -> float:
    return round(1000 * float(np.linalg.norm(a - b)), 2)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    config = ShakeConfig()
    out: dict = {"benchmark": "step_levers", "steps": None, "cases": {}}
    for name, grasp_name in CASES:
        scene = shake_scene(name, config.scene)
        runner = TrialRunner(scene, config)
        trial = runner.nominal_trial(reference_grasp(name, grasp_name))
        out["steps"] = len(trial.ctrl)
        models = {"baseline": trial.model}
        for lever, apply in LEVERS.items():
            model = copy.copy(trial.model)
            apply(model)
            models[lever] = model
        best = {k: None for k in models}
        for _ in range(args.repeats):
            for lever, model in models.items():
                run = step_all(model, trial.state, trial.ctrl, scene.object_body)
                if best[lever] is None or run[0] < best[lever][0]:
                    best[lever] = run
        base_s, base_it, base_pos, split = best["baseline"]
        out["cases"][f"{name}/{grasp_name}"] = {
            "baseline_steps_per_s": round(len(trial.ctrl) / base_s),
            "baseline_iterations": round(base_it, 2),
            "timer_split": split,
            "levers": {lever: {"speedup": round(base_s / s, 3), "iterations": round(it, 2),
                               "object_moved_mm": moved_mm(pos, base_pos)}
                       for lever, (s, it, pos, _) in best.items() if lever != "baseline"},
        }
    out["mean_speedup"] = {lever: round(float(np.mean([c["levers"][lever]["speedup"]
                                                       for c in out["cases"].values()])), 3)
                           for lever in LEVERS}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
