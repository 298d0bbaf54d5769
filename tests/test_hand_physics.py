"""The Barrett model's physics: coupled closing with breakaway, spread, fingertip force, wrist."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from graspsim.assets import hand_measure
from graspsim.assets.hand import (
    BARRETT_XML,
    COUPLING_RATIO,
    FINGER_CLOSE,
    FINGERTIP_FORCE_N,
    BarrettHand,
)


def test_free_closing_reaches_the_limits_in_about_a_second_at_one_third():
    run = hand_measure.free_closing(duration=1.6)
    assert run["warnings"] == {}
    np.testing.assert_allclose(run["proximal"][-1], 2.44, atol=0.01)
    np.testing.assert_allclose(run["distal"][-1], 0.84, atol=0.01)
    assert 0.7 < run["closing_time"] < 1.3
    prox, dist = run["proximal"], run["distal"]
    moving = prox > 0.1
    ratio = dist[moving] / prox[moving]
    assert np.all(np.abs(ratio - COUPLING_RATIO) < 0.1 * COUPLING_RATIO)


def test_blocked_proximal_link_lets_the_distal_keep_closing():
    spec = mujoco.MjSpec.from_file(str(BARRETT_XML))
    # A fixed bar (radius 4 mm) across F3's proximal pad, 30 mm out from its joint at
    # (0, -0.05, -0.001), placed where the pad (15 mm above the link axis) is at proximal = 0.5.
    theta = 0.5 + np.deg2rad(5)                           # GraspIt!'s +5 deg joint offset
    along = np.array([0, -np.cos(theta), np.sin(theta)])  # F3's proximal link axis
    pad = np.array([0, np.sin(theta), np.cos(theta)])     # its pad normal
    bar = spec.worldbody.add_body(name="bar", pos=[0, -0.05, -0.001] + 0.03 * along
                                  + (0.0148 + 0.004) * pad)
    bar.add_geom(name="bar", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.004, 0.02, 0],
                 quat=[np.sqrt(0.5), 0, np.sqrt(0.5), 0])
    model = spec.compile()
    data = mujoco.MjData(model)
    hand = BarrettHand(model)
    hand.set_configuration(data, spread=0.0, proximal=np.zeros(3), distal=np.zeros(3))
    data.ctrl[hand.ctrl_ids["f3"]] = FINGER_CLOSE
    prox, dist = [], []
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        prox.append(data.qpos[hand.proximal_qpos_ids[2]])
        dist.append(data.qpos[hand.distal_qpos_ids[2]])
    touching = any({model.geom("bar").id, model.geom("f3_proximal").id}
                   == {int(c.geom[0]), int(c.geom[1])} for c in data.contact[:data.ncon])
    assert touching
    assert prox[-1] < 0.7                               # the proximal link stopped at the bar
    assert dist[-1] > 0.8                               # the distal closed on to its limit
    assert dist[-1] > prox[-1] * COUPLING_RATIO + 0.5   # far past the free 1/3 coupling
    assert hand_measure.warnings_raised(data) == {}


def test_spread_moves_f1_and_f2_mirror_symmetric_and_f3_stays():
    hand = BarrettHand.load()
    model, data = hand.model, mujoco.MjData(hand.model)
    hand.set_configuration(data, spread=0.0, proximal=[0.5, 0.5, 0.5], distal=[0.2, 0.2, 0.2])
    before = hand.fingertips(data)
    data.ctrl[hand.spread_ctrl_id] = 1.2
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    spread = data.qpos[hand.spread_qpos_ids]
    np.testing.assert_allclose(spread, 1.2, atol=1e-3)
    tips = hand.fingertips(data)
    np.testing.assert_allclose(tips[0] * [-1, 1, 1], tips[1], atol=1e-5)   # mirror in x = 0
    np.testing.assert_allclose(tips[2], before[2], atol=1e-5)               # F3 unmoved
    assert np.linalg.norm(tips[0] - before[0]) > 0.05


@pytest.mark.parametrize("finger", ["f1", "f3"])
@pytest.mark.parametrize("contact_angle", [0.3, 0.6, 1.0])
def test_fingertip_force_against_a_fixed_block(finger, contact_angle):
    result = hand_measure.fingertip_force(finger, contact_angle)
    assert result["warnings"] == {}
    assert result["normal_force_n"] == pytest.approx(FINGERTIP_FORCE_N, rel=0.2)
    assert result["force_n"] == pytest.approx(FINGERTIP_FORCE_N, rel=0.2)
    # The finger stopped at the block, short of where it would close freely.
    assert result["proximal"] < contact_angle + 0.05


def test_wrist_tracks_a_2hz_5cm_shake_within_5mm_holding_half_a_kilo():
    result = hand_measure.shake_tracking(mass=0.5, amplitude=0.05, frequency=2.0, cycles=2)
    assert result["warnings"] == {}
    assert result["object_held"]
    assert result["max_error_mm"] < 2.5          # the bound is 5 mm; keep a 2x margin
    assert result["object_drift_mm"] < 5.0       # the box neither slipped out nor crept away
