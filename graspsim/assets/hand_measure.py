"""Measurements of the Barrett model's physics: free closing, fingertip force, wrist tracking.

Each builds a small scene around ``barrett.xml`` with ``mujoco.MjSpec``, runs real MuJoCo physics
and returns plain numbers; ``graspsim hand info --measure`` prints them and the tests check them
against the reference values of ``models/barrett/README.md``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from graspsim.assets.hand import (
    BARRETT_XML,
    COUPLING_RATIO,
    FINGER_CLOSE,
    FINGERS,
    BarrettHand,
)
from graspsim.rotations import mj_mat_to_quat, pose_matrix

#: Palm-down grasp pose used by the tracking measurement: palm face 1 cm above a box's top.
PALM_DOWN = (0.0, 1.0, 0.0, 0.0)


def warnings_raised(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo warnings counted in ``data`` (name -> count), empty when there were none."""
    return {mujoco.mjtWarning(i).name: int(data.warning[i].number)
            for i in range(len(data.warning)) if data.warning[i].number}


def _hand_spec() -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(BARRETT_XML))


def free_closing(duration: float = 1.6, options=None) -> dict:
    """Close all fingers from open with nothing in the way (spread 0, wrist still).

    ``options``: an object with ``apply(opt)`` (``graspsim.sim.SceneSettings``) that sets the
    physics options to measure with; None keeps ``barrett.xml``'s own.

    Returns time (T,) s, proximal and distal (T, 3) rad, closing_time (s, first time every joint is
    within 0.01 rad of its closed limit, None if never), the final fingertips (3, 3) metres in the
    palm frame (the wrist is at the origin), and warnings.
    """
    hand = BarrettHand.load()
    if options is not None:
        options.apply(hand.model.opt)
    m, d = hand.model, mujoco.MjData(hand.model)
    hand.set_configuration(d, spread=0.0, proximal=np.zeros(3), distal=np.zeros(3))
    d.ctrl[hand.finger_ctrl_ids] = FINGER_CLOSE
    limits_p = m.jnt_range[[m.joint(f"{f}_prox").id for f in FINGERS], 1]
    limits_d = m.jnt_range[[m.joint(f"{f}_dist").id for f in FINGERS], 1]
    n = int(round(duration / m.opt.timestep))
    time, prox, dist = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
    closing_time = None
    for k in range(n):
        mujoco.mj_step(m, d)
        time[k] = d.time
        prox[k] = d.qpos[hand.proximal_qpos_ids]
        dist[k] = d.qpos[hand.distal_qpos_ids]
        if closing_time is None and np.all(prox[k] > limits_p - 0.01) and np.all(
                dist[k] > limits_d - 0.01):
            closing_time = float(d.time)
    return {"time": time, "proximal": prox, "distal": dist, "closing_time": closing_time,
            "fingertips": hand.fingertips(d), "warnings": warnings_raised(d)}


def fingertip_force(finger: str = "f3", contact_angle: float = 0.6, duration: float = 1.5,
                    options=None) -> dict:
    """Close one finger onto a fixed block and read the force on its distal link.

    ``options`` as for :func:`free_closing`.

    The block's face is placed where the fingertip reaches at proximal = ``contact_angle`` rad
    (distal = 1/3 of it), facing the fingertip's direction of travel there, so the finger squeezes
    with its full, torque-limited strength. Returns force_n (magnitude of the total contact force
    between the distal link and the block, N, via mj_contactForce), normal_force_n (its component
    along the face normal), and the final joint angles.
    """
    hand = BarrettHand.load()
    m, d = hand.model, mujoco.MjData(hand.model)
    i = FINGERS.index(finger)
    tip = m.site(f"{finger}_tip").id

    def tip_at(s):
        hand.set_configuration(d, spread=0.0, proximal=np.eye(3)[i] * s,
                               distal=np.eye(3)[i] * s * COUPLING_RATIO, forward=False)
        mujoco.mj_kinematics(m, d)
        return d.site_xpos[tip].copy()

    eps = 1e-6
    point = tip_at(contact_angle)
    travel = tip_at(contact_angle + eps) - tip_at(contact_angle - eps)
    normal = travel / np.linalg.norm(travel)
    side = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.cross(normal, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)

    spec = _hand_spec()
    half = 0.02
    facing = np.column_stack([normal, side, np.cross(normal, side)])  # block x along normal
    block = spec.worldbody.add_body(name="block", pos=point + normal * half,
                                    quat=mj_mat_to_quat(facing))
    block.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, 0.03, 0.03])
    m = spec.compile()
    if options is not None:
        options.apply(m.opt)
    d = mujoco.MjData(m)
    hand = BarrettHand(m)
    hand.set_configuration(d, spread=0.0, proximal=np.zeros(3), distal=np.zeros(3))
    d.ctrl[hand.ctrl_ids[finger]] = FINGER_CLOSE
    for _ in range(int(round(duration / m.opt.timestep))):
        mujoco.mj_step(m, d)
    pair = {m.geom("block").id, m.geom(f"{finger}_distal").id}
    total = np.zeros(3)
    wrench = np.zeros(6)
    for c in range(d.ncon):
        contact = d.contact[c]
        if {int(contact.geom[0]), int(contact.geom[1])} == pair:
            mujoco.mj_contactForce(m, d, c, wrench)
            total += contact.frame.reshape(3, 3).T @ wrench[:3]
    return {"finger": finger, "force_n": float(np.linalg.norm(total)),
            "normal_force_n": float(abs(total @ normal)),
            "proximal": float(d.qpos[hand.proximal_qpos_ids[i]]),
            "distal": float(d.qpos[hand.distal_qpos_ids[i]]),
            "warnings": warnings_raised(d)}


def shake_trial(mass: float = 0.5, amplitude: float = 0.05, frequency: float = 2.0,
                cycles: int = 2):
    """The shake measurement's scene and open-loop commands, ready for mj_step or rollout.

    The box (0.08 x 0.08 x 0.10 m, ``mass`` kg, friction 0.5) stands on a table; the palm faces
    down 1 cm above it. Phases: close 1.3 s, lift 0.15 m in 1 s, then per world axis: move to
    -amplitude (0.5 s), ``cycles`` cycles of -amplitude cos(2 pi f t), return (0.5 s).

    Returns (model, hand, ctrl (T, nu), poses (T, 4, 4) commanded palm poses, windows: the
    (start, stop) step indices of the three shakes).
    """
    spec = _hand_spec()
    world = spec.worldbody
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.3, 0.3, 0.02],
                   pos=[0, 0, -0.02])
    box = world.add_body(name="box", pos=[0, 0, 0.05])
    box.add_freejoint()
    box.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, 0.05], mass=mass,
                 friction=[0.5, 0.005, 0.0001])
    model = spec.compile()
    hand = BarrettHand(model)
    grasp = pose_matrix([0.0, 0.0, 0.11], PALM_DOWN)
    hand.set_mount(grasp)
    dt = model.opt.timestep

    def steps(seconds):
        return int(round(seconds / dt))

    def ramp(n):
        return (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n))) / 2.0

    lift = np.array([0.0, 0.0, 0.15])
    offsets = [np.zeros((steps(1.3), 3)), ramp(steps(1.0))[:, None] * lift]
    windows = []
    omega = 2.0 * np.pi * frequency
    for axis in range(3):
        unit = np.eye(3)[axis]
        offsets.append(lift - amplitude * ramp(steps(0.5))[:, None] * unit)
        t = np.arange(steps(cycles / frequency)) * dt
        start = sum(len(o) for o in offsets)
        offsets.append(lift - amplitude * np.cos(omega * t)[:, None] * unit)
        windows.append((start, start + len(t)))
        offsets.append(lift - amplitude * ramp(steps(0.5))[::-1, None] * unit)
    offsets = np.concatenate(offsets)
    poses = np.repeat(grasp[None], len(offsets), axis=0)
    poses[:, :3, 3] += offsets
    ctrl = np.zeros((len(poses), model.nu))
    ctrl[:, hand.wrist_ctrl_ids] = hand.wrist_ctrl_trajectory(poses, dt)
    ctrl[:, hand.finger_ctrl_ids] = FINGER_CLOSE
    ctrl[:, hand.spread_ctrl_id] = 0.0
    return model, hand, ctrl, poses, windows


def shake_tracking(mass: float = 0.5, amplitude: float = 0.05, frequency: float = 2.0,
                   cycles: int = 2) -> dict:
    """Grasp a box, lift it, shake it along world x, y, z (:func:`shake_trial`) and measure.

    Returns the largest palm position error against the commanded trajectory during the shake
    cycles (mm, overall and per axis), the box's drift relative to the palm from the first shake
    to the end of the last (mm), whether the box stayed in hand, and the MuJoCo warnings.
    """
    model, hand, ctrl, poses, windows = shake_trial(mass, amplitude, frequency, cycles)
    data = mujoco.MjData(model)
    hand.set_configuration(data, pose=poses[0], spread=0.0, proximal=np.zeros(3),
                           distal=np.zeros(3))
    box_id = model.body("box").id
    error = np.empty(len(poses))
    relative = np.empty((len(poses), 3))
    for k in range(len(poses)):
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
        error[k] = np.linalg.norm(data.xpos[hand.palm_id] - poses[k, :3, 3])
        rot = data.xmat[hand.palm_id].reshape(3, 3)
        relative[k] = rot.T @ (data.xpos[box_id] - data.xpos[hand.palm_id])
    per_axis = [float(error[a:b].max() * 1000.0) for a, b in windows]
    drift = np.linalg.norm(relative[windows[-1][1]] - relative[windows[0][0]]) * 1000.0
    return {"max_error_mm": max(per_axis), "max_error_mm_per_axis": per_axis,
            "object_drift_mm": float(drift),
            "object_held": bool(data.xpos[box_id][2] > 0.15),
            "warnings": warnings_raised(data)}
