"""graspsim validate: the shake scene's physics against hand-solved answers (real MuJoCo)."""

import json

import numpy as np
import pytest

from graspsim.cli import main
from graspsim.sim import ShakeConfig, rigs
from graspsim.sim.scene import SceneSettings
from graspsim.sim.trajectory import shake_peak
from graspsim.sim.validate import Check, validate


@pytest.fixture(scope="module")
def report():
    return validate()


def test_every_check_passes_with_the_scene_settings(report):
    failed = [c.to_dict() for c in report.checks if not c.passed]
    assert report.passed, failed
    names = [c.name for c in report.checks]
    assert sum(n.startswith("pinch_static") for n in names) == 6
    assert sum(n.startswith("pinch_accel") for n in names) == 6
    assert sum(n.startswith("twist") for n in names) == 2
    assert {"hand_creep 0.5kg 10s", "hand_accel_lag", "hand_twist_lag",
            "closing_time"} <= set(names)


def test_pinch_threshold_is_coulombs_within_a_few_percent(report):
    for c in report.checks:
        if c.name.startswith(("pinch", "twist")):
            assert abs(c.measured / c.expected - 1.0) < 0.03, c.to_dict()


def test_the_accelerating_pinch_uses_the_commanded_shake_peak(report):
    accel, speed = shake_peak(ShakeConfig())
    omega = 2 * np.pi * 2.0
    # the sinusoid's rise and fade over a quarter period triple the peak acceleration
    assert 2.9 * 0.05 * omega ** 2 < accel < 3.1 * 0.05 * omega ** 2
    assert 1.0 * 0.05 * omega < speed < 1.25 * 0.05 * omega
    for c in report.checks:
        if c.name.startswith("pinch_accel"):
            mu, force = (float(v.rstrip("N")) for v in
                         (part.split("=")[1] for part in c.name.split()[1:]))
            assert 2 * mu * force / c.expected - rigs.GRAVITY == pytest.approx(accel, rel=1e-9)
    gentle = ShakeConfig(shake_amplitude=0.02)
    assert shake_peak(gentle)[0] == pytest.approx(0.4 * accel, rel=1e-6)


def test_a_soft_friction_setting_fails_the_checks():
    # MuJoCo's default impratio (1) lets pinched objects creep at any load
    soft = validate(ShakeConfig(scene=SceneSettings(impratio=1.0)))
    failed = {c.name for c in soft.checks if not c.passed}
    assert not soft.passed
    assert "hand_creep 0.5kg 10s" in failed
    assert any(n.startswith("twist") for n in failed)
    assert any(n.startswith("pinch_accel") for n in failed)


def test_an_implicit_drive_lags_where_the_explicit_one_does_not():
    # implicitfast integrates the wrist servos' damping after the contact forces are sized:
    # the held box lags (mujoco issue 3443); Euler integrates it explicitly
    peaks = dict(accel=24.4, speed=0.74, twist_accel=255.0, twist_speed=7.7)
    euler = rigs.hand_hold(SceneSettings(integrator="Euler"), **peaks)
    implicit = rigs.hand_hold(SceneSettings(integrator="implicitfast"), **peaks)
    assert euler["held"] and implicit["held"]
    assert implicit["lag_per_speed"] > 100 * euler["lag_per_speed"]
    assert implicit["twist_lag_deg"] > 10 * euler["twist_lag_deg"]
    assert euler["lag_per_speed"] * 0.74 < 1e-4 and euler["twist_lag_deg"] < 0.1


def test_a_protocol_without_a_twist_is_validated_with_a_wrist_that_does_not_turn():
    """The lean preset has no twist (twist_cycles = 0): its peaks are zero, and the hand rig
    then skips the turn instead of dividing by them."""
    from graspsim.sim.validate import hand_checks

    lean = ShakeConfig.preset("lean")
    checks = {c.name: c for c in hand_checks(lean)}
    twist = checks["hand_twist_lag"]
    assert twist.measured == 0.0 and twist.passed and "no twist" in twist.detail
    assert checks["hand_accel_lag"].passed and checks["hand_creep 0.5kg 10s"].passed
    still = rigs.hand_hold(SceneSettings(), accel=0.0, speed=0.0, twist_accel=0.0,
                           twist_speed=0.0, hold=1.0)
    assert still["held"] and still["lag_per_speed"] == still["twist_lag_deg"] == 0.0


def test_an_overloaded_pinch_slips_and_a_light_one_holds():
    settings, pad = SceneSettings(), rigs.Pad.barrett_distal()
    limit = 2 * 0.6 * 5.0 / rigs.GRAVITY
    assert rigs.pinch_slip(settings, 0.6, 5.0, 0.9 * limit, pad) < 1e-3
    assert rigs.pinch_slip(settings, 0.6, 5.0, 1.1 * limit, pad) > 1e-2


def test_check_rules():
    assert Check("a", 1.05, 1.0, 0.1, "kg").passed
    assert not Check("a", 1.2, 1.0, 0.1, "kg").passed
    assert Check("b", 0.5, 1.0, 0.0, "mm", kind="max").passed
    assert not Check("b", 1.5, 1.0, 0.0, "mm", kind="max").passed
    assert not Check("c", float("nan"), 1.0, 0.1, "kg").passed


def test_cli_json(capsys, tmp_path):
    assert main(["validate", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passed"] is True
    for check in out["checks"]:
        assert set(check) >= {"name", "measured", "expected", "tolerance", "unit", "passed"}
        assert isinstance(check["measured"], float) and isinstance(check["expected"], float)
    bad = tmp_path / "soft.toml"
    bad.write_text("[shake.scene]\nimpratio = 1.0\n")
    assert main(["validate", "--config", str(bad)]) == 1
    assert "failed:" in capsys.readouterr().out
