"""The Warp backend ([shake] backend = "warp") against MuJoCo's C path, on Warp's CPU device.

Real MuJoCo Warp and real MuJoCo, small cases: the soda can's reference grasps under the "lean"
protocol (1,033 steps of 3 ms), a few worlds per batch. MuJoCo Warp computes in float32, the C
path in float64, so poses agree within stated tolerances, not bit for bit; outcomes agree.
Warp's CPU kernels compile the first time (this file: 86 s with a cold kernel cache, 21 s warm,
on 2 cores); every test here shares one batch run where it can.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("mujoco_warp", reason="graspsim's gpu extra is not installed "
                    "(make install-gpu): the Warp backend is not tested")

from graspsim.cli import main  # noqa: E402
from graspsim.sim import ShakeConfig, TrialRunner, reference_grasps, shake_scene  # noqa: E402
from graspsim.sim.warp_batch import (  # noqa: E402
    Sizing,
    WarpBatch,
    WarpUnavailable,
    batchable,
    load,
    model_changes,
    sizing,
)
from graspsim.sim.warp_runner import WarpTrialRunner  # noqa: E402

LEAN = ShakeConfig.preset("lean")
ON_CPU = dataclasses.replace(LEAN, backend="warp", warp_device="cpu")
#: Steps compared pose by pose: the approach and the start of the closing.
EARLY_STEPS = 300
#: Object and palm positions after EARLY_STEPS agree within these (m): float32 against float64.
OBJECT_TOLERANCE = 1e-4
PALM_TOLERANCE = 1e-5
#: (reference grasp, mass factor, friction factor) of the shared batch's worlds.
WORLDS = (("wrap", 1.0, 1.0), ("wrap", 4.0, 0.1), ("beside", 1.0, 1.0))


def _nominal(mass: float, friction: float) -> dict:
    return {"offset": np.zeros(3), "rotation": np.eye(3), "mass_factor": mass,
            "friction_factor": friction, "shake_phases": None, "angle_deg": 0.0}


@pytest.fixture(scope="module")
def batch_case():
    """The shared case: C runner, Warp runner, the prepared trials of WORLDS, their C outcomes,
    their C sensordata of the first EARLY_STEPS steps, and one Warp batch's records."""
    scene = shake_scene("soda_can", LEAN.scene)
    cpu = TrialRunner(scene, LEAN)
    warp = WarpTrialRunner(scene, ON_CPU)
    grasps = {g.name: g for g in reference_grasps("soda_can")}
    trials = []
    for name, mass, friction in WORLDS:
        model, hand, palm = cpu.grasp_model(grasps[name])
        trials.append(cpu.prepare(grasps[name], model, hand, palm, _nominal(mass, friction)))
    assert not any(t.invalid for t in trials)
    c_outcomes = cpu.run(trials, 2)
    _, c_early, _ = cpu._rollout(trials, 2, 0, EARLY_STEPS)
    records = warp.batch.run(trials, warp.line.steps)
    return {"scene": scene, "cpu": cpu, "warp": warp, "trials": trials,
            "c_outcomes": c_outcomes, "c_early": c_early, "records": records}


def test_the_first_steps_follow_the_c_path_within_tolerance(batch_case):
    scene, records = batch_case["scene"], batch_case["records"]
    for k in range(len(WORLDS)):
        c = batch_case["c_early"][k]
        w = records[k].sensordata[:EARLY_STEPS]
        for name, tol in (("object_pos", OBJECT_TOLERANCE), ("palm_pos", PALM_TOLERANCE)):
            err = np.abs(scene.sensor(c, name) - scene.sensor(w, name)).max()
            assert err < tol, f"world {k} {name}: {err:.2e} m from the C path"
        # time is the C path's: start + (k + 1) dt
        assert records[k].time[EARLY_STEPS - 1] == pytest.approx(
            batch_case["trials"][k].state[0] + EARLY_STEPS * scene.model.opt.timestep)
        assert records[k].warnings == {} and records[k].overflow == 0


def test_full_trials_end_as_on_the_c_path(batch_case):
    warp = batch_case["warp"]
    outcomes = warp.judge(batch_case["trials"], batch_case["records"])
    c = batch_case["c_outcomes"]
    assert [o.status for o in outcomes] == [o.status for o in c]
    assert [o.failure_mode for o in outcomes] == [o.failure_mode for o in c]
    assert [o.failure_phase for o in outcomes] == [o.failure_phase for o in c]
    # the nominal wrap holds; the beside grasp is never lifted, on both paths
    assert outcomes[0].status == "success" and outcomes[2].failure_mode == "never_lifted"
    # a failed lift is judged on its record to the end of the lift, as the C path stops it
    assert outcomes[2].simulated_seconds == pytest.approx(c[2].simulated_seconds)
    assert outcomes[0].object_height_gain == pytest.approx(c[0].object_height_gain, abs=5e-3)


def test_worlds_of_one_batch_carry_their_own_mass_and_friction(batch_case):
    trials, records = batch_case["trials"], batch_case["records"]
    _, mjw = load("cpu")
    # what differs from the first world's model and MuJoCo Warp holds per world
    fields = {name for t in trials[1:] for name in model_changes(trials[0].model, t.model)}
    fields &= set(batchable(mjw))
    for name in ("body_mass", "body_inertia", "geom_friction", "body_pos"):
        assert name in fields  # mass, friction and the wrist mount differ between worlds
    body = batch_case["scene"].object_body
    assert trials[1].model.body_mass[body] == pytest.approx(4 * trials[0].model.body_mass[body])
    # the same wrap grasp: held at nominal mass and friction, dropped 4x heavier at 0.1x the
    # friction, in the same batch, as the C path has it
    outcomes = batch_case["warp"].judge(trials, records)
    assert outcomes[0].status == "success" and outcomes[1].status == "failure"
    assert batch_case["c_outcomes"][1].status == "failure"
    scene = batch_case["scene"]
    lifted = [scene.sensor(r.sensordata[-1], "object_pos")[2] for r in records[:2]]
    assert lifted[0] > lifted[1] + 0.05


def test_an_overflowing_batch_is_rerun_larger_never_judged(batch_case):
    trials = batch_case["trials"][:2]
    batch = WarpBatch("cpu", Sizing(nconmax=16, njmax=64, bytes_per_world=1, worlds=8,
                                    free_bytes=None))
    records = batch.run(trials, 40)
    assert batch.reruns >= 1 and batch.sizing.nconmax > 16
    assert batch.captured  # the step ran as a captured graph (Warp captures on its CPU too)
    assert all(r.overflow == 0 for r in records)
    scene = batch_case["scene"]
    for k in range(2):
        got = scene.sensor(records[k].sensordata, "object_pos")
        want = scene.sensor(batch_case["c_early"][k][:40], "object_pos")
        assert np.abs(got - want).max() < OBJECT_TOLERANCE


def test_sizing_reports_buffers_and_bytes_per_world(batch_case):
    size = sizing(batch_case["trials"][0].model, "cpu", worlds=64)
    assert size.nconmax >= 16 and size.njmax >= 3 * size.nconmax  # elliptic cones: 3 rows
    assert size.bytes_per_world > 10_000 and size.worlds == 64 and size.free_bytes is None
    assert size.grown().nconmax == 2 * size.nconmax


def test_shake_many_gives_per_grasp_results_with_their_seeds(batch_case):
    warp = batch_case["warp"]
    grasps = reference_grasps("soda_can")[:1]
    (result,) = warp.shake_many(grasps, 1, [5])
    alone = batch_case["cpu"].shake(grasps[0], 1, seed=5, with_closed=False)
    assert result.backend == "warp" and alone.backend == "mujoco"
    assert [o.status for o in result.trials] == [o.status for o in alone.trials]
    assert result.trials[0].perturbation == alone.trials[0].perturbation
    assert result.to_dict()["backend"] == "warp"
    assert result.nominal is None  # [shake] nominal_trial is off


def test_the_nominal_trial_and_a_bad_grasp_are_reported_per_grasp(batch_case):
    from graspsim.sim import Grasp
    from graspsim.sim.warp_runner import PreparationError

    scene = batch_case["scene"]
    config = dataclasses.replace(ON_CPU, nominal_trial=True)
    warp = WarpTrialRunner(scene, config, batch=batch_case["warp"].batch)
    good = reference_grasps("soda_can")[0]
    other = Grasp.from_dict({**good.to_dict(), "hand": "parallel_jaw", "preshape": [0.0, 0.0],
                             "spread": 0.0})  # another hand's grasp: cannot run in this scene
    result, bad = warp.shake_many([good, other], 1, [5, 5])
    cpu = TrialRunner(scene, dataclasses.replace(LEAN, nominal_trial=True))
    assert result.nominal is not None
    assert result.nominal.status == cpu.run_nominal(cpu.nominal_trial(good)).status
    assert isinstance(bad, PreparationError) and "GraspError" in str(bad)


def test_warp_generation_writes_rows_and_provenance_that_say_so(tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text('[dataset]\nname = "warp-tiny"\nobjects = ["soda_can"]\n'
                      'grasps_per_object = 2\ntrials = 2\nseed = 3\n[shake]\npreset = "lean"\n')
    assert main(["generate", "--config", str(config), "--out", str(tmp_path / "c"),
                 "--workers", "1", "--quiet"]) == 0
    assert main(["generate", "--config", str(config), "--out", str(tmp_path / "w"),
                 "--workers", "1", "--quiet", "--backend", "warp",
                 "--warp-device", "cpu"]) == 0
    import pyarrow.parquet as pq

    c = sorted(pq.read_table(tmp_path / "c").to_pylist(), key=lambda r: r["grasp_id"])
    w = sorted(pq.read_table(tmp_path / "w").to_pylist(), key=lambda r: r["grasp_id"])
    assert [r["shake_backend"] for r in c] == ["mujoco"] * 2
    assert [r["shake_backend"] for r in w] == ["warp"] * 2
    # the same grasps (sampled on the C path with the same seeds), the same trial outcomes
    for a, b in zip(c, w, strict=True):
        assert (a["position_x"], a["energy_contact"]) == (b["position_x"], b["energy_contact"])
        assert a["trial_status"] == b["trial_status"] and a["status"] == b["status"]
        assert a["trial_angle"] == b["trial_angle"]
    manifest = json.loads((tmp_path / "w" / "_manifest.json").read_text())
    backend = manifest["provenance"]["shake_backend"]
    assert backend["backend"] == "warp" and backend["device"] == "cpu"
    assert backend["mujoco_warp"] and backend["warp"] and backend["sizing"][0]["bytes_per_world"]
    assert backend["graph_captured"] is True
    assert manifest["config"]["shake"]["backend"] == "warp"


def test_asking_for_cuda_without_a_gpu_names_the_fix(capsys, tmp_path):
    wp, _ = load("cpu")
    if wp.is_cuda_available():
        pytest.skip("this machine has a CUDA device: the no-GPU error cannot be seen here")
    with pytest.raises(WarpUnavailable, match='warp_device = "cpu"'):
        load("cuda")
    code = main(["shake", "--object", "soda_can", "--reference", "wrap", "--trials", "1",
                 "--backend", "warp"])
    assert code != 0
    err = capsys.readouterr().err
    assert "no CUDA device" in err and "backend = \"mujoco\"" in err
    # generate and reproduce refuse before writing anything
    for command in (["generate", "--config", "quick"], ["reproduce", "--quick"]):
        out = tmp_path / command[0]
        assert main([*command, "--out", str(out), "--backend", "warp", "--quiet"]) != 0
        assert "no CUDA device" in capsys.readouterr().err
        assert not (out / "dataset").exists() and not (out / "_manifest.json").exists()


def test_without_the_extra_the_error_names_it(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # as if not installed
    with pytest.raises(WarpUnavailable, match="make install-gpu"):
        load("cpu")


def test_backend_settings_are_checked_and_keep_default_hashes():
    from graspsim.errors import ConfigError

    assert "backend" not in ShakeConfig().to_dict()
    assert ShakeConfig.from_dict(ON_CPU.to_dict()) == ON_CPU
    with pytest.raises(ConfigError, match="backend must be one of"):
        ShakeConfig(backend="jax")
    with pytest.raises(ConfigError, match="warp_device"):
        ShakeConfig(backend="warp", warp_device="gpu0")
    with pytest.raises(ConfigError, match="sequential_decision"):
        ShakeConfig(backend="warp", sequential_decision=True)
