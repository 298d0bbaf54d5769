"""The physical-trial table, the GRASPA importer and the CSV importer (graspsim.physical).

Parser and refusal tests build small GRASPA-format trees and CSVs in tmp_path and always run;
the real-data tests read GRASPA from ``$GRASPSIM_PHYSICAL_DIR`` or ``/work/shared/physical``
and are skipped where it is absent (a clean clone).
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import trimesh

from graspsim.cli import main
from graspsim.physical import (
    COLUMNS,
    FORMAT,
    YCB_MASSES,
    PhysicalTrialError,
    read_csv_trials,
    read_graspa,
    read_trials,
    write_trials,
)
from graspsim.physical.graspa import rotation_part, snake_name
from graspsim.physical.table import infer_waypoints, waypoint_candidates
from graspsim.rotations import quat_to_mat

LAYOUTS = Path("data/scenes/grasping/3D_scenes")


def _rot_z(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def _matrix_xml(m: np.ndarray, decimals: int | None = None) -> str:
    fmt = (lambda v: repr(float(v))) if decimals is None else (lambda v: f"{v:.{decimals}f}")
    rows = "".join(f'<row{i + 1} ' + " ".join(f'c{j + 1}="{fmt(m[i, j])}"' for j in range(4))
                   + "/>" for i in range(4))
    return f"<Transform><Matrix4x4>{rows}</Matrix4x4></Transform>"


def _pose_mm(rot, pos_mm) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, pos_mm
    return m


def _object(benchmark: Path, folder: str, extents=(0.06, 0.04, 0.03), mesh: bool = True) -> None:
    d = benchmark / "data/objects/YCB" / folder
    d.mkdir(parents=True, exist_ok=True)
    (d / "nontextured.xml").write_text(
        f'<ManipulationObject name="{folder}"><Visualization><File type="inventor">'
        "./nontextured.stl</File><UseAsCollisionModel/></Visualization></ManipulationObject>")
    if mesh:
        trimesh.creation.box(extents=extents).export(d / "nontextured.stl")


def _layout(benchmark: Path, name: str, objects: dict[str, tuple[str, np.ndarray]],
            decimals: int | None = None) -> None:
    body = "".join(
        f"<ManipulationObject name='{graspa}'><File>data/objects/YCB/{folder}/nontextured.xml"
        f"</File><GlobalPose>{_matrix_xml(pose, decimals)}</GlobalPose></ManipulationObject>"
        for graspa, (folder, pose) in objects.items())
    table = ("<Obstacle name='Table'><GlobalPose><Transform><Matrix4x4><row1 c1='1' c2='0' "
             "c3='0' c4='0'/><row2 c1='0=' c2='1' c3='0' c4='0'/></Matrix4x4></Transform>"
             "</GlobalPose></Obstacle>")  # GRASPA's own typo '0=' in an obstacle: not read
    path = benchmark / LAYOUTS / f"{name}.xml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'<?xml version="1.0"?><Scene name="{name}">{body}{table}</Scene>')


def _grasp_file(path: Path, folder: str, grasps: list[tuple[np.ndarray, int, float]]) -> Path:
    """A GRASPA grasp file: per grasp (4x4 transform in mm, Grasped 0/1, GraspStability)."""
    sets = "".join(f'<Grasp name="Grasp {k}" quality="0">{_matrix_xml(m)}</Grasp>'
                   for k, (m, _, _) in enumerate(grasps))
    lifted = "".join(f'<Grasp name="Grasp {k}" quality="{g}"/>' for k, (_, g, _) in
                     enumerate(grasps))
    stable = "".join(f'<Grasp name="Grasp {k}" quality="{s}"/>' for k, (_, _, s) in
                     enumerate(grasps))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        f'<grasp_data><ManipulationObject name="{folder}"><GraspSet EndEffector="Panda Hand" '
        f'RobotType="Panda" name="Benchmark_Layout_0">{sets}</GraspSet></ManipulationObject>'
        f'<Graspable quality="1"/><Grasped>{lifted}</Grasped><GraspStability>{stable}'
        "</GraspStability></grasp_data>")
    return path


#: The grasp transform: approach (z) straight down onto the object, tcp at 15 mm height.
DOWN = np.diag([1.0, -1.0, -1.0])


@pytest.fixture
def graspa(tmp_path):
    """A small GRASPA tree: layouts 0 and 3, three planners, a raw_grasps copy."""
    bench, results = tmp_path / "benchmark", tmp_path / "results" / "experiment_data" / "panda"
    _object(bench, "gelatin_box")
    _object(bench, "foam_brick")
    box_pose = _pose_mm(_rot_z(30), (-200.0, 100.0, 15.0))
    brick_pose = _pose_mm(_rot_z(-45), (-300.0, 150.0, 15.0))
    _layout(bench, "layout_0", {"YcbGelatinBox": ("gelatin_box", box_pose)})
    _layout(bench, "layout_3", {"YcbFoamBrick": ("foam_brick", brick_pose),
                                "YcbGelatinBox": ("gelatin_box", box_pose)})
    hand = _pose_mm(_rot_z(30) @ DOWN, (-200.0, 100.0, 15.0))
    _grasp_file(results / "panda-gpd/grasps_data/layout_0/YcbGelatinBox_grasp.xml",
                "gelatin_box", [(hand, 1, 1.0), (hand, 1, 0.25), (hand, 0, 0.0)])
    _grasp_file(results / "panda-gpd/grasps_data/layout_3/YcbFoamBrick_grasp.xml",
                "foam_brick", [(hand, 1, 1.0)])
    _grasp_file(results / "panda-graspnet-1/grasps_data/layout_0/YcbGelatinBox_grasp.xml",
                "gelatin_box", [(hand, 1, 1.0), (hand, 0, 0.0)])
    _grasp_file(results / "panda-graspnet-2/grasps_data/layout_3/YcbGelatinBox_grasp.xml",
                "gelatin_box", [(hand, 1, 0.8), (hand, 1, 1.0)])
    _grasp_file(results / "panda-graspnet-2/grasps_data/layout_3/YcbFoamBrick_grasp.xml",
                "foam_brick", [])
    # GRASPA's raw_grasps tree holds copies of the same grasps: never read
    _grasp_file(results / "raw_grasps/gpd/layout_0/YcbGelatinBox_grasp.xml", "gelatin_box",
                [(hand, 1, 1.0), (hand, 1, 0.25), (hand, 0, 0.0)])
    return bench, results, hand, box_pose


def test_read_graspa_converts_every_layout_and_planner(graspa):
    bench, results, hand, box_pose = graspa
    rows, report = read_graspa(bench, results)
    ids = [r["trial_id"] for r in rows]
    assert ids == ["graspa/gpd/layout_0/gelatin_box/0", "graspa/gpd/layout_0/gelatin_box/1",
                   "graspa/gpd/layout_0/gelatin_box/2", "graspa/gpd/layout_3/foam_brick/0",
                   "graspa/graspnet-1/layout_0/gelatin_box/0",
                   "graspa/graspnet-1/layout_0/gelatin_box/1",
                   "graspa/graspnet-2/layout_3/gelatin_box/0",
                   "graspa/graspnet-2/layout_3/gelatin_box/1"]
    assert report["rows"] == 8 and report["layouts"] == ["layout_0", "layout_3"]
    assert report["per_setup"] == {"gpd": 4, "graspnet-1": 2, "graspnet-2": 2}
    assert report["per_object"] == {"foam_brick": 1, "gelatin_box": 7}
    assert len(report["empty_files"]) == 1 and "YcbFoamBrick" in report["empty_files"][0]
    first = rows[0]
    assert first["mass"] == YCB_MASSES["gelatin_box"] == 0.097
    assert first["hand"] == "parallel_jaw" and first["hand_frame"] == "tcp"
    assert Path(first["mesh"]).name == "nontextured.stl" and Path(first["mesh"]).is_file()
    np.testing.assert_allclose(first["object_pos"], [-0.2, 0.1, 0.015])  # mm -> m
    np.testing.assert_allclose(first["hand_pos"], hand[:3, 3] / 1000)
    np.testing.assert_allclose(quat_to_mat(first["hand_quat"]), hand[:3, :3], atol=1e-12)
    np.testing.assert_allclose(quat_to_mat(first["object_quat"]), box_pose[:3, :3], atol=1e-12)
    assert [r["physical_success"] for r in rows[:3]] == [True, False, False]
    # waypoints: the file's 0.25 decides gpd's 1.0 and 0.0; graspnet-1 has only 0 and 1 (no
    # count); graspnet-2's 0.8 is fifths
    assert [r["stability_waypoints"] for r in rows] == [4, 4, 4, 4, None, None, 5, 5]
    assert report["stability_waypoints"] == {"gpd": [4], "graspnet-1": [None],
                                             "graspnet-2": [5]}
    assert report["physical_success_share"] == pytest.approx(4 / 8)


def test_a_second_copy_of_a_results_tree_counts_once_and_a_conflicting_one_is_refused(graspa):
    bench, results, hand, _ = graspa
    copy = results / "copy/panda-gpd/grasps_data/layout_0/YcbGelatinBox_grasp.xml"
    _grasp_file(copy, "gelatin_box", [(hand, 1, 1.0), (hand, 1, 0.25), (hand, 0, 0.0)])
    rows, report = read_graspa(bench, results)
    assert len(rows) == 8 and len(report["duplicates_skipped"]) == 3
    _grasp_file(copy, "gelatin_box", [(hand, 0, 0.0)])
    with pytest.raises(PhysicalTrialError, match="another pose or outcome"):
        read_graspa(bench, results)


def test_rounded_rotations_are_projected_and_the_correction_reported(graspa):
    bench, results, _, box_pose = graspa
    _layout(bench, "layout_0", {"YcbGelatinBox": ("gelatin_box", box_pose)}, decimals=4)
    rows, report = read_graspa(bench, results)
    corrections = report["rotation_corrections"]
    assert 1e-7 < corrections["layout_max"] < 1e-4
    assert any(c["where"] == "layout_0/YcbGelatinBox" for c in corrections["corrected"])
    rot = quat_to_mat(rows[0]["object_quat"])
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    nearest, size = rotation_part(np.round(_rot_z(30), 4), "here")
    assert np.linalg.det(nearest) == pytest.approx(1.0) and 0 < size < 1e-4


@pytest.mark.parametrize("bad", [np.diag([1.0, 1.0, -1.0]), 1.1 * np.eye(3),
                                 np.array([[1.0, 0.2, 0], [0, 1, 0], [0, 0, 1]])])
def test_a_pose_that_is_not_a_rotation_is_refused_naming_file_and_grasp(graspa, bad):
    bench, results, _, _ = graspa
    path = _grasp_file(results / "panda-gpd/grasps_data/layout_0/YcbGelatinBox_grasp.xml",
                       "gelatin_box", [(_pose_mm(_rot_z(0), (0, 0, 15)), 1, 1.0),
                                       (_pose_mm(bad, (0, 0, 15)), 1, 1.0)])
    with pytest.raises(PhysicalTrialError, match="not a rotation") as info:
        read_graspa(bench, results)
    assert str(path) in str(info.value) and "'Grasp 1'" in str(info.value)
    assert "fix the matrix" in str(info.value)


def test_an_object_without_a_mass_needs_the_masses_file(graspa, tmp_path):
    bench, results, hand, box_pose = graspa
    _object(bench, "toy_widget")
    _layout(bench, "layout_5", {"YcbToyWidget": ("toy_widget", box_pose)})
    _grasp_file(results / "panda-gpd/grasps_data/layout_5/YcbToyWidget_grasp.xml",
                "toy_widget", [(hand, 1, 1.0)])
    with pytest.raises(PhysicalTrialError, match="toy_widget.*--masses") as info:
        read_graspa(bench, results)
    assert "YcbToyWidget_grasp.xml" in str(info.value)
    masses = tmp_path / "masses.csv"
    masses.write_text("object,mass_kg\ntoy_widget,0.25\n")
    rows, report = read_graspa(bench, results, masses=masses)
    assert [r["mass"] for r in rows if r["object"] == "toy_widget"] == [0.25]
    assert report["masses_from_file"] == ["toy_widget"]
    masses.write_text("object,mass_kg\ntoy_widget,-1\n")
    with pytest.raises(PhysicalTrialError, match="line 2.*not a positive"):
        read_graspa(bench, results, masses=masses)


def test_a_missing_mesh_is_refused_naming_it(graspa):
    bench, results, _, _ = graspa
    (bench / "data/objects/YCB/foam_brick/nontextured.stl").unlink()
    with pytest.raises(PhysicalTrialError, match="foam_brick/nontextured.stl does not exist") \
            as info:
        read_graspa(bench, results)
    assert "layout_3.xml" in str(info.value) and "--benchmark" in str(info.value)


def test_graspa_refusals_name_the_grasp_and_the_fix(graspa, tmp_path):
    bench, results, hand, _ = graspa
    path = results / "panda-gpd/grasps_data/layout_0/YcbGelatinBox_grasp.xml"
    _grasp_file(path, "gelatin_box", [(hand, 1, 0.3)])
    with pytest.raises(PhysicalTrialError, match="'Grasp 0'.*quarters or fifths"):
        read_graspa(bench, results)
    _grasp_file(path, "gelatin_box", [(hand, 2, 1.0)])
    with pytest.raises(PhysicalTrialError, match="not 0 or 1"):
        read_graspa(bench, results)
    _grasp_file(path, "gelatin_box", [(hand, 1, 1.0)])
    _grasp_file(results / "panda-gpd/grasps_data/layout_9/YcbGelatinBox_grasp.xml",
                "gelatin_box", [(hand, 1, 1.0)])
    with pytest.raises(PhysicalTrialError, match="layout_9.xml does not exist"):
        read_graspa(bench, results)
    with pytest.raises(PhysicalTrialError, match="no <robot>-<planner>"):
        read_graspa(bench, tmp_path / "nothing")


def test_names_and_waypoint_rules():
    assert snake_name("YcbMustardBottle") == "mustard_bottle"
    assert snake_name("YcbBanana") == "banana"
    assert waypoint_candidates(0.5) == (4,) and waypoint_candidates(0.6) == (5,)
    assert waypoint_candidates(1.0) == (4, 5) and waypoint_candidates(0.3) == ()
    # a file's deciding value wins over its planner's; a mixed planner decides nothing
    values = [1.0, 0.25, 1.0, 0.4, 0.0, 0.0]
    files = ["a", "a", "b", "b", "c", "d"]
    planners = ["p", "p", "p", "p", "p", "q"]
    assert infer_waypoints(values, [files, planners]) == [4, 4, 5, 5, None, None]
    assert infer_waypoints([0.0, 0.75], [["x", "x"]]) == [4, 4]


def _rows(n: int = 2) -> list[dict]:
    return [{"trial_id": f"csv/t/{k}", "source": "csv", "setup": "s", "layout": "", "object":
             "banana", "mesh": "/m.stl", "mass": 0.066, "object_pos": [0.0, 0.0, 0.0],
             "object_quat": [1.0, 0.0, 0.0, 0.0], "hand": "parallel_jaw", "hand_frame": "tcp",
             "hand_pos": [0.0, 0.0, 0.1], "hand_quat": [0.0, 1.0, 0.0, 0.0], "trials": 1,
             "grasped": True, "stability": 1.0, "stability_waypoints": None,
             "physical_success": True} for k in range(n)]


def test_the_table_round_trips_with_units_and_format(tmp_path):
    path = write_trials(_rows(), tmp_path / "sub" / "trials.parquet")
    table = read_trials(path)
    assert table.column_names == list(COLUMNS) and table.num_rows == 2
    assert table.schema.metadata[b"graspsim.format"] == FORMAT.encode()
    assert table.schema.field("mass").metadata[b"unit"] == b"kg"
    assert table.schema.field("hand_pos").metadata[b"unit"] == b"m"
    assert b"tcp" in table.schema.field("hand_frame").metadata[b"description"]
    assert table.to_pylist() == _rows()
    assert [p.name for p in path.parent.iterdir()] == ["trials.parquet"]


def test_writing_is_atomic_and_refuses_bad_rows(tmp_path):
    path = write_trials(_rows(), tmp_path / "trials.parquet")
    before = path.read_bytes()
    bad = _rows(3)
    bad[1]["physical_success"] = False  # grasped and stability 1: it is a success
    bad[2]["trial_id"] = bad[0]["trial_id"]
    with pytest.raises(PhysicalTrialError, match="2 bad row") as info:
        write_trials(bad, path)
    assert "does not match" in str(info.value) and "duplicate trial_id" in str(info.value)
    unwritable = _rows()
    unwritable[0]["mass"] = "heavy"
    with pytest.raises(PhysicalTrialError, match="do not fit"):
        write_trials(unwritable, path)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == [path.name]
    with pytest.raises(PhysicalTrialError, match="missing columns"):
        write_trials([{"trial_id": "x"}], path)


def test_read_trials_refuses_other_parquet_files(tmp_path):
    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"a": [1]}), other)
    with pytest.raises(PhysicalTrialError, match="not a graspsim physical-trial table"):
        read_trials(other)
    with pytest.raises(PhysicalTrialError, match="no such file"):
        read_trials(tmp_path / "none.parquet")


def _csv(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def _csv_row(**changes) -> dict:
    row = {"object": "gelatin_box", "mesh": "box.stl", "mass": "", "object_x": "0.1",
           "object_y": "0.2", "object_z": "0.015", "object_qw": "1", "object_qx": "0",
           "object_qy": "0", "object_qz": "0", "hand": "parallel_jaw", "hand_x": "0.1",
           "hand_y": "0.2", "hand_z": "0.02", "hand_qw": "0", "hand_qx": "1", "hand_qy": "0",
           "hand_qz": "0", "grasped": "1", "stability": "1.0", "setup": "lab"}
    row.update(changes)
    return row


def test_read_csv_trials(tmp_path):
    trimesh.creation.box(extents=(0.06, 0.04, 0.03)).export(tmp_path / "box.stl")
    path = _csv(tmp_path / "trials.csv", [
        _csv_row(), _csv_row(stability="0.75", grasped="true"),
        _csv_row(object="widget", mass="0.3", grasped="0", stability="0", setup="other",
                 object_qw="0.7071068", object_qz="0.7071068")])
    rows, report = read_csv_trials(path)
    assert [r["trial_id"] for r in rows] == ["csv/trials/1", "csv/trials/2", "csv/trials/3"]
    assert [r["mass"] for r in rows] == [0.097, 0.097, 0.3]
    assert [r["stability_waypoints"] for r in rows] == [4, 4, None]
    assert [r["physical_success"] for r in rows] == [True, False, False]
    assert rows[0]["mesh"] == str((tmp_path / "box.stl").resolve())
    assert rows[0]["hand_frame"] == "tcp" and rows[0]["source"] == "csv"
    np.testing.assert_allclose(np.linalg.norm(rows[2]["object_quat"]), 1.0, atol=1e-12)
    assert report["rows"] == 3 and report["per_setup"] == {"lab": 2, "other": 1}
    read_trials(write_trials(rows, tmp_path / "t.parquet"))


@pytest.mark.parametrize("change, message", [
    ({"object_qw": "2"}, "row 2 \\(line 3\\): object_qw..qz has norm 2"),
    ({"mesh": "missing.stl"}, "row 2 \\(line 3\\): mesh file .*missing.stl does not exist"),
    ({"object": "widget"}, "row 2 \\(line 3\\): object 'widget' has no mass"),
    ({"object": "Widget"}, "row 2 \\(line 3\\): object 'Widget': give a graspsim-style name"),
    ({"grasped": "yes"}, "row 2 \\(line 3\\): grasped 'yes'"),
    ({"stability": "1.5"}, "row 2 \\(line 3\\): stability 1.5"),
    ({"hand_z": "nan"}, "row 2 \\(line 3\\): hand_z is nan"),
    ({"hand_frame": "palm"}, "row 2 \\(line 3\\): hand_frame 'palm'"),
    ({"stability_waypoints": "5", "stability": "0.25"}, "row 2: stability_waypoints '5'"),
    ({"trial_id": "same"}, "trial_id\\(s\\) \\['same'\\] occur more than once"),
])
def test_csv_refusals_name_the_row(tmp_path, change, message):
    trimesh.creation.box(extents=(0.06, 0.04, 0.03)).export(tmp_path / "box.stl")
    first = _csv_row(trial_id="same") if "trial_id" in change else _csv_row()
    path = _csv(tmp_path / "trials.csv", [{**first, **{k: "" for k in change
                                                        if k not in first}},
                                          _csv_row(**change)])
    with pytest.raises(PhysicalTrialError, match=message) as info:
        read_csv_trials(path)
    assert str(path) in str(info.value)


def test_csv_columns_are_checked(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("object,mesh,colour\nbanana,b.stl,red\n")
    with pytest.raises(PhysicalTrialError, match="unknown columns \\['colour'\\]"):
        read_csv_trials(path)


def test_the_import_commands(graspa, tmp_path, capsys):
    bench, results, _, _ = graspa
    out = tmp_path / "graspa.parquet"
    code = main(["physical", "import", "graspa", "--benchmark", str(bench), "--results",
                 str(results), "--out", str(out), "--json"])
    printed = json.loads(capsys.readouterr().out)
    assert code == 0 and read_trials(out).num_rows == 8
    assert printed["import"]["rows"] == 8 and printed["frames"]["chosen"] == "tcp"
    assert printed["frames"]["agrees"] is True
    trimesh.creation.box(extents=(0.06, 0.04, 0.03)).export(tmp_path / "box.stl")
    table = _csv(tmp_path / "trials.csv", [_csv_row(), _csv_row(grasped="0", stability="0")])
    code = main(["physical", "import", "csv", str(table), "--out", str(tmp_path / "c.parquet"),
                 "--no-frame-check"])
    text = capsys.readouterr().out
    assert code == 0 and "2 physical trials" in text and "physical_success: 1 of 2" in text
    bad = _csv(tmp_path / "bad.csv", [_csv_row(grasped="maybe")])
    assert main(["physical", "import", "csv", str(bad), "--out", str(tmp_path / "x.parquet"),
                 "--no-frame-check"]) == 2
    assert "row 1 (line 2)" in capsys.readouterr().err
    assert not (tmp_path / "x.parquet").exists()


# -- the real GRASPA data ------------------------------------------------------------------------


def _graspa_dir() -> Path:
    root = Path(os.environ.get("GRASPSIM_PHYSICAL_DIR", "/work/shared/physical")) / "graspa"
    if not (root / "benchmark").is_dir() or not (root / "results").is_dir():
        pytest.skip(f"GRASPA's physical trials are not at {root} (set GRASPSIM_PHYSICAL_DIR to "
                    "the folder holding graspa/benchmark and graspa/results)")
    return root


@pytest.fixture(scope="module")
def real():
    root = _graspa_dir()
    # the whole results folder: its raw_grasps tree (copies of the same grasps) is beside
    return root, *read_graspa(root / "benchmark", root / "results", masses=root / "masses.csv")


def test_real_graspa_counts(real):
    root, rows, report = real
    assert len(rows) == 335 and len({r["trial_id"] for r in rows}) == 335
    assert report["layouts"] == ["layout_0", "layout_1"]
    assert report["per_layout"] == {"layout_0": 145, "layout_1": 190}
    assert sorted(report["per_object"]) == sorted(YCB_MASSES)
    assert report["per_setup"] == {"dexnet": 55, "gpd": 55, "graspnet-1": 45, "graspnet-2": 60,
                                   "graspnet-3": 60, "graspnet-4": 60}
    assert report["physical_successes"] == 231
    assert report["physical_success_share"] == pytest.approx(0.69, abs=0.005)
    assert len(report["empty_files"]) == 5 and report["duplicates_skipped"] == []
    # the raw_grasps tree holds copies of the same 335 grasps: read too, they would count twice
    copies = list((root / "results").glob("**/raw_grasps/**/*_grasp.xml"))
    assert sum(p.read_text().count("<Grasp Creation") for p in copies) == 335
    assert report["files"] == len(copies) == 72
    panda = read_graspa(root / "benchmark", root / "results" / "experiment_data" / "panda")[0]
    assert [r["trial_id"] for r in panda] == [r["trial_id"] for r in rows]


def test_real_graspa_values(real):
    root, rows, report = real
    masses = {r["object"]: float(r["mass_kg"])
              for r in csv.DictReader(open(root / "masses.csv"))}
    assert masses == YCB_MASSES  # the constants are the published masses
    assert all(r["mass"] == YCB_MASSES[r["object"]] for r in rows)
    assert report["stability_waypoints"] == {"dexnet": [4], "gpd": [4], "graspnet-1": [None],
                                             "graspnet-2": [5], "graspnet-3": [5],
                                             "graspnet-4": [5]}
    corrections = report["rotation_corrections"]
    assert 1e-6 < corrections["layout_max"] < 1e-4 and corrections["grasp_max"] < 1e-12
    # metres (not mm) above the board; a few hammer grasps put the tcp up to 7 mm below it
    assert all(-0.01 < r["hand_pos"][2] < 0.3 for r in rows)
    assert min(r["hand_pos"][2] for r in rows) < 0
    assert sum(r["grasped"] for r in rows) == 248
