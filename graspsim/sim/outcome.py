"""A trial's outcome and diagnostics, read from the per-step sensor record of a rollout.

The rule (also in :class:`graspsim.sim.config.ShakeConfig`): success when, at the last step, the
object is off the table (no object-table contact, raised >= ``min_lift`` above its resting
height), at least one hand link touches it, and its pose in the palm frame has moved less than
``max_slip`` and ``max_rotation`` since the lift began. Unstable physics (NaN, a MuJoCo warning, a
reset of simulated time, an object flung faster than ``max_object_speed``) gives ``unstable``,
never a success or a failure. :func:`judge_trial` applies the rule to one trial's record.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspsim.rotations import quat_angle_deg
from graspsim.sim.config import ShakeConfig
from graspsim.sim.trajectory import Timeline, segments

#: How a failed trial failed (TrialOutcome.failure_mode); see :func:`_failure`.
FAILURE_MODES = ("never_lifted", "dropped_lift", "dropped_shake", "slipped")


@dataclasses.dataclass
class TrialOutcome:
    """One trial. ``status`` is one of :data:`graspsim.schema.TRIAL_STATUSES` (success,
    failure, unstable, invalid); ``reason`` says why
    for all but success. Slips are (translation m, rotation deg) of the object in the palm frame
    over each phase; ``contacts_end`` names the hand links touching the object at the end;
    ``deepest_penetration`` is metres (>= 0) over the whole trial; ``tracking_error`` the
    largest distance (m) between commanded and actual palm position while shaking. A trial
    whose object is on the table or out of the hand when the lift ends is not shaken (it has
    failed for good): its ``slip_shake`` and ``tracking_error`` are None and
    ``simulated_seconds`` says where it stopped. Invalid and unstable trials carry None slips.
    A failure says how (``failure_mode``: never_lifted, dropped_lift, dropped_shake, slipped),
    in which phase (``failure_phase``: lift, shake_x, shake_y, shake_z, twist, hold) and when
    (``failure_time``, s; None for never_lifted); the three are empty for other statuses."""

    status: str
    reason: str = ""
    slip_close: tuple[float, float] | None = None
    slip_lift: tuple[float, float] | None = None
    slip_shake: tuple[float, float] | None = None
    slip_total: tuple[float, float] | None = None
    object_height_gain: float = 0.0
    contacts_end: list[str] = dataclasses.field(default_factory=list)
    deepest_penetration: float = 0.0
    tracking_error: float | None = None
    simulated_seconds: float = 0.0
    max_object_speed: float = 0.0
    warnings: dict[str, int] = dataclasses.field(default_factory=dict)
    perturbation: dict = dataclasses.field(default_factory=dict)
    failure_mode: str = ""
    failure_phase: str = ""
    failure_time: float | None = None

    @property
    def valid(self) -> bool:
        """Success or failure: a trial that counts towards the success rate."""
        return self.status in ("success", "failure")

    @property
    def success(self) -> bool:
        """The trial held the object."""
        return self.status == "success"

    def to_dict(self) -> dict:
        """Plain values (slips as lists), JSON-ready."""
        out = dataclasses.asdict(self)
        for key in ("slip_close", "slip_lift", "slip_shake", "slip_total"):
            out[key] = None if out[key] is None else [float(v) for v in out[key]]
        return out


def _slip(pos: np.ndarray, quat: np.ndarray, a: int, b: int) -> tuple[float, float]:
    return (float(np.linalg.norm(pos[b] - pos[a])), float(quat_angle_deg(quat[a], quat[b])))


def judge_trial(sensor, state_time: np.ndarray, sensordata: np.ndarray,
                palm_commands: np.ndarray, rest_height: float, line: Timeline,
                config: ShakeConfig, warnings: dict[str, int],
                link_names: tuple[str, ...]) -> TrialOutcome:
    """The outcome of one trial from its record (the rule of the module docstring).

    sensor : callable(sensordata, name) -> columns (ShakeScene.sensor)
    state_time : (T,) simulated time per step; sensordata : (T, nsensordata);
    palm_commands : (T, 3) commanded palm positions, world metres; rest_height : m, the object
    origin's height at rest. The record may stop at the end of the lift (see TrialOutcome).
    """
    if warnings:
        return TrialOutcome("unstable", "MuJoCo warned: " + ", ".join(sorted(warnings)),
                            warnings=warnings)
    if not (np.all(np.isfinite(sensordata)) and np.all(np.isfinite(state_time))):
        return TrialOutcome("unstable", "NaN or infinite values in the simulation")
    if np.any(np.diff(state_time) <= 0):
        return TrialOutcome("unstable", "simulated time went backwards: MuJoCo reset the data "
                            "after a bad acceleration")
    pos = sensor(sensordata, "object_in_palm_pos")
    quat = sensor(sensordata, "object_in_palm_quat")
    world = sensor(sensordata, "object_pos")
    speed = np.linalg.norm(np.diff(world, axis=0), axis=1) / line.dt
    max_speed = float(speed.max()) if len(speed) else 0.0
    if max_speed > config.max_object_speed:
        return TrialOutcome("unstable", f"the object moved at {max_speed:.1f} m/s: the contact "
                            "solver blew up", max_object_speed=max_speed)
    last = len(sensordata) - 1
    c0, lift0, lift1 = line.start("close"), line.start("lift"), line.stop("lift")
    s0, s1 = line.start("shake"), line.stop("twist")
    shaken = len(sensordata) >= s1
    links = [name for name in link_names if sensor(sensordata[last], f"link_{name}")[0] > 0]
    touching = sensor(sensordata[last], "hand_object")[0] > 0
    on_table = sensor(sensordata[last], "object_table")[0] > 0
    gain = float(world[last, 2] - rest_height)
    any_dist = sensor(sensordata, "any_contact")
    found = any_dist[:, 0] > 0
    deepest = float(max(0.0, -any_dist[found, 1].min())) if found.any() else 0.0
    palm = sensor(sensordata, "palm_pos")
    tracking = (float(np.linalg.norm(palm[s0:s1] - palm_commands[s0:s1], axis=1).max())
                if shaken and s1 > s0 else None)
    total = _slip(pos, quat, lift0, last)
    outcome = TrialOutcome(
        "failure", slip_close=_slip(pos, quat, c0, lift0),
        slip_lift=_slip(pos, quat, lift0, lift1 - 1),
        slip_shake=_slip(pos, quat, s0, s1 - 1) if shaken else None, slip_total=total,
        object_height_gain=gain, contacts_end=links, deepest_penetration=deepest,
        tracking_error=tracking, max_object_speed=max_speed,
        simulated_seconds=len(sensordata) * line.dt)
    beyond = total[0] >= config.max_slip or total[1] >= config.max_rotation
    if not (on_table or gain < config.min_lift or not touching or beyond):
        outcome.status = "success"
        return outcome
    # in the hand and off the support at the end: it failed by moving in the hand
    held_at_end = touching and not on_table
    mode, phase, when, reason = _failure(sensor, sensordata, world[:, 2] - rest_height, pos,
                                         quat, line, config, shaken, held_at_end)
    outcome.failure_mode, outcome.failure_phase = mode, phase
    outcome.failure_time, outcome.reason = when, reason
    return outcome


def _lost(sensor, sensordata: np.ndarray, gain: np.ndarray, config: ShakeConfig) -> np.ndarray:
    """(T,) True where the object is not held up: on the table, untouched, or below min_lift."""
    on_table = sensor(sensordata, "object_table")[:, 0] > 0
    touched = sensor(sensordata, "hand_object")[:, 0] > 0
    return on_table | ~touched | (gain < config.min_lift)


def _run_start(flags: np.ndarray) -> int:
    """Index where the final run of True values in ``flags`` (whose last value is True) begins."""
    false = np.flatnonzero(~flags)
    return int(false[-1]) + 1 if len(false) else 0


def _failure(sensor, sensordata, gain, pos, quat, line: Timeline, config: ShakeConfig,
             shaken: bool, held_at_end: bool) -> tuple[str, str, float | None, str]:
    """(failure mode, phase, time s, reason) of a failed trial: when and how it failed.

    The outcome rule itself looks at the last step only (:func:`judge_trial`); this explains it.
    Modes (:data:`FAILURE_MODES`): ``never_lifted`` (the object never rose ``min_lift`` off the
    support in the hand during the lift, or is held at the end but not that high), ``dropped_lift``
    (it rose, then was lost for good before the lift ended), ``dropped_shake`` (lost for good
    after the lift: ``phase`` names the segment, shake_x/y/z, twist or hold), ``slipped`` (in the
    hand and off the support at the end, but moved beyond ``max_slip`` / ``max_rotation`` in the
    palm: ``phase`` names the segment where it went past for good; an object that slid down out
    of the lift height but is still held is a slip, not a drop).
    "For good": the time is the start of the final run of lost (or beyond-limit) steps.
    """
    dt = line.dt
    lift0, lift1 = line.start("lift"), line.stop("lift")
    if held_at_end:
        trans = np.linalg.norm(pos[lift0:] - pos[lift0], axis=1)
        rot = quat_angle_deg(quat[lift0], quat[lift0:])
        past = (trans >= config.max_slip) | (rot >= config.max_rotation)
        if not past[-1]:  # in the hand, within the slip limits, but not raised min_lift
            return ("never_lifted", "lift", None,
                    f"never lifted: held, but only {1000 * max(gain[-1], 0.0):.0f} mm above "
                    f"its rest at the end ({1000 * config.min_lift:.0f} mm needed)")
        k = lift0 + _run_start(past)
        phase = "lift" if k < lift1 else _segment(k, line, config)
        return ("slipped", phase, k * dt,
                f"the object slipped {1000 * trans[-1]:.0f} mm / {rot[-1]:.0f} deg in the hand "
                f"(limits {1000 * config.max_slip:.0f} mm / {config.max_rotation:.0f} deg), past "
                f"them from {k * dt:.2f} s ({_words(phase)})")
    lost = _lost(sensor, sensordata, gain, config)
    stop = min(lift1, len(lost))
    if not (~lost[lift0:stop]).any():
        on_table = sensor(sensordata[stop - 1], "object_table")[0] > 0
        highest = max(float(gain[lift0:stop].max()), 0.0) if stop > lift0 else 0.0
        where = "on the table" if on_table else "out of the hand"
        return ("never_lifted", "lift", None,
                f"never lifted: it never rose {1000 * config.min_lift:.0f} mm above its rest "
                f"in the hand while the hand rose (it rose {1000 * highest:.0f} mm at "
                f"most and was {where} when the lift ended)")
    k = _run_start(lost)
    when = k * dt
    if k < lift1 or not shaken:
        return ("dropped_lift", "lift", when,
                f"dropped during the lift at {when:.2f} s ({_how(sensor, sensordata, k)})")
    phase = _segment(k, line, config)
    return ("dropped_shake", phase, when,
            f"dropped after the lift, during the {_words(phase)}, at {when:.2f} s "
            f"({_how(sensor, sensordata, k)})")


def _words(phase: str) -> str:
    return f"shake along {phase[6:]}" if phase.startswith("shake_") else phase


def _segment(step: int, line: Timeline, config: ShakeConfig) -> str:
    for name, start, stop in segments(config, line):
        if start <= step < stop:
            return name
    return "hold"


def _how(sensor, sensordata: np.ndarray, k: int) -> str:
    if sensor(sensordata[k], "object_table")[0] > 0:
        return "it fell onto the table"
    if sensor(sensordata[k], "hand_object")[0] <= 0:
        return "the hand lost contact"
    return "it sank below the lift height"
