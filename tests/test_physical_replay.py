"""Replaying physical trials: the Panda tcp convention, a box on the table, and the comparison.

Real MuJoCo and CoACD on a user box (5 x 7 x 9 cm, 0.1 kg) standing on the table; the gripper
comes straight down (its +z the world's -z, closing along the world's x).
"""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
import trimesh

from graspsim.cli import main
from graspsim.physical import write_trials
from graspsim.physical.compare import agreement, auroc, reliability, seed_agreement
from graspsim.physical.replay import TCP_DEPTH, palm_from_tcp, pose_matrix

# w x y z: 180 deg about (1, 1, 0): hand z = -world z, hand y (closing) = world x, across the
# box's 5 cm (80 mm open: 15 mm to spare each side; across its 7 cm, 5 mm, a pad's tip lands on
# the top in trials whose 3 mm pose noise goes the wrong way, and the box is never lifted)
DOWN = (0.0, float(np.sqrt(0.5)), float(np.sqrt(0.5)), 0.0)


def _row(trial_id, hand_pos, success, mesh, **extra):
    return {"trial_id": trial_id, "source": "csv", "setup": "test", "layout": "one",
            "object": "box_panda", "mesh": str(mesh), "mass": 0.1,
            "object_pos": [0.0, 0.0, 0.045], "object_quat": [1.0, 0.0, 0.0, 0.0],
            "hand": "parallel_jaw", "hand_frame": "tcp", "hand_pos": list(hand_pos),
            "hand_quat": list(DOWN), "trials": 1, "grasped": success, "stability": float(success),
            "stability_waypoints": 4, "physical_success": success, **extra}


def test_the_palm_sits_behind_the_tcp_along_the_approach():
    tcp = pose_matrix([0.1, 0.2, 0.3], DOWN)
    palm = palm_from_tcp(tcp)
    assert np.allclose(palm[:3, :3], tcp[:3, :3])
    assert np.allclose(tcp[:3, 1], [1.0, 0.0, 0.0]) and np.allclose(tcp[:3, 2], [0, 0, -1.0])
    assert np.allclose(palm[:3, 3], [0.1, 0.2, 0.3 + TCP_DEPTH])  # hand z points down
    assert TCP_DEPTH == pytest.approx(0.0466)


def test_a_pinch_holds_a_miss_fails_and_a_pose_in_the_box_is_counted_apart(tmp_path,
                                                                              user_objects):
    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
    rows = [_row("pinch", [0.0, 0.0, 0.07], True, mesh),      # pads 2 cm down the top
            _row("miss", [0.0, 0.2, 0.07], False, mesh),      # 20 cm beside the box
            _row("inside", [0.0, 0.0, -0.03], True, mesh)]    # the housing in the box
    table = tmp_path / "trials.parquet"
    write_trials(rows, table)
    out = tmp_path / "compare"
    assert main(["physical", "compare", str(table), "--out", str(out), "--trials", "2",
                 "--workers", "1", "--json"]) == 0
    compared = {r["trial_id"]: r for r in pq.read_table(out / "compare.parquet").to_pylist()}
    assert compared["pinch"]["sim_label"] is True and compared["pinch"]["sim_success_rate"] == 1
    assert compared["pinch"]["sim_grasped"] is True
    assert compared["pinch"]["energy_contact"] is not None
    assert compared["pinch"]["wrench_volume"] is not None and "equilateralness" in compared["pinch"]
    assert compared["miss"]["sim_label"] is False and compared["miss"]["sim_grasped"] is False
    assert compared["inside"]["sim_label"] is None and compared["inside"]["sim_invalid"] == 2
    assert compared["inside"]["not_replayed"].startswith("invalid trials: the start pose is "
                                                         "in collision")
    assert abs(compared["pinch"]["table_shift"]) < 1e-6  # the box stands on the table
    summary = json.loads((out / "compare.json").read_text())
    assert summary["n_grasps"] == 3 and summary["n_replayed"] == 2
    assert summary["accuracy"] == 1.0 and summary["confusion"] == {"tp": 1, "fp": 0, "fn": 0,
                                                                   "tn": 1}
    assert summary["grasped"]["accuracy"] == 1.0
    assert summary["not_replayed"] == {"invalid trials": 1}
    assert summary["seed_agreement"]["n"] == 2
    assert "## Against `physical_success`" in (out / "report.md").read_text()
    assert compared["pinch"]["between"] and not compared["miss"]["between"]
    assert not compared["pinch"]["pad_in_board"] and compared["inside"]["pad_in_board"]
    cases = {(c["case"], c["value"]): c["n_grasps"] for c in summary["pose_cases"]}
    assert cases[("between", True)] == 1 and cases[("between", False)] == 2  # inside: pads low
    # the default protocol is GRASPA's stability trajectory, graspsim's shake run beside it
    assert summary["settings"]["protocol"] == "graspa" and summary["settings"]["setup"] == "none"
    assert compared["pinch"]["sim_stability"] == 1.0 and compared["miss"]["sim_stability"] == 0
    assert compared["pinch"]["shake_label"] is True and compared["miss"]["shake_label"] is False
    assert summary["shake"]["n_replayed"] == 2 and summary["shake"]["accuracy"] == 1.0
    assert summary["stability"]["n"] == 2 and summary["stability"]["mean_absolute_error"] == 0
    assert [r["layout"] for r in summary["per_layout"]] == ["one"]
    assert summary["per_layout"][0]["n_replayed"] == 2
    assert "## Protocol and layouts" in (out / "report.md").read_text()
    # a lab's table replays every pose as recorded (no pad move), its objects come to rest first
    assert summary["settings"]["pad_move_bound"] == 0.0
    assert compared["pinch"]["pad_case"] == "clear" and compared["pinch"]["pad_move"] == 0.0
    assert compared["pinch"]["settle_at_rest"] is True and compared["pinch"]["settle_turn"] < 0.2
    assert {c["case"]: c["n_grasps"] for c in summary["pad_cases"]} == {"clear": 3}
    assert "A pad over the object at the recorded pose" in (out / "report.md").read_text()
    # the hand came down beside the box top and beside nothing: it pushed on neither
    assert compared["pinch"]["approach_object_force"] < 1.0
    assert compared["pinch"]["approach_board_force"] == 0.0
    assert compared["inside"]["approach_object_force"] is None  # its start is in collision
    assert {c["case"]: c["n_grasps"] for c in summary["approach_cases"]} == {"below_reflex": 2}
    assert "The hand pushing before its pads close" in (out / "report.md").read_text()
    assert summary["settings"]["board_stop"] is False and compared["pinch"]["board_stop"] is None
    from graspsim.errors import GraspsimError
    from graspsim.physical.job import run_compare

    for bad in (-0.01, float("nan"), float("inf")):
        with pytest.raises(GraspsimError, match="pad_move_bound must be a finite distance >= 0"):
            run_compare(table, tmp_path / "bad", overrides={"pad_move_bound": bad})


def test_the_agreement_figures_by_hand():
    rows = [{"object": o, "setup": "s", "sim_label": lab, "sim_success_rate": rate, "ok": ok}
            for o, lab, rate, ok in [("a", True, 1.0, True), ("a", True, 0.9, False),
                                     ("b", False, 0.1, False), ("b", False, 0.5, True),
                                     ("b", None, None, True)]]
    got = agreement(rows, "ok")
    assert got["n_grasps"] == 5 and got["n_replayed"] == 4
    assert got["confusion"] == {"tp": 1, "fp": 1, "fn": 1, "tn": 1}
    assert got["accuracy"] == 0.5 and got["balanced_accuracy"] == 0.5
    assert got["precision"] == 0.5 and got["recall"] == 0.5 and got["majority_baseline"] == 0.5
    assert got["auroc"] == 0.75  # positives 1.0, 0.5 against negatives 0.9, 0.1: 3 of 4 pairs
    assert [r["object"] for r in got["per_object"]] == ["a", "b"]
    planner = got["per_planner"]  # one planner: its record holds the overall figures
    assert [r["planner"] for r in planner] == ["s"] and planner[0]["n_grasps"] == 5
    assert planner[0]["confusion"] == got["confusion"] and planner[0]["auroc"] == got["auroc"]
    assert got["per_object"][1]["n_grasps"] == 3 and got["per_object"][1]["n_replayed"] == 2
    assert auroc([0.2, 0.2], [True, False]) == 0.5 and auroc([1.0], [True]) is None
    bins = reliability([0.0, 0.1, 1.0, 1.0], [False, True, True, True])
    assert bins[0]["n"] == 2 and bins[0]["physical_frequency"] == 0.5 and bins[-1]["n"] == 2
    same = seed_agreement([{"trial_id": "x", "sim_label": True},
                           {"trial_id": "y", "sim_label": False}],
                          [{"trial_id": "x", "sim_label": True},
                           {"trial_id": "y", "sim_label": True}])
    assert same == {"n": 2, "same_label": 1, "agreement": 0.5}


def test_trust_one_level_up_on_replayed_grasps():
    """The thesis' question with the simulation as the surrogate: 90 replayed grasps whose
    simulated rate follows a latent quality that also decides the physical outcome."""
    from graspsim.physical.job import trust_section
    from graspsim.physical.report import trust_markdown

    rng = np.random.default_rng(4)
    quality = rng.uniform(0, 1, 90)
    flat = [{"trial_id": f"t{i}", "sim_label": bool(q > 0.5), "sim_success_rate": float(q),
             "physical_success": bool(q + rng.normal(0, 0.15) > 0.45),
             "energy_contact": float(40 - 30 * q + rng.normal(0, 3)),
             "epsilon": float(q * 0.1 + rng.normal(0, 0.01)), "equilateralness": None}
            for i, q in enumerate(quality)] + [{"trial_id": "x", "sim_label": None}]
    trust = trust_section(flat, n_splits=3)
    assert trust["n_rows"] == 90 and trust["features"] == ["energy_contact", "epsilon"]
    methods = {(r["method"], r["target"]) for r in trust["records"]}
    assert methods == {(m, t) for m in ("none", "thesis", "thesis_abstain", "guaranteed", "ltt")
                       for t in (0.8, 0.9)}
    assert all(0.0 <= r["coverage"] <= 1.0 for r in trust["records"])
    assert "## Trust one level up" in "\n".join(trust_markdown(trust))
    few = trust_section(flat[:10], n_splits=3)
    assert "10 replayed grasps" in few["skipped"] and "records" not in few
    # grasps the hand did not close on have no energies: they are left out and counted, the
    # features stay
    unclosed = [{**r, "energy_contact": None, "epsilon": None} for r in flat[:8]]
    trust = trust_section([*unclosed, *flat[8:]], n_splits=3)
    assert trust["features"] == ["energy_contact", "epsilon"]
    assert trust["n_rows"] == 82 and trust["n_without_features"] == 8


def test_graspsim_trust_reads_a_comparison_leaving_out_unreplayed_grasps(tmp_path, capsys):
    import pyarrow as pa

    rng = np.random.default_rng(5)
    q = rng.uniform(0, 1, 80)
    rows = {"sim_success_rate": [*q.tolist(), None],
            "physical_success": [*(q + rng.normal(0, 0.2, 80) > 0.5).tolist(), True],
            "energy_contact": [*(40 - 30 * q).tolist(), None],
            "epsilon": [*(0.1 * q + rng.normal(0, 0.01, 80)).tolist(), None]}
    path = tmp_path / "compare.parquet"
    pq.write_table(pa.table(rows), path)
    argv = ["trust", str(path), "--truth", "physical_success", "--surrogate",
            "sim_success_rate", "--threshold", "0.8", "--higher-is-success", "--features",
            "energy_contact,epsilon", "--splits", "2", "--json"]
    assert main(argv) == 2  # a grasp that was not replayed has no values: refused ...
    assert "missing values" in capsys.readouterr().err
    assert main([*argv, "--drop-nonfinite"]) == 0  # ... unless left out
    records = json.loads(capsys.readouterr().out)["results"]
    assert {r["surrogate"] for r in records} == {"sim_success_rate"}
    assert all(r["n_splits"] + r["skipped_splits"] == 2 for r in records)


def test_the_worst_disagreements_are_drawn_at_their_recorded_pose(tmp_path, user_objects):
    from graspsim.assets.objects import build_user_mesh
    from graspsim.report.physical_gallery import disagreement_gallery, worst_disagreements
    from graspsim.sim import ShakeConfig

    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
    build_user_mesh(mesh, mass=0.1, name="box_panda", grids=False)
    rows = [_row("pinch", [0.0, 0.0, 0.07], False, mesh), _row("miss", [0.0, 0.2, 0.07], False,
                                                               mesh)]
    flat = [{**r, "sim_label": label, "sim_success_rate": rate}
            for r, label, rate in ((rows[0], True, 1.0), (rows[1], False, 0.0))]
    assert [r["trial_id"] for r in worst_disagreements(flat)] == ["pinch"]  # the miss agrees
    gallery = disagreement_gallery(flat, rows, tmp_path / "gallery", ShakeConfig())
    assert gallery["trials"] == ["pinch"] and gallery["failed"] == []
    assert (tmp_path / "gallery.png").stat().st_size > 1000
    assert disagreement_gallery([flat[1]], rows, tmp_path / "none", ShakeConfig())["figure"] \
        is None


def test_a_hand_written_csv_is_imported_and_compared(tmp_path, user_objects):
    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
    w, x, y, z = DOWN
    (tmp_path / "trials.csv").write_text(
        "object,mesh,mass,object_x,object_y,object_z,object_qw,object_qx,object_qy,object_qz,"
        "hand,hand_x,hand_y,hand_z,hand_qw,hand_qx,hand_qy,hand_qz,grasped,stability,setup\n"
        f"box_csv,box.stl,0.1,0,0,0.045,1,0,0,0,parallel_jaw,0,0,0.07,{w},{x},{y},{z},1,1,lab\n"
        f"box_csv,box.stl,0.1,0,0,0.045,1,0,0,0,parallel_jaw,0,0.2,0.07,{w},{x},{y},{z},0,0,lab\n")
    table = tmp_path / "trials.parquet"
    assert main(["physical", "import", "csv", str(tmp_path / "trials.csv"), "--out", str(table),
                 "--no-frame-check"]) == 0
    out = tmp_path / "compare"
    assert main(["physical", "compare", str(table), "--out", str(out), "--trials", "2",
                 "--workers", "1", "--protocol", "shake"]) == 0
    summary = json.loads((out / "compare.json").read_text())
    assert summary["n_replayed"] == 2 and summary["confusion"] == {"tp": 1, "fp": 0, "fn": 0,
                                                                   "tn": 1}
    assert summary["settings"]["protocol"] == "shake" and "shake" not in summary
    assert summary["stability"]["n"] == 0  # graspsim's shake has no waypoints
    assert [r["planner"] for r in summary["per_planner"]] == ["lab"]


def test_a_pose_offset_moves_every_hand_and_a_bad_protocol_is_refused(tmp_path):
    from graspsim.errors import GraspsimError
    from graspsim.physical.job import offset_row, run_compare

    row = _row("pinch", [0.0, 0.0, 0.07], True, "box.stl")
    assert offset_row(row, (0.0, 0.2, -0.01))["hand_pos"] == pytest.approx([0.0, 0.2, 0.06])
    assert offset_row(row, (0.0, 0.0, 0.0)) is row
    with pytest.raises(GraspsimError, match="unknown replay protocol 'wobble'"):
        run_compare(tmp_path / "none.parquet", tmp_path / "out", protocol="wobble")


def test_an_open_mesh_is_replayed_as_its_hull_only_where_the_hull_fits(tmp_path, user_objects):
    from graspsim.physical.replay import ReplayError, build_object, hull_note

    def opened(mesh):  # a hole trimesh cannot fill: every face past x = 0.02 m taken away
        mesh = mesh.subdivide().subdivide()
        return trimesh.Trimesh(mesh.vertices, mesh.faces[mesh.triangles_center[:, 0] < 0.02])

    box = trimesh.creation.box(extents=(0.05, 0.07, 0.09))
    opened(box).export(tmp_path / "open_box.stl")
    model = build_object("open_box", tmp_path / "open_box.stl", 0.1)
    note = hull_note("open_box")
    assert note["max"] < 1e-6 and model.mass == pytest.approx(0.1)
    assert np.allclose(sorted(model.mesh.extents), [0.05, 0.07, 0.09])  # the whole box
    # a ring, opened: its hull fills the hole (80% of the rings' vertices far off its surface)
    ring = trimesh.creation.torus(major_radius=0.04, minor_radius=0.01)
    opened(ring).export(tmp_path / "open_ring.stl")
    with pytest.raises(ReplayError, match="convex hull does not fit"):
        build_object("open_ring", tmp_path / "open_ring.stl", 0.1)


def test_compliant_pads_as_a_prior_are_the_soft_trials_themselves(tmp_path, user_objects):
    # a trial drawn soft is the same trial (the same perturbation) with soft pads: run alone by
    # index it reproduces the runner's own trial, and the merged result holds the soft
    # outcome where drawn and the stiff one elsewhere
    from graspsim.assets.objects import build_user_mesh, load
    from graspsim.errors import GraspsimError
    from graspsim.physical.priors import run_trials, soft_trials, with_trials
    from graspsim.physical.replay import replay, stage
    from graspsim.physical.setup import GRASPA_PANDA
    from graspsim.sim import ShakeConfig

    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
    build_user_mesh(mesh, mass=0.1, name="box_panda", grids=False)
    model = load("box_panda")
    row = _row("pinch", [0.0, 0.0, 0.07], True, mesh)
    config = ShakeConfig.preset("lean")
    stiff = stage(row, config, GRASPA_PANDA, None, model)
    soft = stage(row, config, GRASPA_PANDA.overridden(soft_contact=True), None, model)
    result = stiff.runner.shake(stiff.grasp, 4, 3, with_closed=False)
    alone = run_trials(stiff.runner, stiff.grasp, [0, 1, 2, 3], 3)
    assert [o.slip_total for o in alone] == [o.slip_total for o in result.trials]
    softer = run_trials(soft.runner, soft.grasp, [0, 1, 2, 3], 3)
    assert [o.slip_total for o in softer] != [o.slip_total for o in alone]  # pads matter
    drawn = soft_trials(4, 0.5, 3)
    assert 0 < sum(drawn) < 4  # this seed mixes them
    merged = with_trials(result, {i: softer[i] for i in range(4) if drawn[i]})
    assert [o.slip_total for o in merged.trials] == [
        (softer if d else alone)[i].slip_total for i, d in enumerate(drawn)]
    # through the replay: soft_prior 1 is the all-soft replay; 0.5 softens the drawn trials
    every = replay(row, config, 4, 3, model=model, scored=False, check_poses=False,
                   setup=GRASPA_PANDA.overridden(soft_prior=1.0))
    all_soft = replay(row, config, 4, 3, model=model, scored=False, check_poses=False,
                      setup=GRASPA_PANDA.overridden(soft_contact=True))
    assert every["soft_trials"] == 4 and every["sim_statuses"] == all_soft["sim_statuses"]
    half = replay(row, config, 4, 3, model=model, scored=False, check_poses=False,
                  setup=GRASPA_PANDA.overridden(soft_prior=0.5))
    assert half["soft_trials"] == sum(drawn)
    with pytest.raises(GraspsimError, match="soft_prior must be a probability"):
        GRASPA_PANDA.overridden(soft_prior=1.5)
