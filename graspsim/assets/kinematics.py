"""Pure-numpy forward kinematics of the Barrett hand, batched, for scoring thousands of poses.

The chain's constants (body offsets, joint axes, site and geom placements) are read once from a
compiled MuJoCo model, so this module and ``models/barrett/barrett.xml`` can never disagree; the
tests check it against ``mujoco.mj_kinematics`` to 1e-9 m. Nothing here calls MuJoCo per pose.

A hand configuration is ``(pose, spread, proximal, distal)``:

- ``pose`` : (n, 4, 4) or (4, 4) float, metres -- the palm frame in the world (see
  :mod:`graspsim.assets.hand` for the palm frame convention);
- ``spread`` : (n,) or scalar float, rad, 0..pi -- F1 and F2 knuckle angle;
- ``proximal`` : (n, 3) or (3,) float, rad, 0..2.44 -- F1, F2, F3 proximal joints;
- ``distal`` : (n, 3) or (3,) float, rad, 0..0.84 -- F1, F2, F3 distal joints.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from graspsim.assets.barrett import BARRETT_XML, FINGERS
from graspsim.rotations import axis_rotation, mj_quat_to_mat

#: Hand bodies in chain order; each after the palm has one hinge joint.
BODIES = (
    "palm",
    "f1_knuckle", "f1_proximal", "f1_distal",
    "f2_knuckle", "f2_proximal", "f2_distal",
    "f3_proximal", "f3_distal",
)
#: The joint of each body after the palm, in ``BODIES`` order.
BODY_JOINTS = (
    None,
    "f1_spread", "f1_prox", "f1_dist",
    "f2_spread", "f2_prox", "f2_dist",
    "f3_prox", "f3_dist",
)
#: GraspIt!'s 19 Barrett virtual contacts, in graspsim's order: per finger two proximal-pad
#: contacts, two distal-pad contacts and the fingertip contact, then the four palm contacts.
VIRTUAL_CONTACT_SITES = tuple(
    [f"vc_{f}_{part}" for f in FINGERS
     for part in ("prox_0", "prox_1", "dist_0", "dist_1", "tip")]
    + [f"vc_palm_{i}" for i in range(4)]
)
#: Fingertip sites: the end of each distal link on its axis (GraspIt!'s distal DH frame origin).
FINGERTIP_SITES = tuple(f"{f}_tip" for f in FINGERS)
#: Collision geoms of the hand's links (primitives, MuJoCo group 3).
LINK_GEOMS = (
    "palm_plate", "palm_body", "f3_knuckle",
    "f1_knuckle", "f1_proximal", "f1_distal",
    "f2_knuckle", "f2_proximal", "f2_distal",
    "f3_proximal", "f3_distal",
)


@dataclass(frozen=True)
class VirtualContacts:
    """GraspIt!'s virtual contacts of the hand, in the world frame.

    positions : (..., 19, 3) float, metres
    normals : (..., 19, 3) float, unit, pointing out of the link toward where an object would be
    mu : (19,) float, GraspIt!'s friction coefficient (0.2 pads and palm, 1.0 fingertips)
    names : the 19 site names, in order
    """

    positions: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    names: tuple[str, ...] = VIRTUAL_CONTACT_SITES


class HandKinematics:
    """Batched forward kinematics of the Barrett hand with the model's own constants.

    Build it with :meth:`from_model` (any compiled model holding the hand, e.g. a dm_control
    scene with names prefixed ``"barrett/"``) or :meth:`default` (``models/barrett/barrett.xml``).
    """

    def __init__(self, offsets, axes, parents, site_body, site_pos, site_normal, site_mu,
                 tip_body, tip_pos, geom_body, geom_pos, geom_mat, geom_type, geom_size):
        self.offsets = offsets          # (9, 4, 4) body frame in parent frame at q = 0
        self.axes = axes                # (9, 3) joint axis in body frame (palm: unused)
        self.parents = parents          # (9,) index into BODIES, -1 for the palm
        self.site_body = site_body      # (19,)
        self.site_pos = site_pos        # (19, 3) in body frame
        self.site_normal = site_normal  # (19, 3) in body frame
        self.mu = site_mu               # (19,)
        self.tip_body = tip_body        # (3,)
        self.tip_pos = tip_pos          # (3, 3)
        self.geom_body = geom_body      # (11,)
        self.geom_pos = geom_pos        # (11, 3)
        self.geom_mat = geom_mat        # (11, 3, 3)
        self.geom_type = geom_type      # (11,) mjtGeom
        self.geom_size = geom_size      # (11, 3) MuJoCo size parameters, metres

    @classmethod
    def from_model(cls, model: mujoco.MjModel, prefix: str = "") -> HandKinematics:
        """Read the chain from ``model``; ``prefix`` is the hand's name prefix (e.g. "barrett/")."""
        index = {name: i for i, name in enumerate(BODIES)}
        offsets = np.zeros((len(BODIES), 4, 4))
        axes = np.zeros((len(BODIES), 3))
        parents = np.full(len(BODIES), -1)
        for i, (name, joint) in enumerate(zip(BODIES, BODY_JOINTS, strict=True)):
            body = model.body(prefix + name)
            offsets[i] = np.eye(4)
            offsets[i, :3, :3] = mj_quat_to_mat(body.quat)
            offsets[i, :3, 3] = body.pos
            if joint is None:
                continue
            jnt = model.joint(prefix + joint)
            if int(jnt.bodyid[0]) != body.id or np.any(np.abs(jnt.pos) > 1e-12):
                raise ValueError(f"joint {joint} must sit at the origin of body {name}")
            axes[i] = jnt.axis
            parent_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY,
                                            int(body.parentid[0]))
            parents[i] = index[parent_name[len(prefix):]]

        def placed(names, kind):
            bodies, pos, mats = [], [], []
            for name in names:
                element = getattr(model, kind)(prefix + name)
                bname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(element.bodyid[0]))
                bodies.append(index[bname[len(prefix):]])
                pos.append(np.array(element.pos))
                mats.append(mj_quat_to_mat(element.quat))
            return np.array(bodies), np.array(pos), np.array(mats)

        site_body, site_pos, site_mat = placed(VIRTUAL_CONTACT_SITES, "site")
        site_mu = np.array([model.site(prefix + n).user[0] for n in VIRTUAL_CONTACT_SITES])
        tip_body, tip_pos, _ = placed(FINGERTIP_SITES, "site")
        geom_body, geom_pos, geom_mat = placed(LINK_GEOMS, "geom")
        geom_type = np.array([int(model.geom(prefix + n).type[0]) for n in LINK_GEOMS])
        geom_size = np.array([model.geom(prefix + n).size for n in LINK_GEOMS])
        return cls(offsets, axes, parents, site_body, site_pos, site_mat[:, :, 2], site_mu,
                   tip_body, tip_pos, geom_body, geom_pos, geom_mat, geom_type, geom_size)

    @classmethod
    def default(cls) -> HandKinematics:
        """Kinematics of ``models/barrett/barrett.xml`` (cached)."""
        return _default_kinematics()

    # -- forward kinematics ------------------------------------------------------------------

    def link_frames(self, pose, spread, proximal, distal) -> np.ndarray:
        """World frames of the hand's bodies: (n, 9, 4, 4) float, metres, in ``BODIES`` order.

        Arguments as in the module docstring; a single configuration gives n = 1.
        """
        pose = np.asarray(pose, dtype=float).reshape(-1, 4, 4)
        n = pose.shape[0]
        spread = np.broadcast_to(np.asarray(spread, dtype=float).reshape(-1), (n,))
        proximal = np.broadcast_to(np.asarray(proximal, dtype=float).reshape(-1, 3), (n, 3))
        distal = np.broadcast_to(np.asarray(distal, dtype=float).reshape(-1, 3), (n, 3))
        angles = np.stack([
            np.zeros(n),
            spread, proximal[:, 0], distal[:, 0],
            spread, proximal[:, 1], distal[:, 1],
            proximal[:, 2], distal[:, 2],
        ], axis=1)
        frames = np.empty((n, len(BODIES), 4, 4))
        frames[:, 0] = pose
        for i in range(1, len(BODIES)):
            local = np.broadcast_to(self.offsets[i], (n, 4, 4)).copy()
            local[:, :3, :3] = self.offsets[i, :3, :3] @ axis_rotation(self.axes[i], angles[:, i])
            frames[:, i] = frames[:, self.parents[i]] @ local
        return frames

    def virtual_contacts(self, pose, spread, proximal, distal) -> VirtualContacts:
        """GraspIt!'s 19 virtual contacts: positions and normals (n, 19, 3), mu (19,)."""
        frames = self.link_frames(pose, spread, proximal, distal)[:, self.site_body]
        rot, trans = frames[..., :3, :3], frames[..., :3, 3]
        positions = np.einsum("nkij,kj->nki", rot, self.site_pos) + trans
        normals = np.einsum("nkij,kj->nki", rot, self.site_normal)
        return VirtualContacts(positions, normals, self.mu.copy())

    def fingertips(self, pose, spread, proximal, distal) -> np.ndarray:
        """Fingertip positions of F1, F2, F3: (n, 3, 3) float, metres."""
        frames = self.link_frames(pose, spread, proximal, distal)[:, self.tip_body]
        return np.einsum("nkij,kj->nki", frames[..., :3, :3], self.tip_pos) + frames[..., :3, 3]

    def link_geom_frames(self, pose, spread, proximal, distal) -> np.ndarray:
        """World frames of the collision geoms ``LINK_GEOMS``: (n, 11, 4, 4) float, metres.

        Their shapes are ``geom_type`` (mjtGeom) and ``geom_size`` (MuJoCo half-sizes, metres).
        """
        frames = self.link_frames(pose, spread, proximal, distal)[:, self.geom_body]
        local = np.zeros((len(LINK_GEOMS), 4, 4))
        local[:, :3, :3] = self.geom_mat
        local[:, :3, 3] = self.geom_pos
        local[:, 3, 3] = 1.0
        return frames @ local


@lru_cache(maxsize=1)
def _default_kinematics() -> HandKinematics:
    return HandKinematics.from_model(mujoco.MjModel.from_xml_path(str(BARRETT_XML)))
