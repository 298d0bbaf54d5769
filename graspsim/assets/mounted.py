"""What every hand graspsim drives shares: a palm body on six actuated wrist joints.

Each hand MJCF (``models/barrett``, ``models/parallel_jaw``) hangs its palm body, the palm frame,
on the same wrist: slides ``wrist_x, wrist_y, wrist_z`` along the wrist mount's axes, then
hinges ``wrist_rx, wrist_ry, wrist_rz`` (intrinsic X-Y'-Z'' angles), each with a position servo
of the same name. The wrist mount is the palm pose at zero wrist joints; :meth:`set_mount` puts
it at (or near) a grasp's palm pose by editing ``model.body_pos/quat`` (no recompiling), so every
trial motion is a small joint offset far from the X-Y'-Z'' singularity (|wrist_ry| = 90 deg).

:class:`MountedHand` holds the wrist and the generic reads (fingertip sites, virtual contacts,
link geoms); :class:`graspsim.assets.hand.BarrettHand` and
:class:`graspsim.assets.parallel_jaw.ParallelJawHand` add their fingers.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from graspsim.assets.kinematics import VirtualContacts
from graspsim.errors import GraspsimError
from graspsim.rotations import mat_to_euler_xyz, mj_mat_to_quat, pose_matrix

WRIST_JOINTS = ("wrist_x", "wrist_y", "wrist_z", "wrist_rx", "wrist_ry", "wrist_rz")
#: Wrist pitch |wrist_ry| beyond which the X-Y'-Z'' angles are too near their singularity.
MAX_WRIST_PITCH = np.deg2rad(80.0)


class WristSingularityError(GraspsimError, ValueError):
    """A wrist pose whose X-Y'-Z'' angles relative to the mount are near the 90-degree pitch."""


@dataclass(frozen=True)
class LinkGeom:
    """A collision geom of a hand link, in the world: name, body, mjtGeom type, MuJoCo size
    (half-sizes, metres), pos (3,) metres and mat (3, 3)."""

    name: str
    body: str
    type: int
    size: np.ndarray
    pos: np.ndarray
    mat: np.ndarray


#: The last row of a homogeneous transform.
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


class MountedHand:
    """A hand's palm on the six-joint wrist, inside a compiled model (see the module docstring).

    model : the compiled model holding the hand; prefix : the hand's name prefix there ("" for
    the hand's own MJCF, "<name>/" once attached with dm_control.mjcf). Subclasses set
    ``tip_ids``, ``site_ids`` (virtual contacts), ``geom_ids`` and ``link_geom_names`` (the
    collision geoms of the links) and call :meth:`_bind_wrist` once the model is checked.
    """

    model: mujoco.MjModel
    prefix: str
    palm_id: int
    tip_ids: np.ndarray
    site_ids: np.ndarray
    geom_ids: np.ndarray
    link_geom_names: tuple[str, ...]

    def _bind_wrist(self) -> None:
        m, prefix = self.model, self.prefix
        self.palm_id = m.body(prefix + "palm").id
        self.wrist_qpos_ids = np.array([int(m.joint(prefix + n).qposadr[0])
                                        for n in WRIST_JOINTS])
        self.wrist_dof_ids = np.array([int(m.joint(prefix + n).dofadr[0]) for n in WRIST_JOINTS])
        self.wrist_ctrl_ids = np.array([m.actuator(prefix + n).id for n in WRIST_JOINTS])
        gain = m.actuator_gainprm[self.wrist_ctrl_ids, 0]
        damping = -m.actuator_biasprm[self.wrist_ctrl_ids, 2]
        #: kv/kp of each wrist servo, s: a ctrl that leads its target by lead * velocity tracks it
        #: without the lag that damping on absolute velocity would cause.
        self.wrist_lead = damping / gain

    # -- wrist mount and wrist commands ----------------------------------------------------------

    def _parent_pose(self) -> np.ndarray:
        """World pose of the palm's parent body, composed from static offsets (no data needed).

        Computed once per bound hand (the sampler moves the mount some hundred times a
        candidate): only the palm body is ever moved (:meth:`set_mount`), its ancestors stay
        where the scene put them."""
        cached = getattr(self, "_parent", None)
        if cached is None:
            cached = self._parent = self._compose_parent_pose()
            cached.flags.writeable = False
            # a pure translation (identity rotation, last row 0 0 0 1) lets set_mount skip LAPACK
            self._parent_translation = cached[:3, 3].copy() \
                if np.array_equal(cached[:3, :3], np.eye(3)) \
                and np.array_equal(cached[3], _LAST_ROW) else None
        return cached

    def _compose_parent_pose(self) -> np.ndarray:
        m = self.model
        chain = []
        body = int(m.body_parentid[self.palm_id])
        while body != 0:
            if m.body_jntnum[body]:
                raise GraspsimError("the hand's palm must hang from bodies without joints")
            chain.append(pose_matrix(m.body_pos[body], m.body_quat[body]))
            body = int(m.body_parentid[body])
        pose = np.eye(4)
        for local in reversed(chain):
            pose = pose @ local
        return pose

    def mount(self) -> np.ndarray:
        """The wrist mount, 4x4 world metres: the palm pose when every wrist joint is zero."""
        m = self.model
        offset = pose_matrix(m.body_pos[self.palm_id], m.body_quat[self.palm_id])
        return self._parent_pose() @ offset

    def set_mount(self, pose) -> None:
        """Move the wrist mount to ``pose`` (4, 4) world metres by editing model.body_pos/quat."""
        parent = self._parent_pose()
        pose = np.asarray(pose, dtype=float)
        if self._parent_translation is not None and np.array_equal(pose[3], _LAST_ROW):
            # what LAPACK's solve gives for [[I, t], [0, 1]], bit for bit, without its overhead
            local = pose.copy()
            local[:3, 3] -= self._parent_translation
        else:
            local = np.linalg.solve(parent, pose)
        self.model.body_pos[self.palm_id] = local[:3, 3]
        self.model.body_quat[self.palm_id] = mj_mat_to_quat(local[:3, :3])

    def wrist_qpos(self, pose) -> np.ndarray:
        """Wrist joint values that put the palm frame at ``pose``: (..., 4, 4) -> (..., 6).

        Raises WristSingularityError when the pose is more than 80 deg of pitch from the mount.
        """
        pose = np.asarray(pose, dtype=float)
        rel = np.linalg.solve(self.mount(), pose.reshape(-1, 4, 4)).reshape(pose.shape)
        angles = mat_to_euler_xyz(rel[..., :3, :3])
        if np.any(np.abs(angles[..., 1]) > MAX_WRIST_PITCH):
            raise WristSingularityError(
                "the wrist pose is more than 80 deg of pitch (wrist_ry) from the wrist mount, near "
                "the X-Y'-Z'' singularity; put the mount at the grasp pose first with "
                "set_mount(pose)")
        return np.concatenate([rel[..., :3, 3], angles], axis=-1)

    def wrist_ctrl(self, pose) -> np.ndarray:
        """Wrist ctrl (6,) that holds the palm at ``pose`` (4, 4) world metres."""
        return self.wrist_qpos(pose)

    def wrist_ctrl_trajectory(self, poses, dt: float) -> np.ndarray:
        """Wrist ctrl (T, 6) that makes the palm follow ``poses`` (T, 4, 4), one per step of dt s.

        ctrl = q + (kv/kp) dq/dt: the velocity lead cancels the lag of damping on absolute
        velocity. Angles are unwrapped so the trajectory stays continuous. Start and end the
        trajectory at rest (zero velocity) to avoid a step in the lead term.
        """
        q = self.wrist_qpos(poses)
        q[:, 3:] = np.unwrap(q[:, 3:], axis=0)
        qdot = np.gradient(q, dt, axis=0) if len(q) > 1 else np.zeros_like(q)
        return q + self.wrist_lead * qdot

    def palm_pose(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 4) the palm frame in the world (needs positions from mj_kinematics or a step)."""
        pose = np.eye(4)
        pose[:3, :3] = data.xmat[self.palm_id].reshape(3, 3)
        pose[:3, 3] = data.xpos[self.palm_id]
        return pose

    # -- points and contacts ---------------------------------------------------------------------

    def fingertips(self, data: mujoco.MjData) -> np.ndarray:
        """Fingertip positions, one row per finger: (fingers, 3) world metres."""
        return data.site_xpos[self.tip_ids].copy()

    def virtual_contacts(self, data: mujoco.MjData) -> VirtualContacts:
        """The hand's virtual contacts (GraspIt!'s) in the world: positions (n, 3) metres,
        outward unit normals (n, 3) and mu (n,)."""
        normals = data.site_xmat[self.site_ids].reshape(-1, 3, 3)[:, :, 2]
        mu = self.model.site_user[self.site_ids, 0].copy()
        return VirtualContacts(data.site_xpos[self.site_ids].copy(), normals.copy(), mu)

    def link_geoms(self, data: mujoco.MjData) -> list[LinkGeom]:
        """The hand's collision geoms in the world frame (primitives; see :class:`LinkGeom`)."""
        m = self.model
        out = []
        for name, g in zip(self.link_geom_names, self.geom_ids, strict=True):
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
            out.append(LinkGeom(name, body[len(self.prefix):], int(m.geom_type[g]),
                                m.geom_size[g].copy(), data.geom_xpos[g].copy(),
                                data.geom_xmat[g].reshape(3, 3).copy()))
        return out
