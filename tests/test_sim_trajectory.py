"""The trial's open-loop motion: phases, back-off, lift, shake amplitudes, smooth starts."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.errors import ConfigError
from graspsim.sim.config import ShakeConfig
from graspsim.sim.trajectory import palm_trajectory, perturbation, timeline

DT = 0.002


def _grasp_pose():
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # approach (palm z) along world +x
    pose[:3, 3] = [-0.04, 0.0, 0.06]
    return pose


def test_timeline_follows_the_config():
    cfg = ShakeConfig()
    line = timeline(cfg, DT)
    assert list(line.phases) == ["approach", "close", "settle", "lift", "shake", "twist", "hold"]
    seconds = {k: (b - a) * DT for k, (a, b) in line.phases.items()}
    assert seconds["shake"] == pytest.approx(3 * 2 / 2.0)  # three axes, two cycles at 2 Hz
    assert seconds["twist"] == pytest.approx(1.0)
    assert line.steps * DT == pytest.approx(7.5)


def test_palm_backs_off_approaches_lifts_and_shakes_by_the_amplitudes():
    cfg = ShakeConfig()
    line = timeline(cfg, DT)
    grasp = _grasp_pose()
    poses = palm_trajectory(grasp, cfg, line, shake_phases=np.zeros(4))
    pos = poses[:, :3, 3]
    np.testing.assert_allclose(pos[0], grasp[:3, 3] - [0.06, 0, 0], atol=1e-12)  # backed off
    np.testing.assert_allclose(pos[line.start("close")], grasp[:3, 3], atol=1e-12)
    lifted = grasp[:3, 3] + [0, 0, 0.15]
    np.testing.assert_allclose(pos[line.start("shake")], lifted, atol=1e-12)
    np.testing.assert_allclose(pos[-1], lifted, atol=1e-12)
    s0, s1 = line.phases["shake"]
    third = (s1 - s0) // 3
    for axis in range(3):
        seg = pos[s0 + axis * third: s0 + (axis + 1) * third] - lifted
        assert abs(seg[:, axis]).max() == pytest.approx(0.05, rel=1e-3)
        others = [a for a in range(3) if a != axis]
        assert abs(seg[:, others]).max() < 1e-12
    t0, t1 = line.phases["twist"]
    z = poses[t0:t1, :3, 2]  # the approach axis does not move while twisting ...
    np.testing.assert_allclose(z, np.repeat(grasp[None, :3, 2], t1 - t0, axis=0), atol=1e-12)
    x = poses[t0:t1, :3, 0]  # ... the palm turns about it by up to 30 degrees
    angle = np.degrees(np.arccos(np.clip(x @ grasp[:3, 0], -1, 1)))
    assert angle.max() == pytest.approx(30.0, abs=0.1)


def test_segments_start_and_end_at_rest_whatever_the_shake_phase():
    cfg = ShakeConfig()
    line = timeline(cfg, DT)
    poses = palm_trajectory(_grasp_pose(), cfg, line, shake_phases=np.array([1.0, 2.0, 3.0, 4.0]))
    vel = np.gradient(poses[:, :3, 3], DT, axis=0)
    for phase in ("approach", "lift", "shake", "twist"):
        a, b = line.phases[phase]
        assert np.linalg.norm(vel[a]) < 0.01 and np.linalg.norm(vel[b - 1]) < 0.01
    # the sinusoid's 2 pi A f = 0.63 m/s, plus up to ~20% where the envelope rises or fades
    assert 0.6 < np.linalg.norm(vel, axis=1).max() < 1.25 * 2 * np.pi * 0.05 * 2.0


def test_perturbations_are_seeded_and_of_the_stated_size():
    cfg = ShakeConfig()
    a = perturbation(np.random.default_rng([7, 0]), cfg)
    b = perturbation(np.random.default_rng([7, 0]), cfg)
    np.testing.assert_array_equal(a["offset"], b["offset"])
    many = [perturbation(np.random.default_rng([0, i]), cfg) for i in range(400)]
    offsets = np.array([p["offset"] for p in many])
    assert np.std(offsets) == pytest.approx(0.003, rel=0.1)
    mean_angle = np.mean([p["angle_deg"] for p in many])  # |N(0, 2 deg)| has mean 2 sqrt(2/pi)
    assert mean_angle == pytest.approx(2 * np.sqrt(2 / np.pi), rel=0.15)
    masses = np.array([p["mass_factor"] for p in many])
    assert 0.85 <= masses.min() and masses.max() <= 1.15


def test_config_refuses_unknown_keys_and_bad_values():
    with pytest.raises(ConfigError, match="unknown shake setting.*'shake_amplitud'"):
        ShakeConfig.from_dict({"shake_amplitud": 0.05})
    with pytest.raises(ConfigError, match="lift_height must be a finite number"):
        ShakeConfig.from_dict({"lift_height": -1})
    with pytest.raises(ConfigError, match="shake_axes"):
        ShakeConfig.from_dict({"shake_axes": ["w"]})
    with pytest.raises(ConfigError, match="unknown scene setting"):
        ShakeConfig.from_dict({"scene": {"timestpe": 0.001}})
    cfg = ShakeConfig.from_dict({"lift_height": 0.2, "scene": {"timestep": 0.001}})
    assert cfg.lift_height == 0.2 and cfg.scene.timestep == 0.001
    assert ShakeConfig.from_dict(cfg.to_dict()) == cfg
