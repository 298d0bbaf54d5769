"""A trial's outcome and diagnostics, read from the per-step sensor record of a rollout.

The rule (also in :class:`graspsim.sim.config.ShakeConfig`): success when, at the last step, the
object is off the table (no object-table contact, raised >= ``min_lift`` above its resting
height), at least one hand link touches it, and its pose in the palm frame has moved less than
``max_slip`` and ``max_rotation`` since the lift began. Unstable physics (NaN, a MuJoCo warning, a
reset of simulated time, an object flung faster than ``max_object_speed``) gives ``unstable``,
never a success or a failure.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspsim.sim.config import ShakeConfig
from graspsim.sim.trajectory import Timeline

STATUSES = ("success", "failure", "unstable", "invalid")


@dataclasses.dataclass
class TrialOutcome:
    """One trial. ``status`` is one of success, failure, unstable, invalid; ``reason`` says why
    for all but success. Slips are (translation m, rotation deg) of the object in the palm frame
    over each phase; ``contacts_end`` names the hand links touching the object at the end;
    ``deepest_penetration`` is metres (>= 0) over the whole trial; ``tracking_error`` the
    largest distance (m) between commanded and actual palm position while shaking. A trial
    whose object is on the table or out of the hand when the lift ends is not shaken (it has
    failed for good): its ``slip_shake`` and ``tracking_error`` are None and
    ``simulated_seconds`` says where it stopped. Invalid and unstable trials carry None slips."""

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

    @property
    def valid(self) -> bool:
        return self.status in ("success", "failure")

    @property
    def success(self) -> bool:
        return self.status == "success"

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        for key in ("slip_close", "slip_lift", "slip_shake", "slip_total"):
            out[key] = None if out[key] is None else [float(v) for v in out[key]]
        return out


def _quat_angle_deg(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Angle (deg) of the rotation between unit quaternions (..., 4)."""
    dot = np.clip(np.abs(np.sum(q0 * q1, axis=-1)), 0.0, 1.0)
    return np.rad2deg(2.0 * np.arccos(dot))


def _slip(pos: np.ndarray, quat: np.ndarray, a: int, b: int) -> tuple[float, float]:
    return (float(np.linalg.norm(pos[b] - pos[a])), float(_quat_angle_deg(quat[a], quat[b])))


def evaluate(sensor, state_time: np.ndarray, sensordata: np.ndarray, palm_commands: np.ndarray,
             rest_height: float, line: Timeline, config: ShakeConfig,
             warnings: dict[str, int], link_names: tuple[str, ...]) -> TrialOutcome:
    """Outcome of one trial.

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
    if on_table or gain < config.min_lift:
        outcome.reason = "the object is not off the table" + (
            " (it stayed or fell on the table)" if on_table else "")
    elif not touching:
        outcome.reason = "the hand no longer touches the object (dropped)"
    elif total[0] >= config.max_slip or total[1] >= config.max_rotation:
        outcome.reason = (f"the object slipped {1000 * total[0]:.0f} mm / {total[1]:.0f} deg in "
                          f"the hand (limits {1000 * config.max_slip:.0f} mm / "
                          f"{config.max_rotation:.0f} deg)")
    else:
        outcome.status = "success"
    return outcome
