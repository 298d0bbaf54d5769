"""The parallel-jaw gripper (models/parallel_jaw): its spec against its MJCF, its squeeze and
closing speed against the numbers it was built to, its reference grasps, its grasps, scores,
sampler and a small generation run. Real MuJoCo throughout; few trials."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from graspsim.assets import parallel_jaw as jaw
from graspsim.assets.hands import TWO_FINGER_METRICS, get_hand
from graspsim.assets.object_mjcf import CONTACT
from graspsim.cli import main
from graspsim.data import GenerateConfig, check_table, read_dataset
from graspsim.data.generate import generate
from graspsim.schema import METRIC_NAMES
from graspsim.scoring import score
from graspsim.sim import Grasp, GraspError, ShakeConfig, TrialRunner, shake, shake_scene
from graspsim.sim.config import SamplerConfig
from graspsim.sim.grasp import reference_grasp, reference_grasps
from graspsim.sim.sampling import grasp_sampler

OBJECTS = ("cd_case", "cereal_box", "coil", "pitcher", "remote", "soap_dispenser", "soda_can",
           "water_bottle", "martini_glass")


def test_the_gripper_spec_is_what_its_mjcf_compiles_to():
    spec = get_hand("parallel_jaw")
    model = mujoco.MjModel.from_xml_path(str(spec.mjcf))
    assert model.site(spec.palm_site).bodyid == model.body("palm").id
    for joint in jaw.SLIDE_JOINTS:
        assert tuple(model.joint(joint).range) == pytest.approx(spec.joint_limits["travel"])
    low, high = model.actuator("gripper").ctrlrange
    assert low == pytest.approx(jaw.GAP_CLOSE) and high == pytest.approx(2 * jaw.TRAVEL_LIMIT[1])
    assert tuple(model.actuator("gripper").forcerange) == (-jaw.GRIPPING_FORCE_N,
                                                          jaw.GRIPPING_FORCE_N)
    for name in (*spec.fingertip_sites, *spec.virtual_contacts):
        model.site(name)
    for name in spec.pad_geoms:
        model.geom(name)
    assert len(spec.virtual_contacts) == 10 and spec.fingers == ("f1", "f2")
    assert spec.metrics == TWO_FINGER_METRICS and set(spec.metrics) < set(METRIC_NAMES)
    assert sum(model.body_mass) == pytest.approx(0.73 + 2 * 0.015)


def _pinch_rig(half_width: float) -> tuple[mujoco.MjModel, jaw.ParallelJawHand]:
    """The gripper (palm up at the origin) with a fixed box of ``half_width`` between its pads."""
    spec = mujoco.MjSpec.from_file(str(jaw.GRIPPER_XML))
    spec.worldbody.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[0.01, half_width, 0.02], pos=[0, 0, 0.03],
                            condim=CONTACT["condim"], priority=CONTACT["priority"],
                            solref=list(CONTACT["solref"]),
                            solimp=[*CONTACT["solimp"], 0.5, 2.0])
    model = spec.compile()
    return model, jaw.ParallelJawHand(model)


def test_each_pad_squeezes_a_fixed_block_with_the_gripping_force():
    """Hand-solved: the gap servo saturates at 70 N and each pad carries the tendon force, so at
    rest each pad presses on the block with 70 N (the Franka Hand's continuous force)."""
    model, hand = _pinch_rig(0.02)
    data = mujoco.MjData(model)
    grasp = Grasp("soda_can", (0, 0, 0), (1, 0, 0, 0), 0.0, (0.0, 0.0), hand="parallel_jaw")
    hand.start(data, np.eye(4), grasp)
    block = model.geom("block").id
    for _ in range(1500):  # 3 s: the pads travel 20 mm at 0.05 m/s, then squeeze
        data.ctrl[hand.gap_ctrl_id] = jaw.GAP_CLOSE
        data.ctrl[hand.wrist_ctrl_ids] = 0.0
        mujoco.mj_step(model, data)
    force = {1: 0.0, 2: 0.0}
    wrench = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if block in (c.geom[0], c.geom[1]):
            other = c.geom[1] if c.geom[0] == block else c.geom[0]
            mujoco.mj_contactForce(model, data, i, wrench)
            force[1 if model.geom(int(other)).name == "f1_pad" else 2] += wrench[0]
    assert force[1] == pytest.approx(jaw.GRIPPING_FORCE_N, rel=0.02)
    assert force[2] == pytest.approx(jaw.GRIPPING_FORCE_N, rel=0.02)
    assert np.max(np.abs(data.qvel[hand.slide_dof_ids])) < 1e-4  # at rest, no chatter


def test_the_open_gripper_closes_its_stroke_at_the_closing_speed():
    model = mujoco.MjModel.from_xml_path(str(jaw.GRIPPER_XML))
    hand = jaw.ParallelJawHand(model)
    data = mujoco.MjData(model)
    grasp = Grasp("soda_can", (0, 0, 0), (1, 0, 0, 0), 0.0, (0.0, 0.0), hand="parallel_jaw")
    hand.start(data, np.eye(4), grasp)
    dt, gap = model.opt.timestep, hand.gap(grasp.preshape)
    for step in range(1000):
        data.ctrl[hand.gap_ctrl_id] = max(jaw.GAP_CLOSE, gap - 2 * jaw.CLOSING_SPEED * step * dt)
        mujoco.mj_step(model, data)
        if np.all(hand.travel(data) >= jaw.TRAVEL_LIMIT[1] - 1e-3):
            break
    seconds = (step + 1) * dt
    assert seconds == pytest.approx(0.039 / jaw.CLOSING_SPEED, rel=0.05)  # 39 mm at 50 mm/s


def test_gripper_grasps_check_their_hand_and_keep_barrett_json_as_it_was():
    barrett = reference_grasp("soda_can", "wrap")
    assert "hand" not in barrett.to_dict()
    grasp = reference_grasp("soda_can", "side_pinch", hand="parallel_jaw")
    assert grasp.to_dict()["hand"] == "parallel_jaw" and grasp.preshape == (0.0, 0.0)
    assert Grasp.from_json(grasp.to_json()) == grasp
    base = dict(object="soda_can", position=(0, 0, 0.2), quaternion=(1, 0, 0, 0),
                hand="parallel_jaw")
    with pytest.raises(GraspError, match="2 finite numbers"):
        Grasp(**base, preshape=(0.0, 0.0, 0.0))
    with pytest.raises(GraspError, match=r"0.0..0.04 per finger for hand 'parallel_jaw'"):
        Grasp(**base, preshape=(0.05, 0.05))
    with pytest.raises(GraspError, match="it has no spread: give 0"):
        Grasp(**base, spread=0.5, preshape=(0.0, 0.0))
    with pytest.raises(GraspError, match="unknown hand 'robotiq'"):
        Grasp(**{**base, "hand": "robotiq"}, preshape=(0.0, 0.0))
    with pytest.raises(GraspError, match=r"no reference grasps for hand 'shadow' \(.*"
                                         r"grasps_shadow.json is missing\)"):
        reference_grasps("soda_can", hand="shadow")
    runner = TrialRunner(shake_scene("soda_can"), ShakeConfig())  # the Barrett's scene
    with pytest.raises(GraspError, match="is a 'parallel_jaw' grasp"):
        runner.shake(grasp, trials=1)


@pytest.mark.parametrize("name", OBJECTS)
def test_every_gripper_reference_grasp_behaves_as_expected(name):
    """Each object has reference grasps of the gripper beside the Barrett's; the hold grasps
    hold in at least 5 of 6 trials (the cereal box's, whose 70 mm depth leaves the 80 mm
    stroke 5 mm a side, in at least 4), the fail grasps in none. The pitcher's handle pinch is
    marginal and carries no expectation (its description says why)."""
    grasps = reference_grasps(name, hand="parallel_jaw")
    assert "fail" in {g.expect for g in grasps}
    assert ("hold" in {g.expect for g in grasps}) == (name != "pitcher")
    for grasp in grasps:
        result = shake(grasp, trials=6, seed=0)
        assert result.statuses["unstable"] == 0, grasp.name
        if grasp.expect == "hold":
            assert result.success_rate >= (4 / 6 if name == "cereal_box" else 5 / 6), grasp.name
        elif grasp.expect == "fail":
            assert result.success_rate == 0.0, grasp.name


def test_a_gripper_grasp_scores_the_metrics_that_apply_and_leaves_the_others_missing():
    scored = score(reference_grasp("soda_can", "side_pinch", hand="parallel_jaw"))
    for name in METRIC_NAMES:
        if name in TWO_FINGER_METRICS:
            assert np.isfinite(scored.metrics[name]), name
        else:
            assert np.isnan(scored.metrics[name]), name  # missing, never 0
    assert scored.to_dict()["metrics"]["equilateralness"] is None
    assert all(np.isfinite(v) for v in scored.energies.values())
    assert scored.gws_epsilon > 0  # two opposed pads in force closure
    assert set(scored.closed.contact_links) == {"f1", "f2"}
    # the pads close on the 66 mm can: each travels (80 - 66) / 2 = 7 mm from open
    np.testing.assert_allclose(scored.closed.proximal, 0.007, atol=0.001)


def test_the_gripper_cli_reads_the_hand_from_the_grasp_file(tmp_path, capsys):
    path = tmp_path / "pinch.json"
    path.write_text(reference_grasp("soda_can", "side_pinch", hand="parallel_jaw").to_json())
    assert main(["shake", "--grasp", str(path), "--trials", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["grasp"]["hand"] == "parallel_jaw" and out["success_rate"] == 1.0
    assert main(["shake", "--grasp", str(path), "--hand", "barrett", "--trials", "1"]) == 2
    assert "is a 'parallel_jaw' grasp, not --hand 'barrett'" in capsys.readouterr().err
    assert main(["score", "--object", "soda_can", "--reference", "side_pinch", "--hand",
                 "parallel_jaw"]) == 0
    assert "missing (not a metric of this hand)" in capsys.readouterr().out


def test_the_gripper_sampler_puts_both_pads_on_the_object_and_repeats_with_its_seed():
    cfg = ShakeConfig()
    runner = TrialRunner(shake_scene("soda_can", cfg.scene, "parallel_jaw"), cfg)
    sampler = grasp_sampler(runner, SamplerConfig())
    first = [sampler.sample(np.random.default_rng([0, i])) for i in range(3)]
    again = sampler.sample(np.random.default_rng([0, 0]))
    assert again.grasp == first[0].grasp
    for sampled in first:
        assert sampled.grasp.hand == "parallel_jaw" and sampled.fingers == ("f1", "f2")
        assert {"f1", "f2"} <= set(sampled.closed.contact_links)
        assert "palm" not in sampled.closed.table_links


def test_a_gripper_dataset_labels_its_grasps_and_records_the_missing_columns(tmp_path):
    config = GenerateConfig.from_dict({"dataset": {
        "name": "jaw", "objects": ["soda_can"], "grasps_per_object": 3, "trials": 2,
        "seed": 0, "hand": "parallel_jaw"}})
    generate(config, tmp_path / "jaw", workers=1)
    table = read_dataset(tmp_path / "jaw")
    assert check_table(table, hand="parallel_jaw") == []
    assert any("equilateralness is null" in p for p in check_table(table))  # not a Barrett's
    rows = table.to_pylist()
    assert len(rows) == 3 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["preshape_f3"] is None and r["closed_distal_f1"] is None
        assert r["equilateralness"] is None and r["finger_spread"] is None
        assert r["skewness"] is not None and r["success_rate"] is not None
