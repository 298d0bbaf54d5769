"""A physical setup's replay settings: which setup a table gets, the camera-robot error read from
hand-written calibration files, and the earlier fitted offset (and the candidates' pad bound
and camera noise) against GRASPA-test's own files
(``$GRASPSIM_PHYSICAL_DIR`` or ``/work/shared/physical``; skipped where they are absent)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from graspsim.errors import GraspsimError
from graspsim.physical.setup import (
    GRASPA_PANDA,
    GRASPA_PANDA_FITTED,
    PLAIN,
    camera_error,
    setup_for,
)
from graspsim.sim import ShakeConfig


def test_graspa_tables_get_the_panda_setup_and_other_tables_none():
    assert setup_for([{"source": "graspa"}, {"source": "graspa"}]) is GRASPA_PANDA
    assert setup_for([{"source": "graspa"}, {"source": "csv"}]) is PLAIN
    assert setup_for([{"source": "graspa"}], "none") is PLAIN
    with pytest.raises(GraspsimError, match="unknown replay setup 'lab'"):
        setup_for([], "lab")


def _scene(path: Path, poses: list[np.ndarray]) -> None:
    objects = []
    for i, m in enumerate(poses):
        rows = "".join(f'<row{r + 1} ' + " ".join(f'c{j + 1}="{float(m[r, j])}"'
                                                  for j in range(4)) + "/>" for r in range(4))
        objects.append(f'<ManipulationObject name="Reachable_frame{i:02d}"><GlobalPose>'
                       f'<Transform><Matrix4x4>{rows}</Matrix4x4></Transform></GlobalPose>'
                       '</ManipulationObject>')
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('<Scene name="Set">' + "".join(objects) + "</Scene>")


def test_the_camera_error_pairs_each_output_with_its_pose_set(tmp_path):
    setup = tmp_path / "experiment_data" / "panda" / "panda-test"
    flat = np.diag([1.0, -1.0, -1.0, 1.0])  # facing down
    turned = np.array([[0.0, 1, 0, 0], [1, 0, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]])  # 90 deg off
    reached = []
    for x in (0.0, 100.0, 200.0):
        m = flat.copy()
        m[:3, 3] = [x, 50.0, 140.0]
        reached.append(m)
    _scene(setup / "reaching_test" / "reached_poses1.xml", reached)
    other = [turned.copy() for _ in reached]
    _scene(setup / "reaching_test" / "reached_poses2.xml", other)
    # the camera sees each pose 2 mm further along x and 10 mm lower, +-1 mm in y
    seen = []
    for k, m in enumerate(reached):
        s = m.copy()
        s[:3, 3] += [2.0, (-1.0) ** k, -10.0]
        seen.append(s)
    _scene(setup / "camera_calibration" / "cam_calibration_test_output.xml", seen)
    _scene(setup / "camera_calibration" / "cam_calibration_test_output1.xml", seen)  # a copy
    error = camera_error(tmp_path)
    assert error["pairs"] == [("cam_calibration_test_output.xml", "reached_poses1.xml")]
    assert error["n"] == 3
    assert error["mean"] == pytest.approx([0.002, 1 / 3 / 1000, -0.010])
    assert error["mean_angle_deg"] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(GraspsimError, match="no experiment_data/panda"):
        camera_error(tmp_path / "nothing")


def test_the_shipped_panda_setup_is_physical_and_fits_nothing_to_outcomes():
    """20 N (the grasp server's command), the approach stopped where it meets the board or the
    object, labelled at one half; no offset (the fitted one put fingers into the board)."""
    assert GRASPA_PANDA.grip_force == 20.0 and GRASPA_PANDA.pose_offset == (0.0, 0.0, 0.0)
    assert GRASPA_PANDA.board_stop and GRASPA_PANDA.palm_stop
    assert GRASPA_PANDA.pad_move_bound == 0.0 and GRASPA_PANDA.reflex == 0.0
    assert GRASPA_PANDA.label_threshold == 0.5 and GRASPA_PANDA.pose_noise is None
    assert GRASPA_PANDA.protocol == "shake" and PLAIN.protocol == "graspa"
    # judged as GRASPA judged its own trials: still held at the end, however far it slid
    assert GRASPA_PANDA.still_held and not PLAIN.still_held
    assert GRASPA_PANDA.shake_config(ShakeConfig()).max_slip == 1.0
    with pytest.raises(GraspsimError, match="protocol 'wobble'"):
        PLAIN.overridden(protocol="wobble")
    assert setup_for([], "graspa-panda-fitted") is GRASPA_PANDA_FITTED


def test_the_panda_setup_offset_is_graspa_tests_own_camera_error():
    root = Path(os.environ.get("GRASPSIM_PHYSICAL_DIR", "/work/shared/physical")) / "graspa"
    if not (root / "results").is_dir():
        pytest.skip(f"GRASPA's physical trials are not at {root} (set GRASPSIM_PHYSICAL_DIR)")
    error = camera_error(root / "results")
    assert error["n"] == 48 and len(error["pairs"]) == 3
    assert np.allclose(error["mean"], GRASPA_PANDA_FITTED.pose_offset, atol=1e-6)
    assert error["mean_angle_deg"] == pytest.approx(2.28, abs=0.01)
    assert float(np.sqrt(np.mean(np.square(error["sd"])))) == pytest.approx(0.0076, abs=1e-4)
    # the pad-move bound is twice that spread (graspsim.physical.clearance)
    assert GRASPA_PANDA_FITTED.pad_move_bound == pytest.approx(
        2 * float(np.sqrt(np.mean(np.square(error["sd"])))), abs=1e-4)
    assert PLAIN.pad_move_bound == 0.0


def test_a_setup_travels_whole_and_checks_its_values():
    from graspsim.errors import GraspsimError
    from graspsim.physical.setup import GRASPA_PANDA, PLAIN, ReplaySetup, setup_for
    from graspsim.sim import ShakeConfig

    graspa = [{"source": "graspa"}]
    assert setup_for(graspa) is GRASPA_PANDA and setup_for([{"source": "csv"}]) is PLAIN
    moved = setup_for(graspa, "auto", grip_force=35.0, board_stop=None, pose_noise=0.005)
    assert moved.name == GRASPA_PANDA.name and moved.grip_force == 35.0
    assert moved.board_stop == GRASPA_PANDA.board_stop  # None keeps the setup's
    config = moved.shake_config(ShakeConfig())
    assert config.pose_noise == 0.005 and config.angle_noise == ShakeConfig().angle_noise
    assert PLAIN.shake_config(ShakeConfig()) == ShakeConfig()
    row = {"hand_pos": [0.0, 0.1, 0.2]}
    assert ReplaySetup("o", (0.01, 0.0, -0.02)).offset(row)["hand_pos"] == \
        pytest.approx([0.01, 0.1, 0.18])
    assert PLAIN.offset(row) is row
    assert setup_for(graspa, moved) == moved  # a setup is taken as it is
    for bad, match in (({"grip_force": -1.0}, "grip_force must be a positive"),
                       ({"pad_move_bound": float("nan")}, "pad_move_bound must be a finite"),
                       ({"pose_offset": (0.0, 1.0)}, "pose_offset must be three"),
                       ({"angle_noise": -2.0}, "angle_noise must be a finite number"),
                       ({"wobble": 1.0}, "unknown replay setting")):
        with pytest.raises(GraspsimError, match=match):
            PLAIN.overridden(**bad)
    assert moved.to_dict()["pose_offset"] == list(GRASPA_PANDA.pose_offset)
    assert moved.shake_config(ShakeConfig()).success_threshold == 0.5  # the label travels too


def test_the_compliant_wrist_deflects_as_its_stiffness_says():
    # hand-solved: a steady 3 N on the palm moves a 3000 N/m wrist F/k = 1.0 mm, graspsim's
    # 20,000 N/m servo 0.15 mm; the hand's weight is compensated, so it does not sag
    import mujoco

    from graspsim.physical.replay import PANDA_IMPEDANCE, compliant_wrist
    from graspsim.physical.setup import GRASPA_PANDA
    from graspsim.sim import shake_scene

    scene = shake_scene("soda_can", hand="parallel_jaw")
    moved = {}
    for compliant in (False, True):
        model = scene.model_copy()
        pose = np.eye(4)
        pose[:3, 3] = (0.3, 0.3, 0.5)  # in the air, far from the can
        scene.bind_hand(model).set_mount(pose)
        if compliant:
            damping = compliant_wrist(model)
            assert damping == pytest.approx(2 * np.sqrt(PANDA_IMPEDANCE[0] * 0.76))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        palm = model.body("parallel_jaw/palm").id
        start = data.xpos[palm].copy()
        data.xfrc_applied[palm, :3] = (3.0, 0.0, 0.0)
        for _ in range(1000):  # 2 s: the servo settles in a few 0.016 s time constants
            mujoco.mj_step(model, data)
        moved[compliant] = data.xpos[palm] - start
    assert moved[True][0] == pytest.approx(3.0 / PANDA_IMPEDANCE[0], rel=0.02)
    assert moved[False][0] == pytest.approx(3.0 / 20000.0, rel=0.02)
    assert abs(moved[True][2]) < 1e-5  # no sag
    assert GRASPA_PANDA.wrist_impedance is False  # a candidate, not (yet) the default
    assert GRASPA_PANDA.overridden(wrist_impedance=True).wrist_impedance is True
