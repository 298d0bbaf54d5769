"""The Barrett hand (BH8-280) in MuJoCo: load it, name its DOFs, command it, read its contacts.

The model is ``models/barrett/barrett.xml`` (the hand alone, attachable with dm_control.mjcf) and
``models/barrett/scene.xml`` (hand, floor, light); ``models/barrett/README.md`` logs the source
of every number.

Palm frame (the frame a grasp's "hand pose" gives; GraspIt!'s Barrett base frame, in metres):
    origin at the centre of the palm face; +z the approach direction (palm normal, out toward
    the object); +x from F2 toward F1; +y from F3 toward the F1/F2 side. The F1 and F2 spread
    axes pass through (+-0.025, 0, -0.001), F3's proximal joint through (0, -0.05, -0.001).
    The palm body's frame *is* the palm frame; the site ``palm`` marks it.

Degrees of freedom: six wrist joints (slides x, y, z along the wrist mount's axes, then hinges
about x, y', z'' -- intrinsic X-Y'-Z'' angles), the spread (F1 and F2 knuckles, 0..pi, mirrored,
kept equal by an equality), and per finger a proximal (0..2.44 rad) and distal (0..0.84 rad) joint.

Commands (``data.ctrl``; indices in :attr:`BarrettHand.ctrl_ids`):
    wrist_x, wrist_y, wrist_z, wrist_rx, wrist_ry, wrist_rz
        PD servos on the wrist joints (kp, kv on absolute velocity). Use :meth:`wrist_ctrl`
        (one pose) or :meth:`wrist_ctrl_trajectory` (a pose trajectory, adds the kv/kp velocity
        lead that cancels the damping lag).
    spread
        spread angle target, rad, 0..pi.
    f1, f2, f3
        finger closure, rad, 0 (open) .. 2.5 (:data:`FINGER_CLOSE`): the target of
        0.9 proximal + 0.3 distal, which equals the proximal angle while the distal follows at 1/3.
        The servo is torque limited, so a finger stops at contact and squeezes; 2.5 lies past the
        fully-closed 2.448 so the servo stays saturated wherever the finger stops.

Wrist mount: the palm pose at zero wrist joints. Put it at (or near) the grasp's palm pose with
:meth:`BarrettHand.set_mount` -- it edits ``model.body_pos/quat``, no recompiling -- so every trial
motion is a small joint offset far from the X-Y'-Z'' singularity (|wrist_ry| = 90 deg).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from graspsim.assets.barrett import (  # noqa: F401  (re-exported: the hand's public face)
    BARRETT_DIR,
    BARRETT_XML,
    DISTAL_LIMIT,
    FINGER_CLOSE,
    FINGERS,
    PROXIMAL_LIMIT,
    SPREAD_LIMIT,
)
from graspsim.assets.kinematics import (
    FINGERTIP_SITES,
    LINK_GEOMS,
    VIRTUAL_CONTACT_SITES,
    HandKinematics,
)
from graspsim.assets.mounted import (  # noqa: F401  (re-exported: the hand's public face)
    MAX_WRIST_PITCH,
    WRIST_JOINTS,
    LinkGeom,
    MountedHand,
    WristSingularityError,
)
from graspsim.errors import GraspsimError

SCENE_XML: Path = BARRETT_DIR / "scene.xml"

SPREAD_JOINTS = ("f1_spread", "f2_spread")
PROXIMAL_JOINTS = tuple(f"{f}_prox" for f in FINGERS)
DISTAL_JOINTS = tuple(f"{f}_dist" for f in FINGERS)
ACTUATORS = WRIST_JOINTS + ("spread",) + FINGERS

#: Distal/proximal ratio while a finger closes freely (GraspIt!'s d/3 coupling).
COUPLING_RATIO = 1.0 / 3.0
#: Finger closure tendon: closure = 0.9 proximal + 0.3 distal (barrett.xml, README log 8).
CLOSURE_COEF = (0.9, 0.3)
#: Designed fingertip force, N: a finger closing onto a fixed block (README log 8, measured there).
FINGERTIP_FORCE_N = 15.0


def load_model(scene: bool = False) -> mujoco.MjModel:
    """Compile ``barrett.xml`` (``scene=False``) or ``scene.xml`` (with floor and light)."""
    return mujoco.MjModel.from_xml_path(str(SCENE_XML if scene else BARRETT_XML))


@dataclass(frozen=True)
class HandConfiguration:
    """A hand state.

    pose : (4, 4) float, world metres -- the palm frame
    spread : rad; proximal, distal : (3,) float, rad (F1, F2, F3) for the Barrett; another hand
        fills them its way (the parallel-jaw gripper: proximal = each pad's travel from open, m,
        (2,), distal empty; a user hand: both empty, its joints in ``ClosedGrasp.joints``)
    """

    pose: np.ndarray
    spread: float
    proximal: np.ndarray
    distal: np.ndarray


class BarrettHand(MountedHand):
    """Named access to the Barrett hand inside a compiled model.

    model : the compiled model holding the hand (barrett.xml, scene.xml, or a dm_control scene)
    prefix : the hand's name prefix in that model ("" for barrett.xml, "barrett/" once attached
        with dm_control.mjcf)
    """

    def __init__(self, model: mujoco.MjModel, prefix: str = ""):
        self.model = model
        self.prefix = prefix
        try:
            self.palm_id = model.body(prefix + "palm").id
            joint = {n: model.joint(prefix + n) for n in
                     WRIST_JOINTS + SPREAD_JOINTS + PROXIMAL_JOINTS + DISTAL_JOINTS}
            self.ctrl_ids = {n: model.actuator(prefix + n).id for n in ACTUATORS}
            self.site_ids = np.array([model.site(prefix + n).id for n in VIRTUAL_CONTACT_SITES])
            self.tip_ids = np.array([model.site(prefix + n).id for n in FINGERTIP_SITES])
            self.geom_ids = np.array([model.geom(prefix + n).id for n in LINK_GEOMS])
        except KeyError as exc:
            raise GraspsimError(
                f"the model holds no Barrett hand with prefix {prefix!r} ({exc}); pass the "
                "prefix dm_control gave it, e.g. BarrettHand(model, prefix='barrett/')") from exc
        self.link_geom_names = LINK_GEOMS
        self._bind_wrist()
        self._qadr = {n: int(j.qposadr[0]) for n, j in joint.items()}
        self._vadr = {n: int(j.dofadr[0]) for n, j in joint.items()}
        self.finger_ctrl_ids = np.array([self.ctrl_ids[n] for n in FINGERS])
        self.spread_ctrl_id = self.ctrl_ids["spread"]
        self.proximal_qpos_ids = np.array([self._qadr[n] for n in PROXIMAL_JOINTS])
        self.distal_qpos_ids = np.array([self._qadr[n] for n in DISTAL_JOINTS])
        self.spread_qpos_ids = np.array([self._qadr[n] for n in SPREAD_JOINTS])
        #: the actuators a trial commands besides the wrist (:meth:`closing_ctrl`'s columns)
        self.hand_ctrl_ids = np.concatenate([self.finger_ctrl_ids, [self.spread_ctrl_id]])

    @classmethod
    def load(cls, scene: bool = False) -> BarrettHand:
        """The hand of ``barrett.xml`` or ``scene.xml``, compiled; the model is ``.model``."""
        return cls(load_model(scene))

    # -- description -----------------------------------------------------------------------------

    def dofs(self) -> list[dict]:
        """The named DOFs: name, joints, range (rad or m; None when unlimited)."""
        m = self.model

        def rng(name):
            j = m.joint(self.prefix + name)
            return [float(v) for v in j.range] if j.limited[0] else None

        out = [{"name": n, "joints": [n], "range": rng(n)} for n in WRIST_JOINTS]
        out.append({"name": "spread", "joints": list(SPREAD_JOINTS), "range": rng("f1_spread")})
        for f in FINGERS:
            for dof, joint in ((f"{f}_proximal", f"{f}_prox"), (f"{f}_distal", f"{f}_dist")):
                out.append({"name": dof, "joints": [joint], "range": rng(joint)})
        return out

    def actuators(self) -> list[dict]:
        """The actuators in ctrl order: name, index, ctrlrange (None: free), forcerange, kp, kv."""
        m = self.model
        out = []
        for name in ACTUATORS:
            i = self.ctrl_ids[name]
            out.append({
                "name": name,
                "index": int(i),
                "ctrlrange": [float(v) for v in m.actuator_ctrlrange[i]]
                if m.actuator_ctrllimited[i] else None,
                "forcerange": [float(v) for v in m.actuator_forcerange[i]]
                if m.actuator_forcelimited[i] else None,
                "kp": float(m.actuator_gainprm[i, 0]),
                "kv": float(-m.actuator_biasprm[i, 2]) + 0.0,
            })
        return out

    def kinematics(self) -> HandKinematics:
        """Pure-numpy batched forward kinematics with this model's constants."""
        return HandKinematics.from_model(self.model, self.prefix)

    # -- configurations --------------------------------------------------------------------------

    def set_configuration(self, data: mujoco.MjData, pose=None, spread: float | None = None,
                          proximal=None, distal=None, forward: bool = True) -> None:
        """Put the hand in a configuration and set the ctrl that holds it (velocities zeroed).

        pose : (4, 4) world metres, the palm frame; None keeps the wrist joints
        spread : rad; proximal, distal : (3,) rad; None keeps the current values
        forward : run mj_forward so positions, sites and contacts are current
        """
        m = self.model
        if pose is not None:
            q = self.wrist_qpos(pose)
            data.qpos[self.wrist_qpos_ids] = q
            data.ctrl[self.wrist_ctrl_ids] = q
        if spread is not None:
            data.qpos[self.spread_qpos_ids] = spread
            data.ctrl[self.spread_ctrl_id] = spread
        if proximal is not None:
            data.qpos[self.proximal_qpos_ids] = proximal
        if distal is not None:
            data.qpos[self.distal_qpos_ids] = distal
        closure = (CLOSURE_COEF[0] * data.qpos[self.proximal_qpos_ids]
                   + CLOSURE_COEF[1] * data.qpos[self.distal_qpos_ids])
        data.ctrl[self.finger_ctrl_ids] = closure
        data.qvel[self.wrist_dof_ids] = 0.0
        for n in SPREAD_JOINTS + PROXIMAL_JOINTS + DISTAL_JOINTS:
            data.qvel[self._vadr[n]] = 0.0
        if forward:
            mujoco.mj_forward(m, data)

    def configuration(self, data: mujoco.MjData) -> HandConfiguration:
        """The current configuration (needs positions from mj_kinematics or a step)."""
        return HandConfiguration(self.palm_pose(data),
                                 float(np.mean(data.qpos[self.spread_qpos_ids])),
                                 data.qpos[self.proximal_qpos_ids].copy(),
                                 data.qpos[self.distal_qpos_ids].copy())

    # -- what a trial commands -------------------------------------------------------------------

    def start(self, data: mujoco.MjData, pose, grasp) -> None:
        """A trial's start: the palm at ``pose`` (4, 4 world), the grasp's spread, each finger at
        its pre-curl (proximal = preshape, distal = preshape / 3), at rest, mj_forward run."""
        pre = np.asarray(grasp.preshape, dtype=float)
        self.set_configuration(data, pose=pose, spread=grasp.spread, proximal=pre,
                               distal=pre / 3.0)

    def closing_ctrl(self, grasp, line) -> np.ndarray:
        """(T, len(hand_ctrl_ids)) commands over a trial's timeline: every finger at its pre-curl
        until closing starts (``line.start("close")``), then :data:`FINGER_CLOSE` (autoGrasp);
        the spread held. ``line`` is the trial's :class:`graspsim.sim.trajectory.Timeline`."""
        out = np.empty((line.steps, len(self.hand_ctrl_ids)))
        out[:, :len(FINGERS)] = np.asarray(grasp.preshape, dtype=float)
        out[line.start("close"):, :len(FINGERS)] = FINGER_CLOSE
        out[:, len(FINGERS)] = grasp.spread
        return out


def hand_info() -> dict:
    """What ``graspsim hand info`` prints: DOFs, actuators, virtual contacts, fingertip force."""
    hand = BarrettHand.load()
    m = hand.model
    return {
        "model": str(BARRETT_XML),
        "dofs": hand.dofs(),
        "actuators": hand.actuators(),
        "virtual_contacts": len(VIRTUAL_CONTACT_SITES),
        "fingertip_force": FINGERTIP_FORCE_N,
        "coupling_ratio": COUPLING_RATIO,
        "finger_close_ctrl": FINGER_CLOSE,
        "mass": float(sum(m.body_mass[1:])),
        "timestep": float(m.opt.timestep),
        "palm_frame": "origin palm-face centre; +z approach (palm normal); +x F2->F1; +y F3->F1/F2",
    }
