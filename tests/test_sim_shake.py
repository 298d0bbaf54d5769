"""Grasp-and-shake trials in the real MuJoCo: labels that make physical sense, reproducibly."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.errors import ConfigError
from graspsim.sim import (
    Grasp,
    SceneSettings,
    ShakeConfig,
    reference_grasp,
    shake,
    shake_scene,
)


@pytest.mark.slow
@pytest.mark.parametrize("name, grasp", [("soda_can", "wrap"), ("water_bottle", "wrap"),
                                         ("cereal_box", "palm_face")])
def test_reference_hold_grasps_hold_in_at_least_nine_of_ten_trials(name, grasp):
    result = shake(reference_grasp(name, grasp), trials=10, seed=0)
    assert result.statuses["unstable"] == 0 and result.statuses["invalid"] == 0
    assert sum(t.success for t in result.trials) >= 9
    assert result.label is True
    held = [t for t in result.trials if t.success]
    assert all(t.object_height_gain > 0.1 for t in held)  # really lifted ~0.15 m
    assert all(len(t.contacts_end) >= 2 for t in held)
    assert all(t.deepest_penetration < 0.002 for t in held)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["soda_can", "water_bottle", "cereal_box"])
def test_fingers_closing_beside_the_object_fail_every_trial(name):
    result = shake(reference_grasp(name, "beside"), trials=10, seed=0)
    assert result.statuses["failure"] == 10
    assert result.success_rate == 0.0 and result.label is False
    assert all(t.failure_mode == "never_lifted" and t.failure_phase == "lift"
               and t.failure_time is None for t in result.trials)
    assert all(t.reason.startswith("never lifted") for t in result.trials)


@pytest.mark.slow
def test_failure_reasons_say_how_and_when():
    line_end = 7.5  # s: the default protocol's length
    heavy = shake(reference_grasp("cereal_box", "palm_face"), trials=6, seed=1,
                  config=ShakeConfig(mass_scale=10.0))
    modes = {t.failure_mode for t in heavy.trials}
    assert modes <= {"never_lifted", "dropped_lift"} and "dropped_lift" in modes
    for t in heavy.trials:
        if t.failure_mode == "dropped_lift":
            assert 2.0 <= t.failure_time <= 3.0 and "during the lift" in t.reason
    shaken = shake(reference_grasp("cereal_box", "palm_face"), trials=6, seed=1,
                   config=ShakeConfig(mass_scale=4.0))
    assert any(t.failure_mode == "dropped_shake" for t in shaken.trials)
    pinch = shake(reference_grasp("cereal_box", "top_pinch"), trials=6, seed=1,
                  config=ShakeConfig(friction_scale=0.7))
    slipped = [t for t in pinch.trials if t.failure_mode == "slipped"]
    assert slipped
    for t in shaken.trials:
        assert t.failure_phase in ("shake_x", "shake_y", "shake_z", "twist", "hold")
        assert 3.0 <= t.failure_time <= line_end
    for t in slipped:  # slips may begin while the object is being lifted
        assert t.failure_phase in ("lift", "shake_x", "shake_y", "shake_z", "twist", "hold")
        assert 2.0 <= t.failure_time <= line_end
        assert f"shake along {t.failure_phase[-1]}" in t.reason or t.failure_phase in t.reason
    assert all(t.failure_mode == "" and t.failure_time is None
               for t in pinch.trials if t.success)


@pytest.mark.slow
def test_success_does_not_rise_with_a_tenfold_mass_nor_fall_with_doubled_friction():
    grasp = reference_grasp("cereal_box", "palm_face")
    rates = [shake(grasp, trials=6, seed=1, config=ShakeConfig(mass_scale=m)).success_rate
             for m in (1.0, 10.0)]
    assert rates[0] >= rates[1]
    assert rates[1] < 0.5  # 4.5 kg is beyond what 15 N fingertips hold by friction
    pinch = reference_grasp("cereal_box", "top_pinch")
    rates = [shake(pinch, trials=6, seed=1, config=ShakeConfig(friction_scale=f)).success_rate
             for f in (0.7, 1.0)]
    assert rates[1] >= rates[0]
    assert rates[1] > rates[0]  # the pinch slips at mu 0.49 and holds at 0.7


@pytest.mark.slow
def test_the_same_seed_gives_the_same_outcomes_and_another_seed_other_perturbations():
    grasp = reference_grasp("soda_can", "wrap")
    a = shake(grasp, trials=3, seed=5)
    b = shake(grasp, trials=3, seed=5, nthread=1)  # thread count does not matter either
    assert [t.to_dict() for t in a.trials] == [t.to_dict() for t in b.trials]
    c = shake(grasp, trials=3, seed=6)
    assert a.trials[0].perturbation != c.trials[0].perturbation


@pytest.mark.slow
def test_an_absurd_timestep_is_reported_unstable_never_success_or_failure():
    cfg = ShakeConfig(scene=SceneSettings(timestep=0.05))
    result = shake(reference_grasp("soda_can", "wrap"), trials=2, seed=0, config=cfg)
    assert result.statuses["unstable"] == 2
    assert result.success_rate is None and result.label is None
    assert all(t.reason for t in result.trials)


def test_a_start_pose_in_collision_is_invalid_with_the_reason():
    low = Grasp("soda_can", (-0.043, 0.0, 0.015), (0.70710678, 0, 0.70710678, 0))
    result = shake(low, trials=2, seed=0)
    assert result.statuses["invalid"] == 2 and result.success_rate is None
    assert "in collision" in result.trials[0].reason and "table" in result.trials[0].reason
    assert result.closed is None


@pytest.mark.slow
def test_closed_state_of_a_wrap_has_the_fingers_on_the_can():
    result = shake(reference_grasp("soda_can", "wrap"), trials=1, seed=0)
    closed = result.closed
    assert closed is not None
    links = set(closed.contact_links)
    assert {"f1_distal", "f2_distal", "f3_distal"} <= links | {"f1_proximal", "f2_proximal"}
    assert np.all(closed.contact_forces >= 0) and closed.contact_forces.sum() > 10.0
    # normals point from the hand into the can: towards its axis
    scene = shake_scene("soda_can")
    axis = scene.object_pose[:2, 3]
    radial = closed.contact_points[:, :2] - axis
    inward = -np.einsum("ij,ij->i", radial, closed.contact_normals[:, :2])
    assert np.mean(inward > 0) > 0.8
    assert 0.5 < closed.proximal.min() and closed.proximal.max() < 2.44


def test_scene_is_compiled_once_and_reused():
    assert shake_scene("soda_can") is shake_scene("soda_can")
    assert shake_scene("soda_can") is not shake_scene("soda_can", SceneSettings(impratio=10.0))


@pytest.mark.parametrize("name", ["cd_case", "remote"])
def test_flat_objects_rest_on_a_riser_in_the_shake_scene(name):
    """The riser stands on the table under the com; the object rests on it without moving."""
    import mujoco

    scene = shake_scene(name)
    obj = scene.object
    riser = scene.model.geom("riser")
    assert np.allclose(2 * riser.size, obj.riser)
    assert int(riser.bodyid[0]) == scene.model.body("support").id
    assert scene.support_geoms == {scene.table_geom, riser.id}
    top = float(riser.pos[2] + riser.size[2])
    assert top == pytest.approx(obj.riser[2])
    assert scene.model.qpos0[scene.object_qpos][2] == pytest.approx(obj.resting_pos[2] + top)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    start = data.xpos[scene.object_body].copy()
    for _ in range(500):
        mujoco.mj_step(scene.model, data)
    assert np.linalg.norm(data.xpos[scene.object_body] - start) < 1e-3
    assert scene.sensor(data.sensordata, "object_table")[0] > 0  # resting on the riser


def _reference_cases():
    """(object, grasp name) of every shipped reference grasp, read without building anything;
    the CD case's edge_pinch and the cereal box's top_pinch are strict expected failures."""
    import json

    from graspsim.paths import OBJECTS_DIR

    cases = []
    for name in ["cd_case", "cereal_box", "coil", "pitcher", "remote", "soap_dispenser",
                 "soda_can", "water_bottle", "martini_glass"]:
        for g in json.loads((OBJECTS_DIR / name / "grasps.json").read_text())["grasps"]:
            marks = ()
            if (name, g["name"]) == ("cd_case", "edge_pinch"):
                marks = pytest.mark.xfail(strict=True, reason=(
                    "kept as filed: its open fingertips land on the case's top corners (contact "
                    "normals about 68 degrees below the horizontal), where lifting needs a "
                    "friction coefficient of about 2.5 against the pads' 0.8"))
            if (name, g["name"]) == ("cereal_box", "top_pinch"):
                marks = pytest.mark.xfail(strict=True, reason=(
                    "kept as filed ('fail'): it slipped only through a time-step artefact; with "
                    "the artefact-free wrist drive, and with the old one at dt <= 1 ms, it "
                    "holds 8-10 of 10"))
            cases.append(pytest.param(name, g["name"], marks=marks, id=f"{name}-{g['name']}"))
    return cases


@pytest.mark.slow
@pytest.mark.parametrize("name, grasp_name", _reference_cases())
def test_every_reference_grasp_behaves_as_expected(name, grasp_name):
    """'hold' references hold in at least 9 of 10 trials, 'fail' ones in at most 5 (seed 0)."""
    grasp = reference_grasp(name, grasp_name)
    result = shake(grasp, trials=10, seed=0)
    held = sum(t.success for t in result.trials)
    assert result.statuses["unstable"] == 0 and result.statuses["invalid"] == 0
    if grasp.expect == "hold":
        assert held >= 9, [t.reason for t in result.trials]
    else:
        assert held <= 5, held


def test_the_nominal_trial_runs_apart_and_leaves_the_labelled_trials_alone():
    """[shake] nominal_trial adds the unperturbed trial as a surrogate; the labelled trials, the
    rate and the label are exactly those of a run without it, and configs without it keep
    their plain values (hash)."""
    grasp = reference_grasp("soda_can", "wrap")
    plain = shake(grasp, trials=2, seed=3)
    with_nominal = shake(grasp, trials=2, seed=3, config=ShakeConfig(nominal_trial=True))
    assert plain.nominal is None and "nominal_trial" not in ShakeConfig().to_dict()
    assert [t.to_dict() for t in with_nominal.trials] == [t.to_dict() for t in plain.trials]
    assert (with_nominal.success_rate, with_nominal.label) == (plain.success_rate, plain.label)
    nominal = with_nominal.nominal
    assert nominal.status == "success"  # the reference wrap holds without perturbations
    assert nominal.perturbation["mass_factor"] == 1.0 and nominal.perturbation["angle_deg"] == 0.0
    assert with_nominal.to_dict()["nominal"]["status"] == "success"
    assert ShakeConfig(nominal_trial=True).to_dict()["nominal_trial"] is True
    with pytest.raises(ConfigError, match="nominal_trial must be true or false"):
        ShakeConfig(nominal_trial=1)


def test_the_nominal_trial_goes_on_from_the_samplers_closing_with_the_same_outcome():
    """The generator hands the sampler's closing to the nominal trial instead of simulating it
    again: the outcome, its diagnostics and the closed state are those of a trial that closes
    by itself, and a closing of another grasp is not used."""
    from graspsim.sim import TrialRunner

    config = ShakeConfig(nominal_trial=True)
    runner = TrialRunner(shake_scene("soda_can", config.scene), config)
    grasp = reference_grasp("soda_can", "wrap")
    alone = runner.shake(grasp, trials=1, seed=0)
    trial = runner.nominal_trial(grasp)
    closing = runner.closing(trial)
    assert closing.matches(trial) and closing.stable
    assert len(closing.states) == runner.line.start("lift")
    handed = runner.shake(grasp, trials=1, seed=0, closing=closing)
    assert handed.nominal.to_dict() == alone.nominal.to_dict()
    assert handed.nominal.status == "success"
    assert handed.nominal.simulated_seconds == pytest.approx(runner.line.steps * runner.line.dt)
    assert handed.closed.to_dict() == alone.closed.to_dict()
    other = runner.closing(runner.nominal_trial(reference_grasp("soda_can", "beside")))
    assert not other.matches(trial)
    assert runner.shake(grasp, trials=1, seed=0, closing=other).nominal.to_dict() \
        == alone.nominal.to_dict()
    # a matching closing is not simulated again; another grasp's is
    simulated = []
    own = runner.closing
    runner.closing = lambda t: simulated.append(t) or own(t)
    assert runner.run_nominal(trial, closing).to_dict() == alone.nominal.to_dict()
    assert simulated == []
    runner.run_nominal(trial, other)
    assert simulated == [trial]
