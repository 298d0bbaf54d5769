"""Grasp-and-shake trials: open-loop trajectories run by ``mujoco.rollout``, outcomes, labels.

One grasp's trials share the compiled scene (reset data, no recompiling): each trial gets a copy
of the model with its own wrist mount, object mass and friction, and its own control array; all
trials of a grasp run in one ``mujoco.rollout`` call, across C threads, with no Python per step.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from graspsim.assets.mounted import MountedHand, WristSingularityError
from graspsim.schema import TRIAL_STATUSES, held, label_settled
from graspsim.sim.closed import ClosedGrasp, read_closed_grasp
from graspsim.sim.config import ShakeConfig
from graspsim.sim.contacts import hand_contacts
from graspsim.sim.grasp import Grasp, GraspError
from graspsim.sim.outcome import TrialOutcome, judge_trial
from graspsim.sim.scene import ShakeScene
from graspsim.sim.trajectory import palm_trajectory, perturbation, timeline

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: Penetration (m) of a hand geom into the object or table at the start that makes a trial invalid.
START_PENETRATION = 1e-4


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(data.warning[i].number)
            for i in range(len(data.warning)) if data.warning[i].number}


@dataclasses.dataclass
class ShakeResult:
    """The trials of one grasp: outcomes, success rate over valid trials, label, closed state.

    success_rate is None (and label None) when no trial was valid.
    """

    grasp: Grasp
    trials: list[TrialOutcome]
    success_rate: float | None
    label: bool | None
    closed: ClosedGrasp | None
    seed: int
    config: ShakeConfig
    seconds: float
    nominal: TrialOutcome | None = None  # the unperturbed trial ([shake] nominal_trial)
    backend: str = "mujoco"  # what stepped the labelled trials ([shake] backend)

    @property
    def statuses(self) -> dict[str, int]:
        """Trials per status, every status of :data:`graspsim.schema.TRIAL_STATUSES` named."""
        counts = {s: 0 for s in TRIAL_STATUSES}
        for t in self.trials:
            counts[t.status] += 1
        return counts

    def to_dict(self) -> dict:
        """Plain values, JSON-ready (``graspsim shake --json``)."""
        return {
            "grasp": self.grasp.to_dict(),
            "trials": [t.to_dict() for t in self.trials],
            "success_rate": self.success_rate,
            "label": self.label,
            "statuses": self.statuses,
            "seed": self.seed,
            "seconds": round(self.seconds, 3),
            "backend": self.backend,
            **({"nominal": self.nominal.to_dict()} if self.nominal is not None else {}),
            "closed": self.closed.to_dict() if self.closed is not None else None,
            "config": self.config.to_dict(),
        }


@dataclasses.dataclass(frozen=True)
class Closing:
    """A nominal trial's approach, closing and settling: steps [0, start("lift")) as one rollout.

    :meth:`TrialRunner.close` (the sampler's closing of every candidate) makes it, and the
    nominal trial (``[shake] nominal_trial``) goes on from it instead of simulating those steps
    again: the trial is run in the same pieces either way, so its outcome does not depend on
    whether its closing was handed over. ``initial``/``ctrl`` are what it started from and was
    driven by (:meth:`matches` checks a trial against them); ``states`` (mjSTATE_FULLPHYSICS)
    and ``sensordata`` are per step; ``warnings`` MuJoCo's (name -> count, {} when none)."""

    initial: np.ndarray
    ctrl: np.ndarray
    states: np.ndarray
    sensordata: np.ndarray
    warnings: dict

    @property
    def stable(self) -> bool:
        """No MuJoCo warning and every value finite."""
        return not self.warnings and bool(np.all(np.isfinite(self.states))) \
            and bool(np.all(np.isfinite(self.sensordata)))

    def matches(self, trial: PreparedTrial) -> bool:
        """Whether this is ``trial``'s own closing (same initial state and controls)."""
        n = len(self.ctrl)
        return (trial.state is not None and trial.ctrl is not None and len(trial.ctrl) >= n
                and np.array_equal(self.initial, trial.state)
                and np.array_equal(self.ctrl, trial.ctrl[:n]))


@dataclasses.dataclass
class PreparedTrial:
    """Everything one trial needs before it runs; ``invalid`` holds the reason it cannot."""

    model: mujoco.MjModel
    state: np.ndarray | None
    ctrl: np.ndarray | None
    palm_positions: np.ndarray | None
    perturbation: dict
    invalid: str = ""


class TrialRunner:
    """Runs shake trials of grasps on one object's scene with one config.

    ``reach``: None, or a callable that takes a trial's commanded palm pose at the grasp (4, 4
    world, after its perturbation) and gives the pose the hand actually stops at (a physical
    replay's arm that stops on the board: :class:`graspsim.physical.board.BoardStop`); each
    trial's perturbation record then holds how far it moved the hand, ``reach_shift`` (m)."""

    reach = None
    #: What steps the labelled trials (:class:`graspsim.sim.warp_runner.WarpTrialRunner`: warp).
    backend = "mujoco"

    def __init__(self, scene: ShakeScene, config: ShakeConfig):
        self.scene = scene
        self.config = config
        self.line = timeline(config, scene.model.opt.timestep)
        self.rest_height = float(scene.model.qpos0[scene.object_qpos][2])

    # -- preparing ----------------------------------------------------------------------------

    def palm_poses(self, pose: np.ndarray, shake_phases) -> np.ndarray:
        """(T, 4, 4) the palm's commanded world pose at every step of a trial whose palm is at
        ``pose`` (4, 4) at the grasp: the shake protocol's (:func:`palm_trajectory`). A runner
        of another protocol (:class:`graspsim.physical.stability.StabilityRunner`) overrides
        this and :attr:`line`; the outcome rule reads the phases of :attr:`line`."""
        return palm_trajectory(pose, self.config, self.line, shake_phases)

    def grasp_model(self, grasp: Grasp) -> tuple[mujoco.MjModel, MountedHand, np.ndarray]:
        """A model copy with the wrist mount at the grasp: (model, its hand, palm world pose).
        GraspError when the grasp is another hand's than the scene's."""
        if grasp.hand != self.scene.hand_spec.name:
            raise GraspError(f"grasp {grasp.name or ''} is a {grasp.hand!r} grasp, the scene holds "
                             f"the {self.scene.hand_spec.name!r}: build the scene with "
                             f"shake_scene(..., hand={grasp.hand!r})")
        model = self.scene.model_copy()
        hand = self.scene.bind_hand(model)
        palm = self.scene.palm_pose(grasp.pose)
        hand.set_mount(palm)
        return model, hand, palm

    def _start_collisions(self, model: mujoco.MjModel, data: mujoco.MjData,
                          hand: MountedHand) -> list[str]:
        """The hand's contacts deeper than :data:`START_PENETRATION`, described."""
        dist = data.contact.dist
        return [f"{model.geom(hg).name} with {model.geom(other).name} "
                f"({-1000 * dist[i]:.1f} mm deep)"
                for i, hg, other, _ in hand_contacts(data, set(int(g) for g in hand.geom_ids))
                if dist[i] < -START_PENETRATION]

    def prepare(self, grasp: Grasp, model: mujoco.MjModel, hand: MountedHand, palm: np.ndarray,
                pert: dict | None) -> PreparedTrial:
        """A trial's model copy (perturbed), initial state and controls; None = nominal."""
        cfg, line = self.config, self.line
        pert = pert or {"offset": np.zeros(3), "rotation": np.eye(3), "mass_factor": 1.0,
                        "friction_factor": 1.0, "shake_phases": None, "angle_deg": 0.0}
        mass = pert["mass_factor"] * cfg.mass_scale
        friction = pert["friction_factor"] * cfg.friction_scale
        trial_model = model if mass == 1.0 and friction == 1.0 \
            else self._perturbed_model(model, mass, friction)
        pose = palm.copy()
        pose[:3, :3] = pert["rotation"] @ palm[:3, :3]
        pose[:3, 3] += pert["offset"]
        record = {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                  for k, v in pert.items() if k != "rotation"}
        if self.reach is not None:
            reached = self.reach(pose)
            record["reach_shift"] = float(np.linalg.norm(reached[:3, 3] - pose[:3, 3]))
            pose = reached
        if pose[2, 3] < 0.0:
            return PreparedTrial(trial_model, None, None, None, record,
                                 "the palm is below the table top")
        poses = self.palm_poses(pose, pert["shake_phases"])
        try:
            wrist = hand.wrist_ctrl_trajectory(poses, line.dt)
        except WristSingularityError as exc:
            return PreparedTrial(trial_model, None, None, None, record, str(exc))
        ctrl = np.zeros((line.steps, trial_model.nu))
        ctrl[:, hand.wrist_ctrl_ids] = wrist
        ctrl[:, hand.hand_ctrl_ids] = hand.closing_ctrl(grasp, line)
        data = mujoco.MjData(trial_model)
        hand_view = self.scene.bind_hand(trial_model)
        hand_view.start(data, poses[0], grasp)
        hits = self._start_collisions(trial_model, data, hand_view)
        if hits:
            return PreparedTrial(trial_model, None, None, None, record,
                                 "the start pose is in collision: " + "; ".join(hits))
        state = np.empty(mujoco.mj_stateSize(trial_model, STATE_SPEC))
        mujoco.mj_getState(trial_model, data, state, STATE_SPEC)
        return PreparedTrial(trial_model, state, ctrl, poses[:, :3, 3], record)

    def _perturbed_model(self, model: mujoco.MjModel, mass: float,
                         friction: float) -> mujoco.MjModel:
        """A copy of the grasp's model (its wrist mount kept) with the object's mass and inertia
        times ``mass`` and its sliding friction times ``friction``."""
        m = copy.copy(model)
        body = self.scene.object_body
        m.body_mass[body] *= mass
        m.body_inertia[body] *= mass
        m.geom_friction[self.scene.object_geoms, 0] *= friction
        # the constraint solver's scales (dof_invweight0, ...) depend on the masses: without
        # recomputing them a 3x heavier object makes every trial blow up
        mujoco.mj_setConst(m, mujoco.MjData(m))
        return m

    # -- running ------------------------------------------------------------------------------

    def run(self, prepared: list[PreparedTrial], nthread: int) -> list[TrialOutcome]:
        """Run the valid trials in batched rollouts; judge every trial (:func:`judge_trial`).

        The trials run to the end of the lift first; those whose object is then still on the
        table or out of the hand have failed for good and are not shaken (the outcome rule
        cannot change for them), the others run on through the shake from where they were.
        """
        runnable = [i for i, p in enumerate(prepared) if not p.invalid]
        outcomes: list[TrialOutcome | None] = [None] * len(prepared)
        for i, p in enumerate(prepared):
            if p.invalid:
                outcomes[i] = TrialOutcome("invalid", p.invalid, perturbation=p.perturbation)
        if not runnable:
            return outcomes
        batch = [prepared[i] for i in runnable]
        split = self.line.stop("lift")
        states, sensors, warned = self._rollout(batch, nthread, 0, split)
        records = [(states[k], sensors[k]) for k in range(len(batch))]
        going = [k for k in range(len(batch)) if not self._failed_at_lift(sensors[k, -1])]
        if going:
            more_states, more_sensors, more_warned = self._rollout(
                [batch[k] for k in going], nthread, split, self.line.steps,
                initial=states[going, -1])
            warned = warned or more_warned
            for j, k in enumerate(going):
                records[k] = (np.concatenate([states[k], more_states[j]]),
                              np.concatenate([sensors[k], more_sensors[j]]))
        for k, i in enumerate(runnable):
            # attribute warnings to trials by rerunning each alone (rare: only if MuJoCo warned)
            warns = self._trial_warnings(batch[k], len(records[k][0])) if warned else {}
            out = judge_trial(self.scene.sensor, records[k][0][:, 0], records[k][1],
                              prepared[i].palm_positions, self.rest_height, self.line,
                              self.config, warns, self.scene.link_bodies)
            out.perturbation = prepared[i].perturbation
            outcomes[i] = out
        return outcomes

    def run_sequential(self, trial, trials: int, nthread: int) -> list[TrialOutcome]:
        """``[shake] sequential_decision``: trials ``trial(0), trial(1), ...`` (callable: index ->
        PreparedTrial) in rounds, each the fewest that could settle the label, until it is
        settled (:func:`graspsim.schema.label_settled`) or all ``trials`` have run."""
        threshold = self.config.success_threshold
        outcomes: list[TrialOutcome] = []
        while len(outcomes) < trials:
            held_so_far = sum(o.success for o in outcomes)
            failed = sum(o.status == "failure" for o in outcomes)
            left = trials - len(outcomes)
            if label_settled(held_so_far, failed, left, threshold):
                break
            size = next((m for m in range(1, left)
                         if label_settled(held_so_far + m, failed, left - m, threshold)
                         or label_settled(held_so_far, failed + m, left - m, threshold)), left)
            outcomes += self.run([trial(len(outcomes) + k) for k in range(size)], nthread)
        return outcomes

    def _failed_at_lift(self, sensordata: np.ndarray) -> bool:
        """At the end of the lift: the object lies on the table, or the hand no longer touches."""
        on_table = self.scene.sensor(sensordata, "object_table")[0] > 0
        touched = self.scene.sensor(sensordata, "hand_object")[0] > 0
        return bool(on_table or not touched)

    def _trial_warnings(self, trial: PreparedTrial, nstep: int) -> dict[str, int]:
        split = self.line.stop("lift")
        states, _, warns = self._rollout([trial], 1, 0, min(split, nstep))
        if nstep > split and not warns:
            _, _, warns = self._rollout([trial], 1, split, nstep, initial=states[:, -1])
        return warns

    def _rollout(self, batch: list[PreparedTrial], nthread: int, start: int, stop: int,
                 initial: np.ndarray | None = None):
        """Steps [start, stop) of each trial from its initial state (or ``initial`` (n, nstate)).

        Returns states (n, stop - start, nstate), sensordata (n, stop - start, nsensordata) and
        the MuJoCo warnings raised in the batch (name -> count; {} when none).
        """
        nthread = max(1, min(nthread, len(batch)))
        datas = [mujoco.MjData(batch[0].model) for _ in range(nthread)]
        init = np.stack([p.state for p in batch]) if initial is None else initial
        states, sensors = mj_rollout.rollout(
            [p.model for p in batch], datas, init,
            np.stack([p.ctrl[start:stop] for p in batch]), nstep=stop - start)
        return states, sensors, _warnings_of(datas)

    def closing(self, trial: PreparedTrial) -> Closing:
        """Simulate a valid trial's steps [0, start("lift")): approach, closing, settling."""
        nstep = self.line.start("lift")
        states, sensors, warns = self._rollout([trial], 1, 0, nstep)
        return Closing(trial.state.copy(), trial.ctrl[:nstep].copy(), states[0], sensors[0],
                       warns)

    def run_nominal(self, trial: PreparedTrial, closing: Closing | None = None) -> TrialOutcome:
        """Judge the unperturbed ``trial``: from ``closing`` when it is the trial's own
        (:meth:`Closing.matches`; else the closing is simulated first), then the lift, then,
        unless it failed at the lift (as :meth:`run`), the shake."""
        if trial.invalid:
            return TrialOutcome("invalid", trial.invalid, perturbation=trial.perturbation)
        if closing is None or not closing.matches(trial):
            closing = self.closing(trial)
        states, sensors, warns = closing.states, closing.sensordata, dict(closing.warnings)
        pieces = (self.line.start("lift"), self.line.stop("lift"), self.line.steps)
        for start, stop in zip(pieces[:-1], pieces[1:], strict=True):
            if warns or not np.all(np.isfinite(states[-1])) or stop <= start or (
                    start == pieces[1] and self._failed_at_lift(sensors[-1])):
                break
            more_states, more_sensors, more_warns = self._rollout(
                [trial], 1, start, stop, initial=states[-1:])
            states = np.concatenate([states, more_states[0]])
            sensors = np.concatenate([sensors, more_sensors[0]])
            for k, v in more_warns.items():
                warns[k] = warns.get(k, 0) + v
        out = judge_trial(self.scene.sensor, states[:, 0], sensors, trial.palm_positions,
                          self.rest_height, self.line, self.config, warns, self.scene.link_bodies)
        out.perturbation = trial.perturbation
        return out

    def nominal_trial(self, grasp: Grasp) -> PreparedTrial:
        """The grasp's unperturbed trial (check ``.invalid`` before running it)."""
        model, hand, palm = self.grasp_model(grasp)
        return self.prepare(grasp, model, hand, palm, None)

    def simulate(self, trial: PreparedTrial, stop: int):
        """Steps [0, stop) of one trial: (states (stop, nstate), sensordata (stop, nsensordata),
        warnings). The states are mjSTATE_FULLPHYSICS (they hold no ctrl: take trial.ctrl)."""
        states, sensors, warns = self._rollout([trial], 1, 0, stop)
        return states[0], sensors[0], warns

    def close(self, grasp: Grasp, prepared: PreparedTrial,
              closing: Closing | None = None) -> ClosedGrasp | None:
        """The nominal grasp's state at the end of closing and settling (before the lift), from
        ``closing`` (:meth:`closing`; simulated when None). None when the start is invalid or
        the closing was unstable."""
        if prepared.invalid:
            return None
        if closing is None or not closing.matches(prepared):
            closing = self.closing(prepared)
        if not closing.stable:
            return None
        nstep = len(closing.states)
        data = mujoco.MjData(prepared.model)
        mujoco.mj_setState(prepared.model, data, closing.states[-1], STATE_SPEC)
        data.ctrl[:] = prepared.ctrl[nstep - 1]  # the state holds no ctrl: squeeze as the trial
        mujoco.mj_forward(prepared.model, data)
        hand = self.scene.bind_hand(prepared.model)
        return read_closed_grasp(self.scene, hand, prepared.model, data, grasp)

    def shake(self, grasp: Grasp, trials: int = 10, seed: int = 0, nthread: int | None = None,
              with_closed: bool = True, closing: Closing | None = None) -> ShakeResult:
        """Run ``trials`` perturbed trials of ``grasp`` (trial i perturbed by
        ``default_rng([seed, i])``) on ``nthread`` threads (default: one per trial, up to the
        CPUs; with ``[shake] sequential_decision`` only until the label is settled:
        :meth:`run_sequential`), the nominal trial with ``[shake] nominal_trial``, and, with
        ``with_closed``, the nominal closing; the label is :func:`graspsim.schema.held` of the
        success rate.
        ``closing``: the grasp's nominal closing when the caller has it (the sampler's,
        ``SampledGrasp.closing``): the nominal trial and the closed state go on from it instead
        of simulating it again (same outcome either way; a closing of another trial is
        ignored)."""
        start = time.perf_counter()
        model, hand, palm = self.grasp_model(grasp)

        def trial(i: int) -> PreparedTrial:
            return self.prepare(grasp, model, hand, palm,
                                perturbation(np.random.default_rng([seed, i]), self.config))

        nthread = nthread or min(trials, os.cpu_count() or 1)
        if self.config.sequential_decision:
            outcomes = self.run_sequential(trial, trials, nthread)
        else:
            outcomes = self.run([trial(i) for i in range(trials)], nthread)
        nominal = closed = None
        if self.config.nominal_trial or with_closed:
            unperturbed = self.prepare(grasp, model, hand, palm, None)
            if not unperturbed.invalid and (closing is None or not closing.matches(unperturbed)):
                closing = self.closing(unperturbed)
            # rollouts of its own, so the labelled trials are exactly those of a run without it
            if self.config.nominal_trial:
                nominal = self.run_nominal(unperturbed, closing)
            if with_closed:
                closed = self.close(grasp, unperturbed, closing)
        rate, label = rate_and_label(outcomes, self.config.success_threshold)
        return ShakeResult(grasp, outcomes, rate, label, closed, seed, self.config,
                           time.perf_counter() - start, nominal, self.backend)


def rate_and_label(trials: list[TrialOutcome], threshold: float
                   ) -> tuple[float | None, bool | None]:
    """The success rate over the valid ``trials`` and its label (:func:`graspsim.schema.held`
    at ``threshold``); (None, None) without a valid trial."""
    valid = [o for o in trials if o.valid]
    rate = sum(o.success for o in valid) / len(valid) if valid else None
    return rate, None if rate is None else bool(held(rate, threshold))


def _warnings_of(datas: list[mujoco.MjData]) -> dict[str, int]:
    total: dict[str, int] = {}
    for d in datas:
        for k, v in _warnings(d).items():
            total[k] = total.get(k, 0) + v
    return total
