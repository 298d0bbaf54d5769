"""GRASPA 1.0's stability trajectory as a trial protocol: close, retreat, lift, then four rotations
of the held object, each judged as the benchmark judges it (is the object still in the hand?).

The Panda experiments of GRASPA-test ran the benchmark's grasp server for the Franka Panda
(hsp-iit's ``panda_grasp_server``: ``do_grasp_callback`` and ``evaluate_stability``). After the
gripper closes at the grasp pose the tcp goes back to the pre-grasp pose (``retreat`` = 0.15 m
back along the approach axis), then to the lift pose (the grasp pose ``lift`` = 0.20 m higher,
same orientation), then through the stability waypoints, returning to the centre pose between
them::

    centre, +45 deg about the approach axis, centre, -45 deg, centre,
            +30 deg about the binormal,      centre, -30 deg, centre

The recorded ``GraspStability`` is the fraction of the four rotated waypoints at which the
object was still held (hence its quarters); ``physical_success`` is a lifted object held
through all four. The server turns each waypoint with ``R_centre @ rotation(angle, axis)``,
the axis being the approach (or binormal) vector *in world coordinates*, applied in the hand's
frame: for a vertical approach that is the approach axis itself, otherwise a nearby axis. The
replay turns the hand exactly so (:func:`waypoint_rotation`). The server also first carries
the object to a fixed evaluation point of the robot's workspace; the replay turns it at the
lift pose instead (MoveIt's 0.3 velocity scaling makes that carry a slow translation).

Speeds: the server scales MoveIt's velocity and acceleration limits by 0.3; the Panda's wrist
joints turn at up to 2.61 rad/s, so a rotation here peaks at ``angular_speed`` = 0.75 rad/s and
a translation at ``linear_speed`` = 0.25 m/s, each along a half-cosine profile from rest to
rest; the hand waits ``dwell`` at every waypoint (the server plans each move while standing).

Everything else is graspsim's trial (:class:`graspsim.sim.TrialRunner`): the approach,
close, settle, the same outcome rule with the slip limits opened (GRASPA asks
only whether the object is in the hand) and the same detection of unstable physics.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from graspsim.errors import ConfigError
from graspsim.physical.replay import TCP_DEPTH
from graspsim.physical.setup import HELD_LIMITS
from graspsim.rotations import axis_rotation
from graspsim.sim.rollout import TrialRunner
from graspsim.sim.trajectory import Timeline, smooth_ramp

#: The rotated waypoints in the server's order: (axis, angle sign); ``approach`` turns by
#: ``approach_angle``, ``binormal`` by ``binormal_angle``.
WAYPOINTS = (("approach", 1.0), ("approach", -1.0), ("binormal", 1.0), ("binormal", -1.0))


@dataclasses.dataclass(frozen=True)
class StabilityProtocol:
    """GRASPA's stability trajectory (lengths m, angles deg, speeds m/s and rad/s, times s);
    the defaults are the Panda grasp server's (module docstring)."""

    retreat: float = 0.15
    lift: float = 0.20
    approach_angle: float = 45.0
    binormal_angle: float = 30.0
    linear_speed: float = 0.25
    angular_speed: float = 0.75
    dwell: float = 0.3

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"stability protocol: {f.name} must be a finite number >= 0, "
                                  f"got {value!r}")
        if self.linear_speed <= 0 or self.angular_speed <= 0:
            raise ConfigError("stability protocol: linear_speed and angular_speed must be > 0")

    def move_time(self, distance: float, speed: float) -> float:
        """Seconds of a rest-to-rest half-cosine move of ``distance`` peaking at ``speed``."""
        return math.pi * abs(distance) / (2.0 * speed)

    def runner(self, scene, config) -> StabilityRunner:
        """The runner of this protocol's trials on ``scene`` under ``config`` (a ShakeConfig)."""
        return StabilityRunner(scene, config, self)

    def rotations(self) -> list[tuple[str, float, float, int | None]]:
        """The rotation moves in order: (axis, from deg, to deg, waypoint index reached or
        None for a return to the centre)."""
        moves = []
        for k, (axis, sign) in enumerate(WAYPOINTS):
            angle = sign * (self.approach_angle if axis == "approach" else self.binormal_angle)
            moves += [(axis, 0.0, angle, k), (axis, angle, 0.0, None)]
        return moves


def stability_config(config):
    """``config`` (a ShakeConfig) as the stability protocol runs it: no shake or twist, slip
    limits opened (GRASPA's test is "still held"). The approach is graspsim's (``backoff``
    behind the grasp, 6 cm by default) rather than the server's 15 cm: the same straight line,
    and a recorded pose whose hand lies inside the object is then invalid under both protocols
    alike (its start is in collision), where from 15 cm the servoed hand would be pushed into it."""
    return dataclasses.replace(config, shake_axes=(), shake_cycles=0, twist_cycles=0,
                               **HELD_LIMITS)


@dataclasses.dataclass(frozen=True)
class StabilityTimeline:
    """A trial's :class:`Timeline` (the rotations fill its ``twist`` phase, ``shake`` is empty)
    and the steps at which each rotated waypoint is judged (the end of its dwell)."""

    line: Timeline
    waypoint_steps: tuple[int, ...]
    moves: tuple[tuple[str, float, float, int, int], ...]  # axis, from, to, start, stop


def stability_timeline(config, protocol: StabilityProtocol, dt: float) -> StabilityTimeline:
    """The phases of a stability trial in steps of ``dt``."""
    def steps(seconds: float) -> int:
        return int(round(seconds / dt))

    lift = steps(protocol.move_time(protocol.retreat, protocol.linear_speed)) + steps(
        protocol.move_time(protocol.retreat + protocol.lift, protocol.linear_speed))
    lengths = [("approach", steps(config.approach_time)), ("close", steps(config.close_time)),
               ("settle", steps(config.settle_time)), ("lift", lift), ("shake", 0)]
    phases, step = {}, 0
    for name, n in lengths:
        phases[name] = (step, step + n)
        step += n
    twist0, moves, judged = step, [], []
    for axis, a, b, reached in protocol.rotations():
        n = steps(protocol.move_time(math.radians(b - a), protocol.angular_speed))
        moves.append((axis, a, b, step, step + n))
        step += n + steps(protocol.dwell)
        if reached is not None:
            judged.append(step - 1)
    phases["twist"] = (twist0, step)
    phases["hold"] = (step, step + steps(config.hold_time))
    return StabilityTimeline(Timeline(dt, phases), tuple(judged), tuple(moves))


def waypoint_rotation(centre: np.ndarray, axis: str, angle_deg: float) -> np.ndarray:
    """(3, 3) the hand's orientation at ``angle_deg`` about ``axis`` from ``centre`` (3, 3), as the
    grasp server turns it: ``centre @ rotation(angle, centre's approach (z) or binormal (y)
    column)``, the world vector used as an axis of the hand's frame."""
    column = centre[:, 2] if axis == "approach" else centre[:, 1]
    return centre @ axis_rotation(column / np.linalg.norm(column), np.deg2rad(angle_deg))


def stability_trajectory(palm_pose: np.ndarray, config, protocol: StabilityProtocol,
                         timeline: StabilityTimeline) -> np.ndarray:
    """(T, 4, 4) the palm's commanded world pose at every step of a stability trial.

    The tcp (``TCP_DEPTH`` in front of the palm face) follows the server's path: the approach
    from ``backoff`` behind the grasp, still while closing and settling, back ``retreat`` along
    the approach, up to the lift pose, then the rotations about the tcp."""
    line = timeline.line
    T = line.steps
    to_tcp = np.eye(4)
    to_tcp[2, 3] = TCP_DEPTH
    tcp0 = np.asarray(palm_pose, dtype=float) @ to_tcp
    centre = tcp0[:3, :3]
    approach = centre[:, 2]
    position = np.repeat(tcp0[:3, 3][None], T, axis=0)
    rotation = np.repeat(centre[None], T, axis=0)
    a0, a1 = line.phases["approach"]
    position[:a0] -= config.backoff * approach
    position[a0:a1] -= config.backoff * approach * (1.0 - smooth_ramp(a1 - a0))[:, None]
    l0, l1 = line.phases["lift"]
    split = l0 + int(round(protocol.move_time(protocol.retreat, protocol.linear_speed) / line.dt))
    retreated = tcp0[:3, 3] - protocol.retreat * approach
    lifted = tcp0[:3, 3] + np.array([0.0, 0.0, protocol.lift])
    position[l0:split] += (retreated - tcp0[:3, 3]) * smooth_ramp(split - l0)[:, None]
    position[split:l1] = retreated + (lifted - retreated) * smooth_ramp(l1 - split)[:, None]
    position[l1:] = lifted
    ends = [m[3] for m in timeline.moves[1:]] + [line.stop("twist")]
    for (axis, a, b, start, stop), until in zip(timeline.moves, ends, strict=True):
        angles = np.concatenate([a + (b - a) * smooth_ramp(stop - start),
                                 np.full(until - stop, b)])  # the move, then its dwell
        column = centre[:, 2] if axis == "approach" else centre[:, 1]
        rotation[start:until] = centre @ axis_rotation(column / np.linalg.norm(column),
                                                       np.deg2rad(angles))
    poses = np.zeros((T, 4, 4))
    poses[:, 3, 3] = 1.0
    poses[:, :3, :3] = rotation
    poses[:, :3, 3] = position - TCP_DEPTH * rotation[:, :, 2]  # back to the palm face
    return poses


class StabilityRunner(TrialRunner):
    """A :class:`TrialRunner` whose trials follow GRASPA's stability trajectory."""

    def __init__(self, scene, config, protocol: StabilityProtocol | None = None):
        config = stability_config(config)
        super().__init__(scene, config)
        self.protocol = protocol or StabilityProtocol()
        self.timeline = stability_timeline(config, self.protocol, scene.model.opt.timestep)
        self.line = self.timeline.line

    def palm_poses(self, pose: np.ndarray, shake_phases) -> np.ndarray:
        """The stability trajectory from the palm's grasp pose (the shake phases are unused)."""
        return stability_trajectory(pose, self.config, self.protocol, self.timeline)

    def stability(self, outcome) -> float | None:
        """:func:`stability_score` of one of this runner's trial outcomes."""
        return stability_score(outcome, self.timeline)


def stability_score(outcome, timeline: StabilityTimeline) -> float | None:
    """The fraction of the rotated waypoints at which ``outcome``'s object was still held
    (GRASPA's ``GraspStability``, judged at the end of each waypoint's dwell); None for an
    invalid or unstable trial. A failure's ``failure_time`` is when the object was lost for
    good; one never lifted or dropped during the lift scores 0, one still in the hand 1."""
    if not outcome.valid:
        return None
    if outcome.success or outcome.failure_mode == "slipped":  # still in the hand
        return 1.0
    if outcome.failure_time is None or outcome.failure_mode != "dropped_shake":
        return 0.0
    lost = int(round(outcome.failure_time / timeline.line.dt))
    return sum(step < lost for step in timeline.waypoint_steps) / len(timeline.waypoint_steps)
