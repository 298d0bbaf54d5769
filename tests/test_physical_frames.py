"""The frame-convention check of physical trials (graspsim.physical.frames).

Synthetic trials (a box on the board, the Panda hand posed over it) always run; the check of
GRASPA's real grasps reads ``$GRASPSIM_PHYSICAL_DIR`` or ``/work/shared/physical`` and is
skipped where it is absent (a clean clone).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from graspsim.physical import PhysicalTrialError, board_check, convention_report, read_graspa
from graspsim.physical.frames import (
    CONVENTIONS,
    TCP_OFFSET,
    _crossings,
    hand_checks,
    hand_root_pose,
)
from graspsim.rotations import mat_to_quat, quat_to_mat

#: The hand's approach straight down (180 degrees about x): its y is the world's -y.
DOWN = np.diag([1.0, -1.0, -1.0])


def _rot_z(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


@pytest.fixture
def box(tmp_path) -> str:
    """A 60 x 40 x 30 mm box mesh, centred on its frame's origin."""
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.06, 0.04, 0.03)).export(path)
    return str(path)


def _row(mesh: str, hand_pos, hand_rot, grasped: bool = True, k: int = 0, **changes) -> dict:
    row = {"trial_id": f"t/{k}", "source": "csv", "setup": "s", "layout": "l", "object": "box",
           "mesh": mesh, "mass": 0.1, "object_pos": [0.1, 0.2, 0.015],
           "object_quat": [1.0, 0.0, 0.0, 0.0], "hand": "parallel_jaw", "hand_frame": "tcp",
           "hand_pos": list(hand_pos), "hand_quat": mat_to_quat(hand_rot).tolist(),
           "trials": 1, "grasped": grasped, "stability": 1.0 if grasped else 0.0,
           "stability_waypoints": None, "physical_success": grasped}
    row.update(changes)
    return row


def _tcp_rows(mesh: str) -> list[dict]:
    """The tcp at the box's centre, approach down, the closing axis across the box's 40 mm
    (yaw 0 and 180) or tilted a little; one of them not grasped."""
    return [_row(mesh, (0.1, 0.2, 0.015), _rot_z(yaw) @ DOWN, grasped=k != 3, k=k)
            for k, yaw in enumerate((0, 180, 8, -8))]


def test_hand_root_pose_of_each_convention(box):
    row = _row(box, (0.1, 0.2, 0.015), DOWN)
    tcp = hand_root_pose(row, "tcp")
    np.testing.assert_allclose(tcp[:3, 3], [0.1, 0.2, 0.015 + TCP_OFFSET])  # root above
    np.testing.assert_allclose(tcp[:3, :3], DOWN, atol=1e-12)
    np.testing.assert_allclose(hand_root_pose(row, "root")[:3, 3], [0.1, 0.2, 0.015])
    flipped = hand_root_pose(row, "tcp_flipped")
    np.testing.assert_allclose(flipped[:3, 3], [0.1, 0.2, 0.015 - TCP_OFFSET], atol=1e-12)
    np.testing.assert_allclose(flipped[:3, 2], [0, 0, 1], atol=1e-12)  # approach up
    across = hand_root_pose(row, "tcp_closing_x")
    np.testing.assert_allclose(np.abs(across[:3, 1]), [1, 0, 0], atol=1e-12)
    # Simox's convention: the stored pose is the object in the tcp frame
    obj = np.eye(4)
    obj[:3, 3] = row["object_pos"]
    tcp_pose = np.eye(4)
    tcp_pose[:3, :3], tcp_pose[:3, 3] = DOWN, row["hand_pos"]
    stored = np.linalg.inv(tcp_pose) @ obj
    simox = _row(box, stored[:3, 3], stored[:3, :3])
    np.testing.assert_allclose(hand_root_pose(simox, "object_in_tcp"), tcp, atol=1e-12)
    with pytest.raises(PhysicalTrialError, match="unknown frame convention 'palm'"):
        hand_root_pose(row, "palm")
    assert set(CONVENTIONS) >= {"tcp", "root", "tcp_flipped"}


def test_hand_checks_tell_the_readings_apart(box):
    row = _row(box, (0.1, 0.2, 0.015), DOWN)
    tcp = hand_checks(row, "tcp")
    assert tcp["between"] and not tcp["pad_in_board"] and not tcp["hand_in_board"]
    assert not tcp["pad_in_object"] and tcp["lowest_pad_z"] > 0
    root = hand_checks(row, "root")  # the pads 94-112 mm beyond a root at the box's centre
    assert not root["between"] and root["pad_in_board"]
    flipped = hand_checks(row, "tcp_flipped")
    assert flipped["between"] and flipped["hand_in_board"]
    # across the box's 60 mm the open pads (80 mm apart) still straddle it; shifted 10 cm away
    # the object is between no fingers
    assert hand_checks(row, "tcp_closing_x")["between"]
    away = _row(box, (0.2, 0.2, 0.015), DOWN)
    assert not any(hand_checks(away, name)["between"] for name in CONVENTIONS)


def test_a_pad_inside_the_object_is_found(tmp_path):
    wide = tmp_path / "wide.stl"  # 100 mm along the closing axis: wider than the open hand
    trimesh.creation.box(extents=(0.06, 0.10, 0.03)).export(wide)
    checks = hand_checks(_row(str(wide), (0.1, 0.2, 0.015), DOWN), "tcp")
    assert checks["pad_in_object"] and checks["between"] and not checks["clear"]
    turned = hand_checks(_row(str(wide), (0.1, 0.2, 0.015), _rot_z(90) @ DOWN), "tcp")
    assert not turned["pad_in_object"] and turned["clear"]  # across its 60 mm


def test_closing_segments_cross_a_triangle_once():
    triangle = np.array([[[-0.01, 0.01, 0.09], [0.02, 0.01, 0.09], [0.0, 0.01, 0.12]]])
    lines = np.array([(0.0, 0.1), (0.05, 0.1)])
    inside, outside = _crossings(triangle, lines)
    np.testing.assert_allclose(inside, [0.01])
    assert outside.size == 0


def test_convention_report_chooses_the_reading_the_poses_follow(box):
    rows = _tcp_rows(box) + [_row(box, (0.1, 0.2, 0.015), DOWN, k=9, hand="barrett")]
    report = convention_report(rows)
    assert report["checked"] == 4 and report["skipped"] == 1 and report["grasped"] == 3
    assert report["chosen"] == "tcp" and report["agrees"] and report["claimed"] == ["tcp"]
    tcp, root = report["conventions"]["tcp"], report["conventions"]["root"]
    assert tcp["between_grasped"] == 1.0 and tcp["hand_in_board"] == 0.0
    assert tcp["clear_grasped"] == 1.0 and tcp["between_not_grasped"] == 1.0
    assert root["between_grasped"] == 0.0 and root["pad_in_board"] == 1.0
    # tcp_flipped has the object between the fingers too, but drives the hand into the board
    assert report["conventions"]["tcp_flipped"]["between_grasped"] == 1.0
    assert report["conventions"]["tcp_flipped"]["hand_in_board"] == 1.0
    assert report["board"]["z_up"] and abs(report["board"]["max_abs_min_z"]) < 1e-9
    # the same grasps stored as hand-root poses, still claiming tcp: the check says root
    as_root = []
    for row in _tcp_rows(box):
        rot = quat_to_mat(row["hand_quat"])
        as_root.append({**row, "hand_pos": list(np.array(row["hand_pos"]) - TCP_OFFSET
                                                * rot[:, 2])})
    report = convention_report(as_root)
    assert report["chosen"] == "root" and not report["agrees"]
    assert report["conventions"]["tcp"]["between_grasped"] == 0.0


def test_board_check_finds_a_sunk_object(box):
    rows = _tcp_rows(box)
    assert board_check(rows)["z_up"] and len(board_check(rows)["objects"]) == 1
    sunk = [{**r, "object_pos": [0.1, 0.2, 0.0]} for r in rows]
    check = board_check(sunk)
    assert not check["z_up"] and check["min_z_range"][0] == pytest.approx(-0.015)


# -- GRASPA's real grasps ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def real_report():
    root = Path(os.environ.get("GRASPSIM_PHYSICAL_DIR", "/work/shared/physical")) / "graspa"
    if not (root / "benchmark").is_dir() or not (root / "results").is_dir():
        pytest.skip(f"GRASPA's physical trials are not at {root} (set GRASPSIM_PHYSICAL_DIR to "
                    "the folder holding graspa/benchmark and graspa/results)")
    rows, _ = read_graspa(root / "benchmark", root / "results" / "experiment_data" / "panda")
    return convention_report(rows)


def test_graspa_board_frame_is_z_up_with_the_surface_at_zero(real_report):
    board = real_report["board"]
    assert board["z_up"] and len(board["objects"]) == 12  # 5 + 7 objects on layouts 0 and 1
    assert board["max_abs_min_z"] < 0.004  # every object rests within 4 mm of z = 0
    assert all(e["max_z"] > 0.025 for e in board["objects"])


def test_graspa_poses_place_the_tcp(real_report):
    shares = real_report["conventions"]
    assert real_report["chosen"] == "tcp" and real_report["agrees"]
    assert real_report["checked"] == 335 and real_report["grasped"] == 248
    assert shares["tcp"]["between_grasped"] > 0.95 and shares["tcp"]["hand_in_board"] == 0.0
    assert shares["tcp"]["clear_grasped"] > 0.9 and shares["tcp"]["pad_in_object"] < 0.15
    assert shares["root"]["between_grasped"] < 0.2 and shares["root"]["hand_in_board"] > 0.4
    assert shares["tcp_flipped"]["hand_in_board"] > 0.5  # between, but through the board
    # turned 90 degrees the pads start inside the long objects, which then fill the gap too
    assert shares["tcp_closing_x"]["pad_in_object"] > 0.5
    assert shares["tcp_closing_x"]["clear_grasped"] < 0.5
    assert shares["object_in_tcp"]["clear_grasped"] < 0.05
