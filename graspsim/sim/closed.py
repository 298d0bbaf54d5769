"""The closed grasp: the state after the fingers have closed on the object and settled.

It is the one value that flows from the simulator into scoring: the hand's configuration, the
object's pose, and the real contacts between them.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from graspsim.sim.contacts import hand_contacts
from graspsim.sim.grasp import Grasp


@dataclasses.dataclass(frozen=True)
class ClosedGrasp:
    """Hand and object after closing (world frame = table frame, metres, radians).

    palm_pose, object_pose : (4, 4); spread : rad; proximal, distal : (3,) rad (F1, F2, F3);
    fingertips : (3, 3) world positions of the F1, F2, F3 tips;
    contact_points : (k, 3) world; contact_normals : (k, 3) unit, from the hand into the object
    (the direction the hand pushes); contact_forces : (k,) normal force, N; contact_links :
    (k,) the hand body of each contact ("palm", "f1_distal", ...); table_links : hand bodies
    touching the table or the riser; joints : a user hand's joint positions (its scoring poses
    the hand with them; None for the built-in hands, whose joints are the fields above).
    """

    grasp: Grasp
    palm_pose: np.ndarray
    object_pose: np.ndarray
    spread: float
    proximal: np.ndarray
    distal: np.ndarray
    fingertips: np.ndarray
    contact_points: np.ndarray
    contact_normals: np.ndarray
    contact_forces: np.ndarray
    contact_links: tuple[str, ...]
    table_links: tuple[str, ...] = ()
    joints: np.ndarray | None = None

    @property
    def object(self) -> str:
        """The grasped object's name."""
        return self.grasp.object

    def to_object_frame(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) world points -> the object's frame."""
        inv = np.linalg.inv(self.object_pose)
        return np.asarray(points) @ inv[:3, :3].T + inv[:3, 3]

    def to_dict(self) -> dict:
        """Plain values, JSON-ready (one dict per contact)."""
        return {
            "grasp": self.grasp.to_dict(),
            "palm_pose": self.palm_pose.tolist(),
            "object_pose": self.object_pose.tolist(),
            "spread": self.spread,
            "proximal": self.proximal.tolist(),
            "distal": self.distal.tolist(),
            "fingertips": self.fingertips.tolist(),
            "table_links": list(self.table_links),
            "contacts": [
                {"link": link, "point": p.tolist(), "normal": n.tolist(), "force": float(f)}
                for link, p, n, f in zip(self.contact_links, self.contact_points,
                                         self.contact_normals, self.contact_forces, strict=True)
            ],
            **({"joints": self.joints.tolist()} if self.joints is not None else {}),
        }

    @classmethod
    def from_dict(cls, data: dict) -> ClosedGrasp:
        """The closed grasp :meth:`to_dict` wrote (floats round-trip exactly through JSON), so
        a closed state can be stored and scored again without simulating it."""
        arr = np.asarray
        contacts = data.get("contacts", [])
        return cls(
            grasp=Grasp.from_dict(data["grasp"]), palm_pose=arr(data["palm_pose"], dtype=float),
            object_pose=arr(data["object_pose"], dtype=float), spread=float(data["spread"]),
            proximal=arr(data["proximal"], dtype=float), distal=arr(data["distal"], dtype=float),
            fingertips=arr(data["fingertips"], dtype=float),
            contact_points=arr([c["point"] for c in contacts], dtype=float).reshape(-1, 3),
            contact_normals=arr([c["normal"] for c in contacts], dtype=float).reshape(-1, 3),
            contact_forces=arr([c["force"] for c in contacts], dtype=float),
            contact_links=tuple(c["link"] for c in contacts),
            table_links=tuple(data.get("table_links", ())),
            joints=None if data.get("joints") is None else arr(data["joints"], dtype=float),
        )


def read_closed_grasp(scene, hand, model: mujoco.MjModel, data: mujoco.MjData,
                      grasp: Grasp) -> ClosedGrasp:
    """Read the closed grasp from ``data`` (after mj_forward) of a shake scene's model copy."""
    obj_geoms = set(int(g) for g in scene.object_geoms)
    points, normals, forces, links, table = [], [], [], [], set()
    wrench = np.zeros(6)
    prefix = hand.prefix
    contact = data.contact
    for i, hg, other, sign in hand_contacts(data, set(int(g) for g in hand.geom_ids)):
        if other in scene.support_geoms:
            table.add(model.body(int(model.geom_bodyid[hg])).name[len(prefix):])
            continue
        if other not in obj_geoms:
            continue
        mujoco.mj_contactForce(model, data, i, wrench)
        points.append(contact.pos[i].copy())
        normals.append(sign * contact.frame[i, :3].copy())
        forces.append(float(wrench[0]))
        body = model.body(int(model.geom_bodyid[hg])).name
        links.append(body[len(prefix):])
    config = hand.configuration(data)
    obj_pose = np.eye(4)
    obj_pose[:3, :3] = data.xmat[scene.object_body].reshape(3, 3)
    obj_pose[:3, 3] = data.xpos[scene.object_body]
    return ClosedGrasp(
        grasp=grasp, palm_pose=config.pose, object_pose=obj_pose, spread=config.spread,
        proximal=config.proximal, distal=config.distal, fingertips=hand.fingertips(data),
        contact_points=np.asarray(points).reshape(-1, 3),
        contact_normals=np.asarray(normals).reshape(-1, 3),
        contact_forces=np.asarray(forces), contact_links=tuple(links),
        table_links=tuple(sorted(table)),
        joints=hand.joints(data) if hasattr(hand, "joints") else None,
    )
