"""Physical trials from GRASPA's result files and from a plain CSV, as physical-trial rows.

GRASPA (Bottarel et al., "GRASPA 1.0: GRASPA is a Robot Arm graSping Performance benchmArk",
IEEE RA-L 2020): :func:`read_graspa` reads the benchmark's layouts
(``BENCHMARK/data/scenes/grasping/3D_scenes/layout_N.xml``: each object's pose, a 4x4 transform
in millimetres in the board frame, and its mesh, ``data/objects/YCB/<name>/nontextured.xml``
naming ``nontextured.stl``) and every planner's grasps under RESULTS
(``**/<robot>-<planner>/grasps_data/layout_N/Ycb<Name>_grasp.xml``: per grasp the 4x4 transform
in millimetres of the "Panda Hand" end effector in the board frame, ``<Grasped>`` quality 0/1
and ``<GraspStability>`` quality). Only the ``grasps_data`` trees are read: GRASPA's
``raw_grasps`` tree holds copies of the same grasps, and a grasp met twice (same planner, layout,
object and grasp name) counts once. Millimetres end here: the rows are in metres. A pose's
rotation must be orthonormal within :data:`ROTATION_TOLERANCE` with determinant +1; GRASPA prints
some with 4 decimals, so each is projected onto the nearest rotation (SVD) and the size of the
correction is reported. The hand pose is stored as GRASPA gives it, with ``hand_frame`` =
:data:`GRASPA_HAND_FRAME`: the tcp, the convention
:func:`~graspsim.physical.frames.convention_report` finds GRASPA's poses to follow (the object
between the open fingers in 97% of the grasped trials, the hand never below the board). Masses:
:data:`YCB_MASSES`; other objects need a masses CSV (columns ``object,mass_kg``).

The trial CSV (:func:`read_csv_trials`): one row per physical trial, a header line, comma
separated. Columns (SI: metres, kilograms; quaternions w x y z; the world frame is the work
surface, z up, surface at z = 0; see :mod:`graspsim.physical.table`):

- ``object``: graspsim-style name (lower case, e.g. ``mustard_bottle``);
- ``mesh``: the object's mesh file, coordinates in metres (a relative path is from the CSV's
  folder);
- ``mass``: kg (may be empty for an object of :data:`YCB_MASSES`);
- ``object_x object_y object_z object_qw object_qx object_qy object_qz``: the mesh frame's pose;
- ``hand``: graspsim hand name (``parallel_jaw`` for the Franka Panda hand);
- ``hand_x hand_y hand_z hand_qw hand_qx hand_qy hand_qz``: the hand's pose;
- ``grasped``: 1/0 (or true/false): the object was lifted;
- ``stability``: 0..1, the share of the stability waypoints the object stayed held at;
- optional: ``trial_id`` (default ``csv/<file stem>/<row>``), ``setup`` and ``layout`` (default
  empty), ``hand_frame`` (``tcp``, the default, or ``root``), ``trials`` (default 1),
  ``stability_waypoints`` (4 or 5; inferred from the values of the same ``setup`` otherwise).

Every refusal is a :class:`PhysicalTrialError` naming the file, the grasp or row, and the fix.
"""

from __future__ import annotations

import csv
import math
import os
import re
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import numpy as np

from graspsim.physical.table import (
    HAND_FRAMES,
    PhysicalTrialError,
    infer_waypoints,
    is_physical_success,
    waypoint_candidates,
)
from graspsim.rotations import mat_to_quat

#: The YCB objects' published masses, kg (Calli et al., "The YCB object and model set: towards
#: common benchmarks for manipulation research", ICAR 2015; GRASPA records none).
YCB_MASSES: dict[str, float] = {
    "banana": 0.066, "mustard_bottle": 0.603, "potted_meat_can": 0.370, "gelatin_box": 0.097,
    "foam_brick": 0.028, "hammer": 0.665, "tennis_ball": 0.058, "chips_can": 0.205,
    "cracker_box": 0.411,
}
#: Rotation corrections (largest entry) below this are rounding noise, not listed one by one.
CORRECTION_LISTED = 1e-9
#: GRASPA's unit of length, in metres.
MM = 1e-3
#: Largest entry of |R^T R - I| accepted as a rotation (before the projection onto one).
ROTATION_TOLERANCE = 1e-3
#: The hand point GRASPA's grasp transform places (frames.convention_report checks it).
GRASPA_HAND_FRAME = "tcp"
#: graspsim's hand for GRASPA's "Panda Hand".
GRASPA_HAND = "parallel_jaw"
LAYOUTS_SUBDIR = Path("data/scenes/grasping/3D_scenes")
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf")


def snake_name(graspa_name: str) -> str:
    """GRASPA's object name as graspsim's: ``YcbMustardBottle`` -> ``mustard_bottle``."""
    name = re.sub(r"^Ycb", "", graspa_name)
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower()


def read_masses(path: str | os.PathLike) -> dict[str, float]:
    """Masses (kg) from a CSV with columns ``object,mass_kg``."""
    path = Path(path)
    if not path.is_file():
        raise PhysicalTrialError(f"{path}: no such masses file; give a CSV with columns "
                                 "object,mass_kg")
    masses = {}
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        if set(reader.fieldnames or ()) != {"object", "mass_kg"}:
            raise PhysicalTrialError(f"{path}: columns {reader.fieldnames}; a masses file has "
                                     "exactly object,mass_kg")
        for row in reader:
            where = f"{path} line {reader.line_num}"
            masses[row["object"].strip()] = _positive(row["mass_kg"], where, "mass_kg")
    return masses


def _positive(text, where: str, what: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise PhysicalTrialError(f"{where}: {what} {text!r} is not a number; give kg, e.g. "
                                 "0.603") from None
    if not math.isfinite(value) or value <= 0:
        raise PhysicalTrialError(f"{where}: {what} {value} is not a positive number of kg")
    return value


def rotation_part(matrix, where: str) -> tuple[np.ndarray, float]:
    """(the nearest rotation to ``matrix`` (3, 3), the largest entry of the correction).

    PhysicalTrialError naming ``where`` unless ``matrix`` is orthonormal within
    :data:`ROTATION_TOLERANCE` with determinant +1."""
    rot = np.asarray(matrix, dtype=float)
    error = float(np.abs(rot.T @ rot - np.eye(3)).max())
    det = float(np.linalg.det(rot))
    if not np.isfinite(rot).all() or error > ROTATION_TOLERANCE or det <= 0:
        raise PhysicalTrialError(
            f"{where}: the pose's 3x3 part is not a rotation (|R^T R - I| up to {error:.3g}, "
            f"tolerance {ROTATION_TOLERANCE}; determinant {det:.4g}, must be +1): fix the "
            "matrix (a mirrored or scaled transform cannot place a rigid object)")
    u, _, vt = np.linalg.svd(rot)
    nearest = u @ vt
    return nearest, float(np.abs(nearest - rot).max())


def _matrix(element, where: str) -> np.ndarray:
    """The 4x4 ``<Matrix4x4>`` under ``element`` (GRASPA's rowN cM attributes)."""
    node = element.find(".//Matrix4x4") if element is not None else None
    if node is None:
        raise PhysicalTrialError(f"{where}: no <Transform><Matrix4x4>; give the pose as GRASPA's "
                                 "rows row1..row4 with attributes c1..c4")
    try:
        m = np.array([[float(node.find(f"row{i}").get(f"c{j}")) for j in range(1, 5)]
                      for i in range(1, 5)])
    except (AttributeError, TypeError, ValueError):
        raise PhysicalTrialError(f"{where}: a Matrix4x4 entry is missing or not a number; give "
                                 "row1..row4, each with c1..c4") from None
    if not np.allclose(m[3], (0, 0, 0, 1)):
        raise PhysicalTrialError(f"{where}: the matrix's last row is {m[3].tolist()}, not "
                                 "0 0 0 1: not a rigid transform")
    return m


def read_poses(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Every ``<ManipulationObject name=...>``'s 4x4 transform of a GRASPA scene file, by name
    (millimetres, as written; the camera-calibration and reaching tests' pose sets)."""
    path = Path(path)
    return {node.get("name", ""): _matrix(node, f"{path}: {node.get('name', '')!r}")
            for node in _parse(path).findall("ManipulationObject")}


def _pose_mm(element, where: str) -> tuple[list, list, float]:
    """(position m, quaternion w x y z, rotation correction) of a GRASPA pose in millimetres."""
    m = _matrix(element, where)
    rot, correction = rotation_part(m[:3, :3], where)
    return (m[:3, 3] * MM).tolist(), mat_to_quat(rot).tolist(), correction


def _parse(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise PhysicalTrialError(f"{path}: not readable XML ({exc}); restore the file") from None


def _mesh_of(benchmark: Path, file_text: str | None, where: str) -> Path:
    """The mesh file a layout object's ``<File>`` leads to (an object XML names its mesh)."""
    if not file_text:
        raise PhysicalTrialError(f"{where}: no <File> naming the object's model")
    model = benchmark / file_text.strip()
    if model.suffix.lower() == ".xml" and model.is_file():
        node = _parse(model).find(".//Visualization/File")
        if node is None:
            node = _parse(model).find(".//CollisionModel/File")
        mesh = model.parent / node.text.strip() if node is not None and node.text else None
    elif model.suffix.lower() == ".xml":
        mesh = next((model.with_suffix(s) for s in MESH_SUFFIXES if model.with_suffix(s).is_file()),
                    model.with_suffix(".stl"))
    else:
        mesh = model
    if mesh is None or not mesh.is_file():
        raise PhysicalTrialError(f"{where}: the object's mesh {mesh or model} does not exist: "
                                 f"put the mesh there (GRASPA: data/objects/YCB/<name>/"
                                 f"nontextured.stl under --benchmark) or fix the <File>")
    return mesh.resolve()


def read_layout(path: str | os.PathLike, benchmark_dir: str | os.PathLike) -> dict[str, dict]:
    """The objects of a GRASPA layout file: GRASPA name -> ``object`` (graspsim name), ``mesh``
    (Path), ``pos`` (m), ``quat`` (w x y z) and ``correction`` (of the rotation)."""
    path, benchmark = Path(path), Path(benchmark_dir)
    objects = {}
    for node in _parse(path).findall("ManipulationObject"):
        name = node.get("name", "")
        where = f"{path}: ManipulationObject {name!r}"
        file_node = node.find("File")
        mesh = _mesh_of(benchmark, file_node.text if file_node is not None else None, where)
        folder = mesh.parent.name
        obj = folder if re.fullmatch(r"[a-z0-9_]+", folder) else snake_name(name)
        pos, quat, correction = _pose_mm(node.find("GlobalPose"), where)
        objects[name] = {"object": obj, "mesh": mesh, "pos": pos, "quat": quat,
                         "correction": correction}
    return objects


def _qualities(root, tag: str) -> dict[str, str]:
    node = root.find(tag)
    return {} if node is None else {g.get("name"): g.get("quality") for g in node.findall("Grasp")}


def _grasp_files(results: Path) -> list[Path]:
    """The grasp files of every planner and layout under ``results`` (grasps_data trees only:
    GRASPA's raw_grasps copies are never read)."""
    pattern = "layout_*/*_grasp.xml" if results.name == "grasps_data" else \
        "**/grasps_data/layout_*/*_grasp.xml"
    return sorted(results.glob(pattern))


def read_graspa(benchmark_dir: str | os.PathLike, results_dir: str | os.PathLike,
                masses: str | os.PathLike | None = None) -> tuple[list[dict], dict]:
    """GRASPA's physical grasps as physical-trial rows, and a report of what was read.

    benchmark_dir : the GRASPA-benchmark checkout (its ``data/``). results_dir : a folder holding
    ``<robot>-<planner>/grasps_data/layout_N/*_grasp.xml`` trees (at any depth: GRASPA-test's
    ``experiment_data/panda`` or a folder above it). masses : a CSV ``object,mass_kg`` for
    objects outside :data:`YCB_MASSES` (its values win where both have one).

    Returns ``(rows, report)``: the rows in file and grasp order, and a dict with the files
    read, the empty ones, the duplicates skipped, counts per planner, layout and object, the
    physical_success share, the stability waypoints per planner and the rotation corrections.
    """
    benchmark, results = Path(benchmark_dir), Path(results_dir)
    if not (benchmark / LAYOUTS_SUBDIR).is_dir():
        raise PhysicalTrialError(f"{benchmark}: no {LAYOUTS_SUBDIR}; --benchmark is the "
                                 "GRASPA-benchmark folder holding data/scenes and data/objects")
    files = _grasp_files(results)
    if not files:
        raise PhysicalTrialError(f"{results}: no <robot>-<planner>/grasps_data/layout_N/"
                                 "*_grasp.xml files; --results is GRASPA-test's experiment "
                                 "data folder (e.g. results/experiment_data/panda)")
    from_file = read_masses(masses) if masses is not None else {}
    mass_of = {**YCB_MASSES, **from_file}
    layouts: dict[str, dict] = {}
    rows, seen, empty, duplicates = [], {}, [], []
    corrections = {"layout_max": 0.0, "grasp_max": 0.0, "corrected": []}
    groups: list[tuple[str, str]] = []
    for path in files:
        layout = path.parent.name
        planner_dir = path.parent.parent.parent.name  # <robot>-<planner>/grasps_data/layout_N
        planner = planner_dir.split("-", 1)[1] if "-" in planner_dir else planner_dir
        if layout not in layouts:
            layout_file = benchmark / LAYOUTS_SUBDIR / f"{layout}.xml"
            if not layout_file.is_file():
                raise PhysicalTrialError(f"{path}: the grasps are on {layout}, but {layout_file} "
                                         "does not exist: give the --benchmark that holds it")
            layouts[layout] = read_layout(layout_file, benchmark)
            for name, entry in layouts[layout].items():
                corrections["layout_max"] = max(corrections["layout_max"], entry["correction"])
                if entry["correction"] > CORRECTION_LISTED:
                    corrections["corrected"].append({"where": f"{layout}/{name}",
                                                     "correction": entry["correction"]})
        key = path.name.removesuffix("_grasp.xml")
        placed = layouts[layout].get(key)
        if placed is None:
            raise PhysicalTrialError(f"{path}: {layout}.xml has no ManipulationObject {key!r} "
                                     f"(it has {sorted(layouts[layout])}): name the file after "
                                     "the layout's object, <Name>_grasp.xml")
        obj = placed["object"]
        if obj not in mass_of:
            raise PhysicalTrialError(f"{path}: object {obj!r} has no known mass (graspsim knows "
                                     f"{sorted(YCB_MASSES)}): pass --masses FILE.csv with a row "
                                     f"{obj},<kg>")
        root = _parse(path)
        grasp_set = root.find("ManipulationObject/GraspSet")
        grasps = [] if grasp_set is None else grasp_set.findall("Grasp")
        if not grasps:
            empty.append(str(path))
            continue
        grasped, stable = _qualities(root, "Grasped"), _qualities(root, "GraspStability")
        for position, grasp in enumerate(grasps):
            name = grasp.get("name", f"Grasp {position}")
            where = f"{path}: {name!r}"
            number = re.search(r"(\d+)$", name)
            tid = f"graspa/{planner}/{layout}/{obj}/{number.group(1) if number else position}"
            pos, quat, correction = _pose_mm(grasp.find("Transform"), where)
            lifted = {"1": True, "0": False}.get((grasped.get(name) or "").strip())
            if lifted is None:
                raise PhysicalTrialError(f"{where}: <Grasped> gives {grasped.get(name)!r} for "
                                         "this grasp, not 0 or 1: add <Grasp name=... "
                                         "quality=\"0|1\"/> under <Grasped>")
            stability = _stability(stable.get(name), where)
            row = {"trial_id": tid, "source": "graspa", "setup": planner, "layout": layout,
                   "object": obj, "mesh": str(placed["mesh"]), "mass": mass_of[obj],
                   "object_pos": placed["pos"], "object_quat": placed["quat"],
                   "hand": GRASPA_HAND, "hand_frame": GRASPA_HAND_FRAME, "hand_pos": pos,
                   "hand_quat": quat, "trials": 1, "grasped": lifted, "stability": stability,
                   "stability_waypoints": None,
                   "physical_success": is_physical_success(lifted, stability)}
            content = (row["hand_pos"], row["hand_quat"], lifted, stability)
            if tid in seen:
                if seen[tid] != content:
                    raise PhysicalTrialError(f"{where}: {tid} was read before with another pose "
                                             "or outcome: keep one copy of the results tree")
                duplicates.append(f"{path}: {name}")
                continue
            seen[tid] = content
            corrections["grasp_max"] = max(corrections["grasp_max"], correction)
            if correction > CORRECTION_LISTED:
                corrections["corrected"].append({"where": tid, "correction": correction})
            rows.append(row)
            groups.append((str(path), planner))
    waypoints = infer_waypoints([r["stability"] for r in rows],
                                [[g[0] for g in groups], [g[1] for g in groups]])
    for row, count in zip(rows, waypoints, strict=True):
        row["stability_waypoints"] = count
    report = summary(rows)
    report.update({
        "files": len(files), "empty_files": empty, "duplicates_skipped": duplicates,
        "layouts": sorted(layouts), "rotation_corrections": corrections,
        "masses_from_file": sorted(from_file)})
    return rows, report


def _stability(text, where: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise PhysicalTrialError(f"{where}: stability {text!r} is not a number; give the share "
                                 "of stability waypoints held, 0..1") from None
    if not 0.0 <= value <= 1.0 or not waypoint_candidates(value):
        raise PhysicalTrialError(f"{where}: stability {value} is not a whole number of quarters "
                                 "or fifths in 0..1 (the share of 4 or 5 stability waypoints "
                                 "held): fix the value")
    return value


def summary(rows: list[dict]) -> dict:
    """Counts of physical-trial rows: total, per setup, layout and object, the grasped and
    physical_success shares, and the stability waypoints of each setup."""
    n = len(rows)
    waypoints: dict[str, set] = {}
    for r in rows:
        waypoints.setdefault(r["setup"], set()).add(r["stability_waypoints"])
    return {
        "rows": n,
        "per_setup": dict(sorted(Counter(r["setup"] for r in rows).items())),
        "per_layout": dict(sorted(Counter(str(r["layout"]) for r in rows).items())),
        "per_object": dict(sorted(Counter(r["object"] for r in rows).items())),
        "grasped_share": sum(r["grasped"] for r in rows) / n if n else None,
        "physical_success_share": sum(r["physical_success"] for r in rows) / n if n else None,
        "physical_successes": sum(r["physical_success"] for r in rows),
        "stability_waypoints": {s: sorted(v, key=lambda c: -1 if c is None else c)
                                for s, v in sorted(waypoints.items())},
    }


_CSV_REQUIRED = ("object", "mesh", "object_x", "object_y", "object_z", "object_qw", "object_qx",
                 "object_qy", "object_qz", "hand", "hand_x", "hand_y", "hand_z", "hand_qw",
                 "hand_qx", "hand_qy", "hand_qz", "grasped", "stability")
_CSV_OPTIONAL = ("trial_id", "setup", "layout", "mass", "hand_frame", "trials",
                 "stability_waypoints")


def read_csv_trials(path: str | os.PathLike) -> tuple[list[dict], dict]:
    """Physical trials from the plain CSV of the module docstring: ``(rows, report)``, the
    report as :func:`summary` gives it. Each refusal names the row (1 = the first after the
    header) and its line."""
    path = Path(path)
    if not path.is_file():
        raise PhysicalTrialError(f"{path}: no such CSV file")
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        header = [h.strip() for h in reader.fieldnames or ()]
        missing = [c for c in _CSV_REQUIRED if c not in header]
        unknown = [c for c in header if c not in _CSV_REQUIRED + _CSV_OPTIONAL]
        if missing or unknown:
            raise PhysicalTrialError(f"{path}: missing columns {missing}, unknown columns "
                                     f"{unknown}; the columns are {list(_CSV_REQUIRED)} and "
                                     f"optionally {list(_CSV_OPTIONAL)}")
        reader.fieldnames = header
        rows, given = [], []
        for number, raw in enumerate(reader, start=1):
            where = f"{path} row {number} (line {reader.line_num})"
            rows.append(_csv_row(raw, path, number, where))
            given.append((raw.get("stability_waypoints") or "").strip())
    if not rows:
        raise PhysicalTrialError(f"{path}: no rows after the header")
    ids = Counter(r["trial_id"] for r in rows)
    if max(ids.values()) > 1:
        raise PhysicalTrialError(f"{path}: trial_id(s) {[k for k, v in ids.items() if v > 1]} "
                                 "occur more than once: make each row's trial_id unique")
    inferred = infer_waypoints([r["stability"] for r in rows], [[r["setup"] for r in rows]])
    for number, (row, text, count) in enumerate(zip(rows, given, inferred, strict=True), 1):
        if text:
            try:
                stated = int(text)
            except ValueError:
                stated = None
            if stated not in waypoint_candidates(row["stability"]):
                raise PhysicalTrialError(f"{path} row {number}: stability_waypoints {text!r} "
                                         f"does not fit stability {row['stability']} (4 for "
                                         "quarters, 5 for fifths): fix one of them")
            count = stated
        row["stability_waypoints"] = count
    return rows, summary(rows)


def _csv_row(raw: dict, path: Path, number: int, where: str) -> dict:
    def number_of(column: str) -> float:
        try:
            value = float(raw[column])
        except (TypeError, ValueError):
            raise PhysicalTrialError(f"{where}: {column} {raw[column]!r} is not a number") from None
        if not math.isfinite(value):
            raise PhysicalTrialError(f"{where}: {column} is {value}; give a finite number")
        return value

    obj = (raw["object"] or "").strip()
    if not re.fullmatch(r"[a-z0-9_]+", obj):
        raise PhysicalTrialError(f"{where}: object {obj!r}: give a graspsim-style name (lower "
                                 "case letters, digits, _; e.g. mustard_bottle)")
    mesh = Path((raw["mesh"] or "").strip())
    mesh = mesh if mesh.is_absolute() else path.parent / mesh
    if not raw["mesh"] or not mesh.is_file():
        raise PhysicalTrialError(f"{where}: mesh file {mesh} does not exist: give the object's "
                                 "mesh (metres), absolute or relative to the CSV's folder")
    if (raw.get("mass") or "").strip():
        mass = _positive(raw["mass"], where, "mass")
    elif obj in YCB_MASSES:
        mass = YCB_MASSES[obj]
    else:
        raise PhysicalTrialError(f"{where}: object {obj!r} has no mass: fill the mass column "
                                 "(kg)")
    poses = {}
    for part in ("object", "hand"):
        quat = np.array([number_of(f"{part}_q{a}") for a in "wxyz"])
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > ROTATION_TOLERANCE:
            raise PhysicalTrialError(f"{where}: {part}_qw..qz has norm {norm:.6g}, not 1: give "
                                     "a unit quaternion w x y z")
        quat /= norm
        poses[part] = ([number_of(f"{part}_{a}") for a in "xyz"],
                       (-quat if quat[0] < 0 else quat).tolist())
    hand = (raw["hand"] or "").strip()
    if not re.fullmatch(r"[a-z0-9_]+", hand):
        raise PhysicalTrialError(f"{where}: hand {hand!r}: give a graspsim hand name (graspsim "
                                 "hand list; parallel_jaw for the Panda hand)")
    frame = (raw.get("hand_frame") or "").strip() or "tcp"
    if frame not in HAND_FRAMES:
        raise PhysicalTrialError(f"{where}: hand_frame {frame!r} is not one of "
                                 f"{list(HAND_FRAMES)}")
    lifted = {"1": True, "0": False, "true": True, "false": False}.get(
        (raw["grasped"] or "").strip().lower())
    if lifted is None:
        raise PhysicalTrialError(f"{where}: grasped {raw['grasped']!r}: give 1 or 0 (true or "
                                 "false)")
    stability = _stability(raw["stability"], where)
    trials = (raw.get("trials") or "").strip() or "1"
    if not trials.isdigit() or int(trials) < 1:
        raise PhysicalTrialError(f"{where}: trials {trials!r}: give a whole number >= 1")
    tid = (raw.get("trial_id") or "").strip() or f"csv/{path.stem}/{number}"
    return {"trial_id": tid, "source": "csv", "setup": (raw.get("setup") or "").strip(),
            "layout": (raw.get("layout") or "").strip(), "object": obj,
            "mesh": str(mesh.resolve()), "mass": mass, "object_pos": poses["object"][0],
            "object_quat": poses["object"][1], "hand": hand, "hand_frame": frame,
            "hand_pos": poses["hand"][0], "hand_quat": poses["hand"][1], "trials": int(trials),
            "grasped": lifted, "stability": stability, "stability_waypoints": None,
            "physical_success": is_physical_success(lifted, stability)}
