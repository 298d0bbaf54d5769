"""Grasps of a parallel-jaw gripper sampled around an object, as a person sets a gripper on it.

The same protocol as the Barrett's sampler (:mod:`graspsim.sim.sampling`), with a gripper's
choices. A candidate (:meth:`JawSampler.propose`):

1. an approach direction from the band of elevations ``min_elevation`` .. ``max_elevation``
   (0 horizontal, 90 straight down), area-uniform, so the gripper never comes from below the
   support;
2. an aim point: the centre of mass plus an offset along the long axis e1 (``axis_offset`` of
   its length either way) and a little jitter across it (``aim_jitter`` of the cross-section);
3. the closing axis (palm y), across the approach: with probability ``aligned_roll`` along the
   object's principal axis (projected across the approach) on which the object is narrowest
   while at least ``min_width`` wide and within the stroke (a person closes a gripper across
   the thin side), jittered by ``roll_jitter`` degrees; otherwise any roll;
4. approach to contact: the open gripper moves along the approach line until any part touches
   the object or the table, found by bisection to 0.5 mm, and stops ``standoff`` short of it.

A candidate is dropped at once when the pads, closed kinematically (both together, 2 mm of
travel a step), do not both first touch the object. The others are closed dynamically, as a
shake trial closes the gripper, and kept when both pads then touch the object, the housing does
not touch the support (a pad may rest on it) and, with ``require_antipodal``, two contacts on
different links face each other within the friction cone. The Barrett's spread and pre-shape
keys do not apply (a gripper grasp starts fully open).
"""

from __future__ import annotations

import mujoco
import numpy as np

from graspsim.sim import plausible
from graspsim.sim.closed import ClosedGrasp
from graspsim.sim.contacts import penetrating_contacts
from graspsim.sim.sampling import (
    SampledGrasp,
    SamplerConfig,
    _frame,
    approach_and_aim,
    approach_distance,
    palm_pose,
    sample_grasp,
    standoff_pose,
)

#: Pad travel per step of the kinematic closing, m.
CLOSING_STEP = 0.002


class JawSampler:
    """Samples grasps of one object with the parallel-jaw gripper's shake runner."""

    def __init__(self, runner, config: SamplerConfig | None = None):
        from graspsim.assets.parallel_jaw import TRAVEL_LIMIT

        self.runner = runner
        self.config = config or SamplerConfig()
        self.scene = runner.scene
        self.model = self.scene.model_copy()
        self.hand = self.scene.bind_hand(self.model)
        self.data = mujoco.MjData(self.model)
        self.hand_geoms = set(int(g) for g in self.hand.geom_ids)
        self.object_geoms = set(int(g) for g in self.scene.object_geoms)
        self.fingers = tuple(self.scene.hand_spec.fingers)
        self.pad_of_geom = {int(self.model.geom(self.hand.prefix + pad).id): i
                            for i, pad in enumerate(self.scene.hand_spec.pad_geoms)}
        self.stroke = 2 * TRAVEL_LIMIT[1]
        self.travel_max = TRAVEL_LIMIT[1]
        obj = self.scene.object
        rest = self.scene.object_pose
        self.com = rest[:3, :3] @ obj.com + rest[:3, 3]
        self.axes = obj.principal_axes @ rest[:3, :3].T  # rows, world frame
        self.extents = obj.principal_extents
        self.vertices = obj.mesh.vertices @ rest[:3, :3].T + rest[:3, 3]

    # -- one candidate ------------------------------------------------------------------------

    def closing_axis(self, rng: np.random.Generator, approach: np.ndarray) -> np.ndarray:
        """The closing axis (unit, across ``approach``) of step 3 of the module docstring."""
        cfg = self.config
        best, width = None, np.inf
        if rng.uniform() < cfg.aligned_roll:
            for axis in self.axes:
                across = axis - np.dot(axis, approach) * approach
                if np.linalg.norm(across) < 0.3:
                    continue
                across /= np.linalg.norm(across)
                span = np.ptp(self.vertices @ across)
                if cfg.min_width <= span <= self.stroke and span < width:
                    best, width = across, span
        if best is None:
            best, angle = _frame(approach, np.array([1.0, 0.0, 0.0]))[:, 0], \
                rng.uniform(0.0, 2.0 * np.pi)
        else:
            angle = np.deg2rad(rng.normal(0.0, cfg.roll_jitter))
        c, s = np.cos(angle), np.sin(angle)
        return c * best + s * np.cross(approach, best)

    def propose(self, rng: np.random.Generator) -> np.ndarray | None:
        """One candidate's palm pose (4, 4 world), approached to contact; None when the draw
        gives no candidate (the approach line touches nothing, or touches from afar)."""
        cfg = self.config
        approach, aim = approach_and_aim(rng, cfg, self.com, self.axes, self.extents)
        y = self.closing_axis(rng, approach)
        rot = np.column_stack([np.cross(y, approach), y, approach])
        return standoff_pose(rot, aim, approach, self._approach_to_contact(rot, aim, approach),
                             cfg.standoff)

    def _place(self, pose: np.ndarray, travel: float) -> None:
        """The gripper (kinematically) at palm ``pose``, both pads ``travel`` m from open."""
        self.hand.set_mount(pose)
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[self.hand.slide_qpos_ids] = self.travel_max - travel
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)

    def _hand_contacts(self):
        return penetrating_contacts(self.data, self.hand_geoms)

    def _touches(self, rot: np.ndarray, position: np.ndarray) -> bool:
        """Does the open gripper at this palm pose touch the object or the table?"""
        self._place(palm_pose(rot, position), 0.0)
        return any(True for _ in self._hand_contacts())

    def _approach_to_contact(self, rot, aim, approach, tol: float = 5e-4):
        far = float(np.linalg.norm(self.extents)) + 0.35
        return approach_distance(lambda point: self._touches(rot, point), aim, approach, far,
                                 tol)

    def pads_reaching(self, pose: np.ndarray) -> tuple[str, ...]:
        """The pads whose first contact, closing kinematically from open, is the object."""
        first: dict[int, bool] = {}
        travel = 0.0
        while len(first) < 2 and travel < self.travel_max:
            travel = min(travel + CLOSING_STEP, self.travel_max)
            self._place(pose, travel)
            for hand_geom, other in self._hand_contacts():
                pad = self.pad_of_geom.get(hand_geom)
                if pad is not None and pad not in first:
                    first[pad] = other in self.object_geoms
        return tuple(self.fingers[p] for p, on_object in sorted(first.items()) if on_object)

    # -- accepted grasps ------------------------------------------------------------------------

    def accept(self, closed: ClosedGrasp | None) -> tuple[str, ...] | None:
        """The pads touching the object if the closed grasp is acceptable, else None."""
        if closed is None or any(link not in self.fingers for link in closed.table_links):
            return None
        pads = tuple(f for f in self.fingers if f in closed.contact_links)
        if len(pads) < max(2, min(self.config.min_fingers, len(self.fingers))):
            return None
        if self.config.require_antipodal and not plausible.antipodal(
                closed.contact_points, closed.contact_normals, closed.contact_links,
                self.scene.object.friction):
            return None
        return pads

    def candidate(self, rng: np.random.Generator) -> tuple[np.ndarray, dict] | None:
        """A proposal whose pads, closed kinematically, both first touch the object: (palm
        pose (4, 4) world, its Grasp spread and pre-shape: fully open); else None."""
        pose = self.propose(rng)
        if pose is None or len(self.pads_reaching(pose)) < 2:
            return None
        return pose, {"spread": 0.0, "preshape": (0.0,) * len(self.fingers)}

    def sample(self, rng: np.random.Generator, name: str = "") -> SampledGrasp:
        """Propose candidates until one is accepted (at most ``max_attempts``)."""
        return sample_grasp(self, rng, name)


class UserHandSampler(JawSampler):
    """The same sampler for a user hand (``graspsim hand add``): approaches with the hand at its
    MJCF's rest (open), closing axis across the object's narrowest axis up to ``max_width``; no
    kinematic pre-check (graspsim has no model of how its fingers close), so every candidate
    that is approached is closed dynamically. Kept when at least two fingers touch the object,
    only fingers touch the support, and (``require_antipodal``) two contacts face each other."""

    def __init__(self, runner, config: SamplerConfig | None = None):
        super().__init__(runner, config)
        self.stroke = self.config.max_width

    def _place(self, pose: np.ndarray, travel: float) -> None:
        self.hand.set_mount(pose)
        self.data.qpos[:] = self.model.qpos0
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)

    def pads_reaching(self, pose: np.ndarray) -> tuple[str, ...]:
        """Every finger: there is no kinematic pre-check of a user hand."""
        return self.fingers
