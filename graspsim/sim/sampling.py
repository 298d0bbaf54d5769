"""Grasps sampled around an object resting on its support, by one of two strategies.

``strategy = "plausible"`` (the default): grasps as a person picks them with the Barrett hand,
aligned with the object's principal axes, across a width the hand spans, near the centre of
mass, thumb opposite the fingers (:mod:`graspsim.sim.plausible` documents every rule).

``strategy = "broad"``: the earlier sampler, kept for coverage studies; a candidate
(:meth:`GraspSampler.propose`):

1. an approach direction from the part of the view sphere a hand reaches without passing through
   the table: elevations from ``min_elevation`` (0: horizontal) to ``max_elevation`` (90:
   straight down), uniform in area;
2. an aim point near the object's principal axis: the centre of mass plus an offset along the
   axis (``axis_offset`` of its length either way) and a little jitter across it;
3. a roll of the hand about the approach axis: half the time the fingers curl around the principal
   axis (the F1-F2 line along it, as for a wrap), the rest uniform;
4. a spread from the Barrett's usual pre-shapes: parallel fingers (0, wraps), about 60 degrees
   (three fingers 120 degrees apart), opposed F1-F2 (90 degrees), or anything in between; and,
   with probability ``curl_probability``, a pre-shape: fingers pre-curled to a closure drawn
   from ``curl_range`` (rad), so that fingertips lead the approach (what a person does to pinch
   a flat object off a table);
5. approach to contact: the open hand moves along the approach line until any link touches the
   object or the table (GraspIt!'s approach), found by bisection to 0.5 mm, then stops
   ``standoff`` short of it.

For both strategies, a candidate whose fingers, closed kinematically as GraspIt!'s autoGrasp
closes them, reach the object with fewer than two fingers is dropped at once. The others are
closed dynamically, as a shake trial closes the hand, and kept (:meth:`GraspSampler.sample`)
when the hand then touches the object with at least two fingers and does not hit the support:
no palm, knuckle or proximal link touches it (a fingertip link may rest on it, as a person's
fingertips do when they pinch a CD case). The plausible strategy adds its own acceptance
rules (opposition, centre of mass). Every choice comes from the ``numpy.random.Generator``
passed in, so the same seed gives the same grasps.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from graspsim.assets.hand import FINGERS, PROXIMAL_LIMIT
from graspsim.assets.hand_names import is_default_hand
from graspsim.errors import GraspsimError
from graspsim.sim import plausible
from graspsim.sim.closed import ClosedGrasp
from graspsim.sim.config import SamplerConfig
from graspsim.sim.contacts import penetrating_contacts
from graspsim.sim.grasp import Grasp
from graspsim.sim.rollout import Closing, TrialRunner


class SamplingError(GraspsimError, RuntimeError):
    """No acceptable grasp was found within the attempt budget."""


@dataclasses.dataclass(frozen=True)
class SampledGrasp:
    """An accepted grasp, its closed state and how many candidates it took; ``closing`` is the
    simulated closing the closed state was read from, which the grasp's nominal trial goes on
    from (``TrialRunner.shake(..., closing=)``)."""

    grasp: Grasp
    closed: ClosedGrasp
    attempts: int
    fingers: tuple[str, ...]
    closing: Closing | None = None


def _frame(approach: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """(3, 3) palm orientation with z = approach and x as close to ``x_hint`` as allowed."""
    z = approach / np.linalg.norm(approach)
    x = x_hint - np.dot(x_hint, z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [1.0, 0.0, 0.0])
        if np.linalg.norm(x) < 1e-6:
            x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class GraspSampler:
    """Samples plausible grasps of one object with one shake runner (scene and protocol)."""

    def __init__(self, runner: TrialRunner, config: SamplerConfig | None = None):
        self.runner = runner
        self.config = config or SamplerConfig()
        self.scene = runner.scene
        self.model = self.scene.model_copy()
        from graspsim.assets.hand import BarrettHand

        self.hand = BarrettHand(self.model, prefix=self.scene.hand.prefix)
        self.data = mujoco.MjData(self.model)
        self.hand_geoms = set(int(g) for g in self.hand.geom_ids)
        self.object_geoms = set(int(g) for g in self.scene.object_geoms)
        #: hand geom id -> finger index, for the finger links (knuckles and the palm excluded)
        self.finger_of_geom = {}
        for g in self.hand.geom_ids:
            body = self.model.body(int(self.model.geom_bodyid[g])).name[len(self.hand.prefix):]
            if body.endswith(("_proximal", "_distal")):
                self.finger_of_geom[int(g)] = FINGERS.index(body[:2])
        self.distal_geoms = {g for g in self.finger_of_geom
                             if self.model.body(int(self.model.geom_bodyid[g])).name
                             .endswith("_distal")}
        obj = self.scene.object
        rest = self.scene.object_pose
        self.com = rest[:3, :3] @ obj.com + rest[:3, 3]
        self.axes = obj.principal_axes @ rest[:3, :3].T  # rows, world frame
        self.extents = obj.principal_extents

    # -- one candidate ------------------------------------------------------------------------

    def draw_spread(self, rng: np.random.Generator, presets) -> float:
        """A spread (rad) from ``presets`` ((deg, probability), ...), jittered by
        ``spread_jitter``; the remaining probability draws uniformly up to the largest preset."""
        cfg = self.config
        u = rng.uniform()
        for spread, prob in presets:
            if u < prob:
                jitter = rng.normal(0.0, cfg.spread_jitter)
                return float(np.deg2rad(np.clip(spread + jitter, 0.0, 180.0)))
            u -= prob
        top = max((s for s, _ in presets), default=90.0)
        return float(np.deg2rad(rng.uniform(0.0, top)))

    def propose(self, rng: np.random.Generator) -> tuple[np.ndarray, float, float] | None:
        """One candidate's palm pose (4, 4 world), spread (rad) and pre-shape (each finger's
        pre-curl, rad), approached to contact, by the config's strategy; None when the draw
        gives no candidate (for instance the approach line touches nothing)."""
        if self.config.strategy == "plausible":
            return plausible.propose(self, rng)
        return self._propose_broad(rng)

    def _propose_broad(self, rng: np.random.Generator):
        cfg = self.config
        approach, aim = approach_and_aim(rng, cfg, self.com, self.axes, self.extents)
        e1 = self.axes[0]
        if rng.uniform() < cfg.aligned_roll:
            rot = _frame(approach, e1)
            roll = np.deg2rad(rng.normal(0.0, cfg.roll_jitter))
        else:
            rot = _frame(approach, np.array([1.0, 0.0, 0.0]))
            roll = rng.uniform(0.0, 2.0 * np.pi)
        c, s = np.cos(roll), np.sin(roll)
        rot = rot @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        spread = self.draw_spread(rng, cfg.spreads)
        preshape = float(rng.uniform(*cfg.curl_range)) if rng.uniform() < cfg.curl_probability \
            else 0.0
        return self.approached(rot, aim, approach, spread, preshape)

    def approached(self, rot: np.ndarray, aim: np.ndarray, approach: np.ndarray, spread: float,
                   preshape: float) -> tuple[np.ndarray, float, float] | None:
        """The candidate (palm pose, spread, pre-shape) of the open hand moved along
        ``approach`` towards ``aim`` (world) to first contact, stopped ``standoff`` short of
        it; None when it touches nothing (:func:`approach_distance`)."""
        distance = self._approach_to_contact(rot, aim, approach, spread, preshape)
        pose = standoff_pose(rot, aim, approach, distance, self.config.standoff)
        return None if pose is None else (pose, spread, preshape)

    def _place(self, pose: np.ndarray, spread: float, closure: np.ndarray) -> None:
        """Put the hand (kinematically) at palm ``pose`` with ``spread`` and per-finger
        ``closure`` (3,) rad (distal at a third), and detect its contacts."""
        self.hand.set_mount(pose)
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[self.hand.spread_qpos_ids] = spread
        d.qpos[self.hand.proximal_qpos_ids] = closure
        d.qpos[self.hand.distal_qpos_ids] = closure / 3.0
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)

    def _hand_contacts(self):
        """(hand geom, other geom) pairs of the current penetrating contacts."""
        return penetrating_contacts(self.data, self.hand_geoms)

    def _touches(self, rot: np.ndarray, position: np.ndarray, spread: float,
                 preshape: float) -> bool:
        """Does the pre-shaped hand at this palm pose touch the object or the table?"""
        self._place(palm_pose(rot, position), spread, np.full(3, preshape))
        return any(True for _ in self._hand_contacts())

    def fingers_reaching(self, pose: np.ndarray, spread: float, preshape: float,
                         step: float = 0.04) -> tuple[str, ...]:
        """GraspIt!'s autoGrasp, kinematically: close every finger in ``step`` rad increments;
        a finger stops at its first contact. With the broad strategy a fingertip on the table
        slides on, as the real finger's breakaway lets it; the plausible strategy stops it there
        too (the dynamic closing jams a fingertip on the riser or table: on the remote 139 of 200
        candidates that passed the sliding rule ended with fewer than two fingers on it).
        Returns the fingers whose first contact is the object (a cheap filter before the
        dynamic closing)."""
        closure = np.full(3, preshape)
        moving = [True, True, True]
        reached = []
        finger_of = self.finger_of_geom
        while any(moving):
            closure = np.where(moving, np.minimum(closure + step, PROXIMAL_LIMIT[1]), closure)
            self._place(pose, spread, closure)
            for hand_geom, other in self._hand_contacts():
                f = finger_of.get(hand_geom)
                if f is None or not moving[f]:
                    continue
                if (other not in self.object_geoms and hand_geom in self.distal_geoms
                        and self.config.strategy == "broad"):
                    continue  # a fingertip on the table slides on (the breakaway bends it)
                moving[f] = False
                if other in self.object_geoms:
                    reached.append(FINGERS[f])
            for f in range(3):
                if closure[f] >= PROXIMAL_LIMIT[1]:
                    moving[f] = False
        return tuple(sorted(reached))

    def _approach_to_contact(self, rot, aim, approach, spread, preshape, tol: float = 5e-4):
        """Largest distance back from ``aim`` along the approach at which the open hand first
        touches something, by bisection; None if it touches nothing down to the aim point."""
        far = float(np.linalg.norm(self.extents)) + 0.35
        return approach_distance(lambda point: self._touches(rot, point, spread, preshape), aim,
                                 approach, far, tol)

    # -- accepted grasps ------------------------------------------------------------------------

    def accept(self, closed: ClosedGrasp | None) -> tuple[str, ...] | None:
        """The fingers touching the object if the closed grasp is acceptable, else None.

        Every strategy: at least ``min_fingers`` fingers touch and no link but a fingertip
        rests on the support. Plausible: also :meth:`plausible_reasons` finds nothing.
        """
        if closed is None or any(not link.endswith("_distal") for link in closed.table_links):
            return None
        fingers = tuple(f for f in FINGERS if any(link.startswith(f) for link in
                                                  closed.contact_links))
        if len(fingers) < self.config.min_fingers:
            return None
        if self.config.strategy == "plausible" and self.plausible_reasons(closed):
            return None
        return fingers

    def plausible_reasons(self, closed: ClosedGrasp) -> list[str]:
        """Why a closed grasp is not one a person would keep (empty: it is)."""
        cfg, obj = self.config, self.scene.object
        reasons = []
        if cfg.require_antipodal and not plausible.antipodal(
                closed.contact_points, closed.contact_normals, closed.contact_links,
                obj.friction):
            reasons.append("no two contacts on different links face each other within the "
                           "friction cone")
        if len(closed.contact_points):
            rot = closed.object_pose[:3, :3]
            com = rot @ obj.com + closed.object_pose[:3, 3]
            e1 = rot @ obj.principal_axes[0]
            offset = abs(np.dot(closed.contact_points.mean(axis=0) - com, e1))
            if offset > cfg.max_centre_offset * obj.principal_extents[0]:
                reasons.append(f"the contacts' centre is {1000 * offset:.0f} mm from the centre "
                               "of mass along the long axis")
        if closed.grasp.preshape[0] == 0.0 and cfg.power_probability > 0:
            gap = plausible.palm_gap(closed, obj.mesh)
            if gap > cfg.max_palm_gap:
                reasons.append(f"a power grasp whose palm is {1000 * gap:.0f} mm from the object")
        return reasons

    def candidate(self, rng: np.random.Generator) -> tuple[np.ndarray, dict] | None:
        """A proposal whose fingers, closed kinematically, reach the object with at least
        ``min_fingers``: (palm pose (4, 4) world, its Grasp spread and pre-shape); else None."""
        proposal = self.propose(rng)
        if proposal is None:
            return None
        pose, spread, preshape = proposal
        if len(self.fingers_reaching(pose, spread, preshape)) < self.config.min_fingers:
            return None
        return pose, {"spread": spread, "preshape": (preshape,) * 3}

    def sample(self, rng: np.random.Generator, name: str = "") -> SampledGrasp:
        """Propose candidates until one is accepted (at most ``max_attempts``)."""
        return sample_grasp(self, rng, name)


def approach_and_aim(rng: np.random.Generator, cfg: SamplerConfig, com: np.ndarray,
                     axes: np.ndarray, extents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A broad candidate's approach direction (area-uniform over the band of elevations, never
    from below) and aim point (the centre of mass, offset along e1 by up to ``axis_offset`` of
    its length, jittered across it by ``aim_jitter`` of the cross-section), world frame."""
    lo, hi = np.sin(np.deg2rad([cfg.min_elevation, cfg.max_elevation]))
    down = rng.uniform(lo, hi)  # sine of the elevation: area-uniform on the sphere band
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    horizontal = np.sqrt(max(0.0, 1.0 - down * down))
    approach = np.array([horizontal * np.cos(azimuth), horizontal * np.sin(azimuth), -down])
    e1 = axes[0]
    aim = com + rng.uniform(-cfg.axis_offset, cfg.axis_offset) * extents[0] * e1
    jitter = rng.normal(0.0, cfg.aim_jitter * extents[1:].mean(), size=3)
    return approach, aim + jitter - np.dot(jitter, e1) * e1


def palm_pose(rot: np.ndarray, position: np.ndarray) -> np.ndarray:
    """(4, 4) the palm pose of orientation ``rot`` (3, 3) at ``position`` (3,)."""
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, position
    return pose


def standoff_pose(rot: np.ndarray, aim: np.ndarray, approach: np.ndarray,
                  distance: float | None, standoff: float) -> np.ndarray | None:
    """(4, 4) the palm pose ``standoff`` short of the first contact ``distance`` back from
    ``aim`` along ``approach`` (:func:`approach_distance`); None when ``distance`` is None."""
    if distance is None:
        return None
    return palm_pose(rot, aim - (distance + standoff) * approach)


def approach_distance(touches, aim: np.ndarray, approach: np.ndarray, far: float,
                      tol: float = 5e-4) -> float | None:
    """Largest distance back from ``aim`` along ``approach`` at which ``touches(point)`` (the
    open hand placed with its palm at ``point``) first holds, by bisection to ``tol``; None when
    it touches even ``far`` back (the table, for a low approach) or not at the aim point."""
    if touches(aim - far * approach):
        return None
    if not touches(aim):
        return None
    lo, hi = 0.0, far  # touching at lo, free at hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if touches(aim - mid * approach):
            lo = mid
        else:
            hi = mid
    return hi


def close_candidate(sampler, grasp: Grasp, attempt: int) -> SampledGrasp | None:
    """Close ``grasp`` dynamically as a shake trial does and keep it when ``sampler.accept``
    does; None when its start is invalid or it is not accepted."""
    trial = sampler.runner.nominal_trial(grasp)
    if trial.invalid:
        return None
    closing = sampler.runner.closing(trial)
    closed = sampler.runner.close(grasp, trial, closing)
    fingers = sampler.accept(closed)
    return None if fingers is None else SampledGrasp(grasp, closed, attempt, fingers, closing)


def sample_grasp(sampler, rng: np.random.Generator, name: str = "") -> SampledGrasp:
    """Draw ``sampler.candidate(rng)`` (a palm pose in the world and its Grasp keywords, or
    None) and close each candidate (:func:`close_candidate`) until one is accepted, at most
    ``[sampler] max_attempts`` draws; SamplingError when none is."""
    obj, hand = sampler.scene.object, sampler.scene.hand_spec.name
    inv = np.linalg.inv(sampler.scene.object_pose)
    for attempt in range(1, sampler.config.max_attempts + 1):
        drawn = sampler.candidate(rng)
        if drawn is None:
            continue
        pose, shape = drawn
        grasp = Grasp.from_pose(obj.name, inv @ pose, name=name, hand=hand, **shape)
        sampled = close_candidate(sampler, grasp, attempt)
        if sampled is not None:
            return sampled
    which = "" if is_default_hand(hand) else f"{hand} "
    raise SamplingError(
        f"no acceptable {which}grasp of {obj.name} in {sampler.config.max_attempts} candidates: "
        "raise [sampler] max_attempts or widen the elevations and offsets")


def grasp_sampler(runner: TrialRunner, config: SamplerConfig | None = None):
    """The sampler of the runner's hand, as its spec names it (``HandSpec.sampler``:
    :class:`GraspSampler` for the Barrett, :class:`graspsim.sim.jaw_sampling.JawSampler` for the
    parallel-jaw gripper, :class:`graspsim.sim.jaw_sampling.UserHandSampler` for a user hand)."""
    return runner.scene.hand_spec.plugin("sampler")(runner, config)
