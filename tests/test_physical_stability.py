"""GRASPA's stability trajectory: its timeline, the hand's path checked against hand-solved
poses, the stability score of outcomes, and a box replayed through it in real MuJoCo."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from graspsim.errors import ConfigError
from graspsim.physical.replay import TCP_DEPTH, build_object, palm_from_tcp, pose_matrix, replay
from graspsim.physical.stability import (
    StabilityProtocol,
    stability_config,
    stability_score,
    stability_timeline,
    stability_trajectory,
)
from graspsim.rotations import axis_rotation
from graspsim.sim import ShakeConfig
from graspsim.sim.outcome import TrialOutcome

DT = 0.002
# hand z (approach) = world -z, hand y (closing) = world x, hand x = world y
DOWN = (0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0)


def _setup():
    protocol = StabilityProtocol()
    config = stability_config(ShakeConfig())
    timeline = stability_timeline(config, protocol, DT)
    tcp = pose_matrix([0.1, -0.2, 0.05], DOWN)
    poses = stability_trajectory(palm_from_tcp(tcp), config, protocol, timeline)
    tcp_path = poses @ np.linalg.inv(palm_from_tcp(np.eye(4)))
    return protocol, config, timeline, tcp, tcp_path


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1)))


def test_the_timeline_holds_eight_rotation_moves_and_four_judged_waypoints():
    protocol, config, timeline, _, _ = _setup()
    line = timeline.line
    assert line.phases["shake"][0] == line.phases["shake"][1]  # no shake in this protocol
    assert [m[:3] for m in timeline.moves] == [
        ("approach", 0.0, 45.0), ("approach", 45.0, 0.0), ("approach", 0.0, -45.0),
        ("approach", -45.0, 0.0), ("binormal", 0.0, 30.0), ("binormal", 30.0, 0.0),
        ("binormal", 0.0, -30.0), ("binormal", -30.0, 0.0)]
    # a 45 deg half-cosine move peaking at 0.75 rad/s lasts pi * 0.785 / 1.5 = 1.645 s
    start, stop = timeline.moves[0][3:]
    assert (stop - start) * DT == pytest.approx(math.pi * math.radians(45) / 1.5, abs=DT)
    dwell = round(protocol.dwell / DT)
    assert timeline.waypoint_steps[0] == stop + dwell - 1
    assert len(timeline.waypoint_steps) == 4
    assert line.phases["twist"][0] <= timeline.waypoint_steps[0]
    assert timeline.waypoint_steps[-1] < line.phases["twist"][1]
    assert config.max_rotation == 180.0 and config.backoff == ShakeConfig().backoff


def test_the_tcp_retreats_lifts_and_turns_in_place_as_the_grasp_server_moves_it():
    protocol, _, timeline, tcp, path = _setup()
    line = timeline.line
    grasp_tcp = tcp[:3, 3]
    assert np.allclose(path[line.stop("settle") - 1, :3, 3], grasp_tcp)
    # the approach comes down from graspsim's backoff above
    assert np.allclose(path[0, :3, 3], grasp_tcp + [0, 0, ShakeConfig().backoff])
    split = line.start("lift") + round(math.pi * 0.15 / (2 * 0.25) / DT)
    assert np.allclose(path[split - 1, :3, 3], grasp_tcp + [0, 0, 0.15], atol=1e-6)
    lifted = grasp_tcp + [0, 0, 0.20]
    assert np.allclose(path[line.stop("lift") - 1, :3, 3], lifted)
    # every rotation turns about the tcp: it stays at the lift pose
    assert np.allclose(path[line.stop("lift"):, :3, 3], lifted)
    # at the first waypoint the hand has turned 45 deg about the world's -z taken in the hand's
    # frame, which for this vertical approach is the hand's own +z: R0 @ rot(z_hand, -45 deg)
    k = timeline.waypoint_steps[0]
    expected = tcp[:3, :3] @ axis_rotation(np.array([0.0, 0.0, 1.0]), math.radians(-45))
    assert np.allclose(path[k, :3, :3], expected, atol=1e-9)
    assert np.allclose(path[k, :3, 2], tcp[:3, 2])  # the approach axis did not move
    # at the third the hand turned 30 deg about an axis in its x-y plane
    k3 = timeline.waypoint_steps[2]
    assert _angle(path[k3, :3, :3], tcp[:3, :3]) == pytest.approx(30.0, abs=1e-6)
    assert path[k3, 2, 2] == pytest.approx(-math.cos(math.radians(30)), abs=1e-9)
    assert np.allclose(path[-1, :3, :3], tcp[:3, :3])  # back at the centre to hold
    # no move turns faster than the protocol's angular speed (1% for whole steps), none jumps
    steps = [_angle(a, b) for a, b in zip(path[:-1, :3, :3], path[1:, :3, :3], strict=True)]
    assert math.radians(max(steps)) / DT <= protocol.angular_speed * 1.01
    moves = np.linalg.norm(np.diff(path[:, :3, 3], axis=0), axis=1)
    assert moves.max() / DT <= protocol.linear_speed * 1.01


def test_the_palm_stays_behind_the_tcp_along_the_approach():
    _, _, timeline, _, path = _setup()
    config = stability_config(ShakeConfig())
    palm = stability_trajectory(palm_from_tcp(pose_matrix([0.1, -0.2, 0.05], DOWN)), config,
                                StabilityProtocol(), timeline)
    back = path[:, :3, 3] - TCP_DEPTH * path[:, :3, 2]
    assert np.allclose(palm[:, :3, 3], back)


def test_the_stability_score_counts_the_waypoints_held_before_the_loss():
    _, _, timeline, _, _ = _setup()
    second, third = timeline.waypoint_steps[1], timeline.waypoint_steps[2]
    dropped = TrialOutcome("failure", failure_mode="dropped_shake", failure_phase="twist",
                           failure_time=(second + third) / 2 * DT)
    assert stability_score(dropped, timeline) == 0.5
    assert stability_score(TrialOutcome("success"), timeline) == 1.0
    never = TrialOutcome("failure", failure_mode="never_lifted", failure_phase="lift")
    assert stability_score(never, timeline) == 0.0
    assert stability_score(TrialOutcome("unstable", "NaN"), timeline) is None


def test_a_protocol_with_a_bad_value_is_refused_by_name():
    with pytest.raises(ConfigError, match="angular_speed"):
        StabilityProtocol(angular_speed=0.0)
    with pytest.raises(ConfigError, match="dwell"):
        StabilityProtocol(dwell=float("nan"))


def test_a_box_pinched_from_above_is_held_at_every_waypoint(tmp_path, user_objects):
    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
    row = {"trial_id": "pinch", "object": "box_stab", "mesh": str(mesh), "mass": 0.1,
           "object_pos": [0.0, 0.0, 0.045], "object_quat": [1.0, 0.0, 0.0, 0.0],
           "hand_frame": "tcp", "hand_pos": [0.0, 0.0, 0.07], "hand_quat": list(DOWN)}
    model = build_object(row["object"], row["mesh"], row["mass"])
    held = replay(row, ShakeConfig(), 2, 0, model=model, scored=False,
                  protocol=StabilityProtocol())
    assert held["sim_statuses"] == ["success", "success"] and held["sim_stability"] == 1.0
    # 20 cm beside the box the hand closes on nothing: never lifted, stability 0
    missed = replay({**row, "hand_pos": [0.0, 0.2, 0.07]}, ShakeConfig(), 1, 0, model=model,
                    scored=False, protocol=StabilityProtocol())
    assert missed["sim_label"] is False and missed["sim_stability"] == 0.0
