"""Test rigs with analytic answers, built with the shake scene's own contact physics.

Every rig here is a small MuJoCo model made with ``mujoco.MjSpec`` whose options come from a
:class:`~graspsim.sim.scene.SceneSettings` (timestep, integrator, cone, impratio, noslip) and whose
held object carries the object library's contact parameters
(:data:`graspsim.assets.object_mjcf.CONTACT`: condim, priority, solref, solimp, and the torsional
coefficient), so the friction combination is the shake scene's: the object's priority makes its
friction decide. Pads are the Barrett distal link's collision box (its size and contact class,
read from ``barrett.xml``), or a sphere of the pad's half-thickness where a single contact point
is needed. :mod:`graspsim.sim.validate` turns the rigs' measurements into checks.

Loads are applied gradually (gravity and torques ramp in over half a second), as a held object's
load builds up when a hand lifts it: a step load would measure the rig's ring-down, not friction.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from graspsim.assets.hand import BARRETT_XML, FINGER_CLOSE, BarrettHand
from graspsim.assets.object_mjcf import CONTACT, ROLLING_FRICTION, TORSIONAL_FRICTION
from graspsim.rotations import IDENTITY_QUAT, axis_rotation, quat_angle_deg
from graspsim.sim.scene import SceneSettings

GRAVITY = 9.81
#: Half-sizes (m) of the pinched box: 40 mm between the pads, 60 x 60 mm faces.
BOX_HALF = (0.02, 0.03, 0.03)
#: Carriage mass (kg) and the time (s) over which a load ramps in.
CARRIAGE_MASS = 1.0
RAMP = 0.5


def smooth_step(x) -> np.ndarray:
    """0 -> 1 over x in [0, 1] with zero slope at both ends (half a cosine); clipped outside."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return (1.0 - np.cos(np.pi * x)) / 2.0


@dataclasses.dataclass(frozen=True)
class Pad:
    """The contact geometry that presses on the object: a Barrett distal link's collision box."""

    half_size: tuple[float, float, float]  # along the pad's normal, then the two face axes
    friction: tuple[float, float, float]
    solref: tuple[float, float]
    solimp: tuple[float, ...]
    condim: int
    mass: float

    @classmethod
    def barrett_distal(cls) -> Pad:
        """Read from ``barrett.xml``: the F1 distal link's collision geom and its body mass."""
        model = mujoco.MjModel.from_xml_path(str(BARRETT_XML))
        geom = model.geom("f1_distal")
        size = np.asarray(geom.size, dtype=float)
        # the box's thinnest axis is its pad normal; the other two span the face
        order = np.argsort(size)
        return cls(half_size=tuple(float(size[i]) for i in (order[0], order[2], order[1])),
                   friction=tuple(float(v) for v in geom.friction),
                   solref=tuple(float(v) for v in geom.solref),
                   solimp=tuple(float(v) for v in geom.solimp),
                   condim=int(np.ravel(geom.condim)[0]),
                   mass=float(model.body_mass[model.body("f1_distal").id]))


def _solimp5(values) -> list[float]:
    values = list(values)
    return values + [0.5, 2.0][len(values) - 3:] if len(values) < 5 else values[:5]


def _add_object_box(body, mass: float, mu: float) -> None:
    body.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(BOX_HALF), mass=mass,
                  condim=CONTACT["condim"], priority=CONTACT["priority"],
                  friction=[mu, TORSIONAL_FRICTION, ROLLING_FRICTION],
                  solref=list(CONTACT["solref"]), solimp=_solimp5(CONTACT["solimp"]))


class PinchRig:
    """Two opposed pads on a vertical carriage squeeze a free box with a set normal force.

    The pads slide along the world x axis and are pushed by force actuators (``force`` N each);
    the carriage rides a vertical slide driven by a position servo with the Barrett wrist's
    gains (``wrist_z``: kp, kv), so it accelerates as the hand's wrist does. ``sphere`` pads touch
    the box at one point each (torsion); box pads touch face to face (the hand's real pads).
    The box has the object library's contact parameters and friction ``mu``.
    """

    def __init__(self, settings: SceneSettings, mu: float, force: float, mass: float,
                 pad: Pad, sphere: bool = False):
        hand = mujoco.MjModel.from_xml_path(str(BARRETT_XML))
        wrist = hand.actuator("wrist_z")
        self.kp, self.kv = float(wrist.gainprm[0]), float(-wrist.biasprm[2])
        spec = mujoco.MjSpec()
        spec.option.gravity = [0.0, 0.0, 0.0]
        car = spec.worldbody.add_body(name="carriage", pos=[0, 0, 1.0])
        car.add_joint(name="lift", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
        car.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01], pos=[0, 0, 0.1],
                     contype=0, conaffinity=0, mass=CARRIAGE_MASS)
        thickness = pad.half_size[0]
        for side in (1, -1):
            body = car.add_body(name=f"pad{side:+d}", pos=[side * (BOX_HALF[0] + thickness), 0, 0])
            body.add_joint(name=f"squeeze{side:+d}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                           axis=[-side, 0, 0], damping=5.0)
            geom = body.add_geom(name=f"pad{side:+d}", mass=pad.mass, condim=pad.condim,
                                 friction=list(pad.friction), solref=list(pad.solref),
                                 solimp=_solimp5(pad.solimp))
            if sphere:
                geom.type, geom.size = mujoco.mjtGeom.mjGEOM_SPHERE, [thickness, 0, 0]
            else:
                geom.type = mujoco.mjtGeom.mjGEOM_BOX
                geom.size = [thickness, pad.half_size[2], pad.half_size[1]]
            spec.add_actuator(name=f"squeeze{side:+d}", target=f"squeeze{side:+d}",
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)
        box = spec.worldbody.add_body(name="box", pos=[0, 0, 1.0])
        box.add_freejoint()
        _add_object_box(box, mass, mu)
        spec.add_actuator(name="lift", target="lift", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gainprm=[self.kp] + [0] * 9, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                          biasprm=[0, -self.kp, -self.kv] + [0] * 7)
        self.model = spec.compile()
        settings.apply(self.model.opt)
        self.data = mujoco.MjData(self.model)
        self.data.ctrl[:2] = force
        self.box = self.model.body("box").id
        self.carriage = self.model.body("carriage").id
        self.dt = self.model.opt.timestep

    def step(self, n: int, gravity=None, lift=None, lift_speed=None, torque=None) -> None:
        """n steps; per-step arrays (n,) of gravity (m/s^2, down), carriage height and speed
        (the servo's target leads by kv/kp x speed, as the wrist's does), torque (N m about x)."""
        m, d = self.model, self.data
        for k in range(n):
            if gravity is not None:
                m.opt.gravity[2] = -gravity[k]
            if lift is not None:
                d.ctrl[2] = lift[k] + (0.0 if lift_speed is None else
                                       self.kv / self.kp * lift_speed[k])
            if torque is not None:
                d.xfrc_applied[self.box, 3] = torque[k]
            mujoco.mj_step(m, d)

    def box_in_carriage(self) -> np.ndarray:
        """(3,) the box's position relative to the carriage, world axes, m."""
        return self.data.xpos[self.box] - self.data.xpos[self.carriage]

    def box_rotation_deg(self) -> float:
        """How far the box has turned from the world axes, deg."""
        return float(quat_angle_deg(IDENTITY_QUAT, self.data.xquat[self.box]))

    def warnings(self) -> int:
        """MuJoCo warnings raised so far, all kinds together."""
        return int(sum(w.number for w in self.data.warning))

    def steps(self, seconds: float) -> int:
        """Steps of the rig's timestep in ``seconds``."""
        return int(round(seconds / self.dt))


def pinch_slip(settings: SceneSettings, mu: float, force: float, mass: float, pad: Pad,
               accel: float = 0.0) -> float:
    """Slip (m) of the pinched box over a load test; NaN if MuJoCo warned.

    Squeeze 0.3 s without gravity, ramp gravity in over :data:`RAMP`, hold 0.5 s. With ``accel``
    > 0 the carriage then rises with that upward acceleration for 0.4 s (reached and left over
    0.1 s each), slows to rest at a quarter of it and rests 0.3 s: the box carries m (g + a)
    while accelerating. The slip is the box's net displacement in the carriage from before the
    load to the end, so the integrator's lag while accelerating (see :func:`hand_hold`), which
    it returns as the carriage slows, is not counted as slip, while real slip is.
    """
    rig = PinchRig(settings, mu, force, mass, pad)
    rig.step(rig.steps(0.3))
    start = rig.box_in_carriage().copy()
    n = rig.steps(RAMP + 0.5)
    rig.step(n, gravity=GRAVITY * smooth_step(np.arange(n) * rig.dt / RAMP))
    if accel > 0.0:
        acc = acceleration_profile(accel, rig.dt)
        speed = np.cumsum(acc) * rig.dt
        height = np.cumsum(speed) * rig.dt
        rig.step(len(acc), gravity=np.full(len(acc), GRAVITY), lift=height, lift_speed=speed)
    if rig.warnings() or not np.all(np.isfinite(rig.data.qpos)):
        return float("nan")
    return float(np.linalg.norm(rig.box_in_carriage() - start))


def acceleration_profile(accel: float, dt: float, hold: float = 0.4, edge: float = 0.1,
                         rest: float = 0.3) -> np.ndarray:
    """(n,) upward accelerations: rise to ``accel`` over ``edge``, hold, fall to 0 over ``edge``,
    then slow to rest at accel / 4 (with the same edges) and rest ``rest`` s."""
    def pulse(level, plateau):
        n_edge, n_hold = int(round(edge / dt)), int(round(plateau / dt))
        ramp = smooth_step(np.arange(n_edge) / max(n_edge, 1))
        return level * np.concatenate([ramp, np.ones(n_hold), ramp[::-1]])

    up = pulse(accel, hold)
    gained = up.sum() * dt
    down_level = accel / 4.0
    down_hold = max(gained / down_level - edge, 0.0)
    down = pulse(-down_level, down_hold)
    down *= gained / max(-down.sum() * dt, 1e-12)  # exactly back to rest
    return np.concatenate([up, down, np.zeros(int(round(rest / dt)))])


def twist_rotation(settings: SceneSettings, mu: float, force: float, torque: float,
                   pad: Pad) -> float:
    """Rotation (deg) of a box pinched by two single-point (sphere) pads when a torque about the
    pinch axis ramps in over :data:`RAMP` and is held 0.5 s (no gravity); NaN if MuJoCo warned."""
    rig = PinchRig(settings, mu, force, 0.2, pad, sphere=True)
    rig.step(rig.steps(0.3))
    n = rig.steps(RAMP + 0.5)
    rig.step(n, torque=torque * smooth_step(np.arange(n) * rig.dt / RAMP))
    if rig.warnings() or not np.all(np.isfinite(rig.data.qpos)):
        return float("nan")
    return rig.box_rotation_deg()


def largest_held(holds, expected: float, low: float = 0.25, high: float = 2.0,
                 iterations: int = 11) -> float:
    """The largest load (by bisection between ``low`` and ``high`` x ``expected``) for which
    ``holds(load)`` is true; 0 when even the lowest fails, ``high x expected`` when the highest
    holds (both fail any tolerance, as they should)."""
    lo, hi = low * expected, high * expected
    if holds(hi):
        return hi
    if not holds(lo):
        return 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if holds(mid):
            lo = mid
        else:
            hi = mid
    return lo


# -- the hand holding a box ---------------------------------------------------------------------

#: Half-sizes (m) of the box the hand holds: 50 mm across the fingers, 80 mm along gravity.
HAND_BOX_HALF = (0.04, 0.025, 0.03)  # palm x (along gravity), palm y (closing), palm z


def hand_hold(settings: SceneSettings, mass: float = 0.5, mu: float = 0.6,
              hold: float = 10.0, accel: float = 24.4, speed: float = 0.74,
              twist_accel: float = 255.0, twist_speed: float = 7.7) -> dict:
    """The Barrett hand (``barrett.xml`` with the scene's options) pinches a free box.

    The palm faces sideways (approach = world +x), so gravity pulls along the finger pads and
    only friction holds the box; the box floats 15 mm from the palm while the fingers close
    (1.2 s) and settle (0.3 s); gravity ramps in over :data:`RAMP`; the hand holds still for
    ``hold`` s; then the wrist raises it with upward acceleration ``accel`` until it moves at
    ``speed`` (defaults: the shake's peak acceleration and speed), then slows at a quarter of
    ``accel`` to rest (:func:`acceleration_profile`); last, the wrist twists about the approach
    axis with angular acceleration ``twist_accel`` until it turns at ``twist_speed`` (the twist's
    peaks), and slows to rest the same way.

    Returns creep_m (the box's displacement in the palm frame over the hold, from 0.5 s after
    gravity is full), lag_per_speed (s: the largest displacement in the palm while moving
    divided by the largest speed, i.e. metres of lag per m/s), net_m (displacement from before
    the move to the end), peak_speed (m/s), twist_lag_deg (the largest rotation of the box in
    the palm while twisting), twist_net_deg (its rotation from before the twist to the end),
    warnings (count) and held (the box still in the hand at the end).
    """
    spec = mujoco.MjSpec.from_file(str(BARRETT_XML))
    spec.option.gravity = [0.0, 0.0, 0.0]
    # palm z (approach) = world +x, palm y (closing line) = world +y, so palm x = world -z
    rot = np.column_stack([[0, 0, -1], [0, 1, 0], [1, 0, 0]]).astype(float)
    palm = np.eye(4)
    palm[:3, :3], palm[:3, 3] = rot, [0.0, 0.0, 1.0]
    centre = palm[:3, :3] @ np.array([0.0, -0.025, 0.015 + HAND_BOX_HALF[2]]) + palm[:3, 3]
    body = spec.worldbody.add_body(name="box", pos=list(centre))
    body.add_freejoint()
    _add_object_box(body, mass, mu)
    body.geoms[0].size = [HAND_BOX_HALF[2], HAND_BOX_HALF[1], HAND_BOX_HALF[0]]
    model = spec.compile()
    settings.apply(model.opt)
    hand = BarrettHand(model)
    hand.set_mount(palm)
    data = mujoco.MjData(model)
    hand.set_configuration(data, pose=palm, spread=0.0, proximal=np.zeros(3),
                           distal=np.zeros(3))
    dt = model.opt.timestep
    box = model.body("box").id

    def in_palm():
        r = data.xmat[hand.palm_id].reshape(3, 3)
        return r.T @ (data.xpos[box] - data.xpos[hand.palm_id])

    def run(ctrl_rows, gravity=None):
        for k, row in enumerate(ctrl_rows):
            data.ctrl[:] = row
            if gravity is not None:
                model.opt.gravity[2] = -gravity[k]
            mujoco.mj_step(model, data)

    still = np.zeros(model.nu)
    still[hand.wrist_ctrl_ids] = hand.wrist_ctrl(palm)
    still[hand.finger_ctrl_ids] = FINGER_CLOSE
    n = int(round(1.5 / dt))
    run(np.repeat(still[None], n, axis=0))
    n = int(round((RAMP + 0.5) / dt))
    run(np.repeat(still[None], n, axis=0), GRAVITY * smooth_step(np.arange(n) * dt / RAMP))
    model.opt.gravity[2] = -GRAVITY
    before = in_palm().copy()
    run(np.repeat(still[None], int(round(hold / dt)), axis=0))
    creep = float(np.linalg.norm(in_palm() - before))
    def profile(peak_accel: float, peak_speed: float) -> np.ndarray:
        """Accelerations of a move up to ``peak_speed`` and back to rest; none for a protocol
        without that motion (no shake axis, no twist)."""
        if peak_accel <= 0.0 or peak_speed <= 0.0:
            return np.zeros(0)
        edge = min(0.1, peak_speed / peak_accel / 2.0)
        return acceleration_profile(peak_accel, dt, hold=max(peak_speed / peak_accel - edge,
                                                              0.0), edge=edge)

    acc = profile(accel, speed)
    speeds = np.cumsum(acc) * dt
    poses = np.repeat(palm[None], len(acc), axis=0)
    poses[:, 2, 3] += np.cumsum(speeds) * dt
    ctrl = np.repeat(still[None], len(acc), axis=0)
    ctrl[:, hand.wrist_ctrl_ids] = hand.wrist_ctrl_trajectory(poses, dt)
    start, lag = in_palm().copy(), 0.0
    for row in ctrl:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        lag = max(lag, float(np.linalg.norm(in_palm() - start)))
    net = float(np.linalg.norm(in_palm() - start))

    def palm_rotation():
        return data.xmat[hand.palm_id].reshape(3, 3).T @ data.xmat[box].reshape(3, 3)

    def angle(r):
        return float(np.degrees(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))

    end = poses[-1] if len(poses) else palm
    acc = profile(twist_accel, twist_speed)
    turn = np.cumsum(np.cumsum(acc) * dt) * dt
    twist = np.repeat(end[None], len(acc), axis=0)
    twist[:, :3, :3] = end[:3, :3] @ axis_rotation(np.array([0.0, 0.0, 1.0]), turn)
    ctrl = np.repeat(still[None], len(acc), axis=0)
    ctrl[:, hand.wrist_ctrl_ids] = hand.wrist_ctrl_trajectory(twist, dt)
    before, twist_lag = palm_rotation(), 0.0
    for row in ctrl:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        twist_lag = max(twist_lag, angle(before.T @ palm_rotation()))
    warnings = int(sum(w.number for w in data.warning))
    return {"creep_m": creep,
            "lag_per_speed": lag / float(speeds.max()) if len(speeds) else 0.0,
            "twist_lag_deg": twist_lag, "twist_net_deg": angle(before.T @ palm_rotation()),
            "net_m": net,
            "peak_speed": float(speeds.max()) if len(speeds) else 0.0, "warnings": warnings,
            "held": bool(data.xpos[box][2] > 0.9)}
