"""Benchmark: how fast the Barrett hand simulates in a grasp-lift-shake trial.

The trial is graspsim.assets.hand_measure.shake_trial (a 0.5 kg box grasped, lifted 0.15 m and
shaken +-5 cm at 2 Hz along x, y, z; 5.3 s simulated at dt = 2 ms). Prints one JSON line:

- ``python_loop_steps_per_s``: mj_step called from a Python loop, ctrl set each step;
- ``rollout_steps_per_s_1thread`` / ``_2threads``: the same open-loop ctrl through
  mujoco.rollout (C threads, no Python per step), 10 trials per call;
- ``raw_mj_step_steps_per_s``: the baseline, mujoco.rollout of the same model with no ctrl
  change -- the hand holding still on the table -- i.e. raw mj_step speed of the scene;
- ``box_only_steps_per_s``: the box on the table without the hand, to show the hand's own cost;
- ``thesis_dataset_minutes_2_cores``: 522 grasps x 10 trials x 7 s at the 2-thread rate.

    .venv/bin/python experiments/benchmarks/hand.py
"""

from __future__ import annotations

import json
import time

import mujoco
import numpy as np
from mujoco import rollout

from graspsim.assets.hand_measure import shake_trial


def initial_state(model, hand, pose):
    data = mujoco.MjData(model)
    hand.set_configuration(data, pose=pose, spread=0.0, proximal=np.zeros(3), distal=np.zeros(3))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    return state


def rollout_rate(model, state, ctrl, trials, threads):
    datas = [mujoco.MjData(model) for _ in range(threads)]
    states = np.repeat(state[None], trials, axis=0)
    controls = np.repeat(ctrl[None], trials, axis=0)
    rollout.rollout(model, datas, states, controls[:, :10])  # warm-up: thread pool, caches
    start = time.perf_counter()
    rollout.rollout(model, datas, states, controls)
    return trials * len(ctrl) / (time.perf_counter() - start)


def main() -> None:
    model, hand, ctrl, poses, _ = shake_trial()
    state = initial_state(model, hand, poses[0])

    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    start = time.perf_counter()
    for row in ctrl:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
    python_rate = len(ctrl) / (time.perf_counter() - start)
    held = bool(data.xpos[model.body("box").id][2] > 0.15)

    one = rollout_rate(model, state, ctrl, trials=10, threads=1)
    two = rollout_rate(model, state, ctrl, trials=10, threads=2)
    still = np.repeat(ctrl[:1], len(ctrl), axis=0)
    raw = rollout_rate(model, state, still, trials=10, threads=1)

    box = mujoco.MjSpec()
    box.option.timestep = model.opt.timestep
    box.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.3, 0.3, 0.02], pos=[0, 0, -0.02])
    body = box.worldbody.add_body(pos=[0, 0, 0.05])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, 0.05], mass=0.5)
    box_model = box.compile()
    box_data = mujoco.MjData(box_model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    box_state = np.empty(mujoco.mj_stateSize(box_model, spec))
    mujoco.mj_getState(box_model, box_data, box_state, spec)
    box_rate = rollout_rate(box_model, box_state, np.zeros((len(ctrl), 0)), trials=10, threads=1)

    steps_per_trial = 7.0 / model.opt.timestep
    minutes = 522 * 10 * steps_per_trial / two / 60.0
    print(json.dumps({
        "benchmark": "hand",
        "trial_steps": len(ctrl),
        "timestep": model.opt.timestep,
        "object_held": held,
        "python_loop_steps_per_s": round(python_rate),
        "rollout_steps_per_s_1thread": round(one),
        "rollout_steps_per_s_2threads": round(two),
        "raw_mj_step_steps_per_s": round(raw),
        "box_only_steps_per_s": round(box_rate),
        "thesis_dataset_minutes_2_cores": round(minutes, 1),
    }))


if __name__ == "__main__":
    main()
