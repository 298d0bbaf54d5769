"""The GRASPA candidates' experiment (experiments/graspa_candidates.py): the physical-consistency
rejection, the single-execution label and the candidates' settings, on hand-made rows (the
replays themselves are tested in test_physical_*.py)."""

from __future__ import annotations

import importlib.util

import pytest

from graspsim.paths import EXPERIMENTS_DIR

_SPEC = importlib.util.spec_from_file_location(
    "graspa_candidates", EXPERIMENTS_DIR / "graspa_candidates.py")
candidates = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(candidates)


def _rows(n_lifted: int, n_bad: int, depth: float = 0.012) -> list[dict]:
    rows = [{"trial_id": f"g{i}", "grasped": True, "impossible_nominal": i < n_bad,
             "board_depth": depth if i < n_bad else 0.0, "palm_depth": 0.0,
             "sim_success_rate": 0.25 * (i % 5)} for i in range(n_lifted)]
    rows.append({"trial_id": "dropped", "grasped": False, "impossible_nominal": True,
                 "board_depth": 0.03, "palm_depth": 0.0, "sim_success_rate": 0.0})
    return rows


def test_a_candidate_with_fingers_in_the_board_on_lifted_grasps_is_rejected():
    assert candidates.rejection(_rows(200, 2)) is None  # 1% of 200: allowed
    why = candidates.rejection(_rows(200, 3))
    assert why.startswith("3 of the 200 grasps the robot lifted") and "12.0 mm" in why
    # a grasp the robot did not lift may have had its fingers anywhere
    assert candidates.rejection(_rows(100, 0)) is None


def test_the_single_execution_label_is_the_rate_at_one_half():
    rows = _rows(5, 0) + [{"trial_id": "unreplayed", "sim_success_rate": None}]
    relabelled = candidates.relabelled(rows, 0.5)
    assert [r["sim_label"] for r in relabelled] == [False, False, True, True, True, False,
                                                    None]
    assert candidates.relabelled(rows, None) is rows


def test_the_candidates_are_physical_settings_with_their_corrections_counted():
    c = candidates.CANDIDATES
    assert c["recorded"]["complexity"] == 0 and c["recorded"]["grip_force"] is None
    assert c["commanded"]["grip_force"] == 20.0 and c["commanded_stop"]["board_stop"]
    # the earlier shipped setup, kept as it was for the record
    assert c["fitted"]["pose_offset"] == pytest.approx([0.000478, -0.011035, -0.010944])
    assert c["fitted"]["pad_move_bound"] == 0.0152
    setup = candidates.setup_of(c["commanded_stop_camera"])
    assert setup.board_stop and setup.pose_noise == 0.0076 and setup.angle_noise == 2.3


def test_consistency_comes_first_relative_to_the_most_consistent_candidate():
    rows = _rows(200, 3)
    assert candidates.consistency(rows) == {"grasps": 201, "impossible": 4, "lifted": 200,
                                            "impossible_lifted": 3, "impossible_trials": 0}
    assert candidates.rejection(rows, fewest=3) is None
    assert candidates.rejection(rows, fewest=2).startswith("3 of the 200 grasps")


def test_every_candidate_is_named_under_each_protocol_and_judged_held_only_under_held():
    assert candidates.split_name("commanded_stop") == ("commanded_stop", "graspa")
    assert candidates.split_name("commanded_stop/held") == ("commanded_stop", "held")
    assert candidates.split_name("recorded_stop/shake") == ("recorded_stop", "shake")
    for bad in ("commanded_stop/wobble", "nothing/held"):
        with pytest.raises(KeyError, match="no candidate"):
            candidates.split_name(bad)
    # issue 37's uncalibrated replay: the recorded poses and 70 N, the approach stopped
    stop = candidates.CANDIDATES["recorded_stop"]
    assert stop["complexity"] == 1 and stop["grip_force"] is None and stop["board_stop"]
    assert candidates.setup_of(stop, held=True).still_held
    assert not candidates.setup_of(stop).still_held
