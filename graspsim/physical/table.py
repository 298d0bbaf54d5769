"""The physical-trial table: one row per physically executed grasp, its columns and units.

A row holds what a re-simulation needs (the object's mesh, mass and pose, the hand and its pose,
all in one world frame) and what the real robot observed (lifted or not, and how much of the
stability trajectory the object stayed in the hand). Every column is snake_case; its unit
(``"m"``, ``"kg"``, ``"1"`` for dimensionless, ``""`` for text, flags and counts) and meaning are
in the Arrow field's metadata (``field.metadata[b"unit"]``, ``[b"description"]``), as in the
dataset's schema (:mod:`graspsim.data.record`). The schema-level metadata names the format
(``graspsim.format`` = :data:`FORMAT`, ``graspsim.format_version`` = :data:`FORMAT_VERSION`).

Frames and units: SI throughout (metres, kilograms); quaternions are w, x, y, z as MuJoCo's.
The world frame is the setup's work surface (GRASPA: the layout's board frame, z up, the board's
surface at z = 0). ``object_pos`` / ``object_quat`` place the object's mesh frame (the frame its
``mesh`` file's coordinates are in). ``hand_pos`` / ``hand_quat`` place the hand point named by
``hand_frame``: for the Panda hand (``hand`` = ``parallel_jaw``) ``tcp`` is the tool centre point
between the fingertips (GRASPA's ``panda_tcp``, 105 mm along the hand's z from the hand root at
the flange), with +z the approach direction (from the hand root toward the fingertips), +y the
closing axis (the fingers at y = +-40 mm when open) and +x along the pads' width; ``root`` is the
hand root (flange) with the same axes.

Stability waypoints (column ``stability_waypoints``): the stability trajectory was run with 4
or 5 waypoints, and ``stability`` is the share of them at which the object was still held, so
quarters (0.25, 0.5, 0.75) mean 4 and fifths (0.2, 0.4, 0.6, 0.8) mean 5; 0 and 1 fit both
(0.5 is no fifth: it decides 4).
:func:`infer_waypoints` applies the rule: a value that fits one count decides its own row; a
row whose value fits both takes the count of its group (GRASPA: its grasp file; then its
planner's results folder; CSV: its setup) when the deciding values there agree, and is null
otherwise (every value of the group is 0 or 1: the count does not matter for those rows).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from graspsim.errors import GraspsimError

#: The format name and version in the schema-level metadata.
FORMAT = "graspsim-physical-trials"
FORMAT_VERSION = 1
#: Where each row comes from.
SOURCES = ("graspa", "csv")
#: Hand points a pose may place (see the module docstring).
HAND_FRAMES = ("tcp", "root")
#: The waypoint counts a stability trajectory may have.
WAYPOINT_COUNTS = (4, 5)
#: Slack of the stability checks (``stability == 1``, a value being a whole number of
#: quarters or fifths): the values are printed with a few decimals.
STABILITY_TOLERANCE = 1e-6
#: How far a stored quaternion's norm may be from 1.
QUAT_NORM_TOLERANCE = 1e-6

FLOAT, INT, STRING, BOOL = pa.float64(), pa.int64(), pa.string(), pa.bool_()
VEC3, QUAT = pa.list_(FLOAT, 3), pa.list_(FLOAT, 4)

_HAND_AXES = ("+z the approach (hand root toward the fingertips), +y the closing axis, +x along "
              "the pads' width")

# name, type, unit, description
_COLUMNS: list[tuple] = [
    ("trial_id", STRING, "", "unique id: source/setup/layout/object/grasp, e.g. "
     "graspa/gpd/layout_1/hammer/0"),
    ("source", STRING, "", "where the row comes from: graspa (read_graspa) or csv "
     "(read_csv_trials)"),
    ("setup", STRING, "", "the experimental setup: GRASPA's grasp planner (gpd, dexnet, "
     "graspnet-1, ...)"),
    ("layout", STRING, "", "the scene: GRASPA's layout name, layout_N (file layout_N.xml)"),
    ("object", STRING, "", "graspsim-style object name, lower case, e.g. mustard_bottle"),
    ("mesh", STRING, "", "path of the object's mesh file (coordinates in metres: the object "
     "frame)"),
    ("mass", FLOAT, "kg", "the object's mass (GRASPA: the YCB set's published mass)"),
    ("object_pos", VEC3, "m", "origin of the object's mesh frame, world frame (GRASPA: the "
     "board frame, z up, board surface at z = 0), x y z"),
    ("object_quat", QUAT, "1", "orientation of the object's mesh frame in the world frame, "
     "w x y z"),
    ("hand", STRING, "", "graspsim hand name (parallel_jaw for the Franka Panda hand)"),
    ("hand_frame", STRING, "", "the hand point hand_pos places: tcp (between the fingertips, "
     "105 mm from the Panda hand root) or root (the hand root at the flange)"),
    ("hand_pos", VEC3, "m", "position of the hand point hand_frame names, world frame, x y z"),
    ("hand_quat", QUAT, "1", f"orientation of the hand's axes in the world frame, w x y z: "
     f"{_HAND_AXES}"),
    ("trials", INT, "", "physical executions of this grasp (GRASPA: 1)"),
    ("grasped", BOOL, "", "the object was lifted off the surface (GRASPA: Grasped quality 1)"),
    ("stability", FLOAT, "1", "share of the stability trajectory's waypoints at which the object "
     "was still held, 0..1 (GRASPA: GraspStability quality)"),
    ("stability_waypoints", INT, "", "waypoints of the stability trajectory, 4 or 5, inferred "
     "from the stability values (null when every value of the group is 0 or 1)"),
    ("physical_success", BOOL, "", "grasped and stability == 1: held through the whole "
     "stability trajectory"),
]

COLUMNS: tuple[str, ...] = tuple(c[0] for c in _COLUMNS)
UNITS: dict[str, str] = {c[0]: c[2] for c in _COLUMNS}
#: Columns that may be null.
NULLABLE = ("stability_waypoints",)


class PhysicalTrialError(GraspsimError, ValueError):
    """Physical-trial input that cannot be read or written: the message names the file, the row
    or grasp, and the fix."""


def trials_schema(metadata: dict[str, str] | None = None) -> pa.Schema:
    """The physical-trial table's Arrow schema; ``metadata`` joins the format entries in the
    schema-level metadata."""
    fields = [pa.field(name, type_, nullable=name in NULLABLE,
                       metadata={"unit": unit, "description": doc})
              for name, type_, unit, doc in _COLUMNS]
    meta = {"graspsim.format": FORMAT, "graspsim.format_version": str(FORMAT_VERSION)}
    meta.update(metadata or {})
    return pa.schema(fields, metadata=meta)


def is_physical_success(grasped: bool, stability: float) -> bool:
    """The success rule of a physical trial: lifted and held at every stability waypoint."""
    return bool(grasped) and abs(float(stability) - 1.0) <= STABILITY_TOLERANCE


def waypoint_candidates(stability: float) -> tuple[int, ...]:
    """The waypoint counts (of :data:`WAYPOINT_COUNTS`) that ``stability`` is a whole number of
    steps of: (4,) for quarters, (5,) for fifths, (4, 5) for 0 and 1, () for anything else."""
    return tuple(n for n in WAYPOINT_COUNTS
                 if abs(stability * n - round(stability * n)) <= STABILITY_TOLERANCE * n)


def infer_waypoints(values: Sequence[float],
                    groups: Sequence[Sequence[Iterable]] = ()) -> list[int | None]:
    """The waypoint count of each stability value (the rule of the module docstring).

    values : the stability values, one a row (each with at least one candidate: check with
    :func:`waypoint_candidates` first). groups : keys of the row's groups, nearest first, one
    sequence of keys a level (e.g. ``[file_of_each_row, planner_of_each_row]``). A value that fits
    one count decides; an ambiguous one (0 or 1) takes the count of its nearest group whose
    deciding values all give one count, and None where no group does.
    """
    own = [waypoint_candidates(v) for v in values]
    decided: list[int | None] = [c[0] if len(c) == 1 else None for c in own]
    result = list(decided)
    for keys in groups:
        counts: dict = {}
        for key, count in zip(keys, decided, strict=True):
            if count is not None:
                counts.setdefault(key, set()).add(count)
        for i, key in enumerate(keys):
            if result[i] is None and len(counts.get(key, ())) == 1:
                result[i] = next(iter(counts[key]))
    return result


def _as_table(table_or_rows) -> pa.Table:
    if isinstance(table_or_rows, pa.Table):
        missing = [c for c in COLUMNS if c not in table_or_rows.column_names]
        extra = [c for c in table_or_rows.column_names if c not in COLUMNS]
        if missing or extra:
            raise PhysicalTrialError(f"the table's columns differ from the physical-trial "
                                     f"schema: missing {missing}, unknown {extra}; build it "
                                     "with graspsim.physical.trials_schema()")
        table = table_or_rows.select(list(COLUMNS))
        try:
            return table.cast(trials_schema())
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError) as exc:
            raise PhysicalTrialError(f"the table does not fit the physical-trial schema "
                                     f"({exc}); build it with trials_schema()") from None
    rows = list(table_or_rows)
    for k, row in enumerate(rows):
        missing = [c for c in COLUMNS if c not in row]
        extra = [c for c in row if c not in COLUMNS]
        if missing or extra:
            raise PhysicalTrialError(f"row {k} ({row.get('trial_id', '?')}): missing columns "
                                     f"{missing}, unknown columns {extra}; known are "
                                     f"{list(COLUMNS)}")
    try:
        return pa.Table.from_pylist(rows, schema=trials_schema())
    except (pa.ArrowInvalid, pa.ArrowTypeError) as exc:
        raise PhysicalTrialError(f"the rows do not fit the physical-trial schema ({exc}): "
                                 "see graspsim.physical.table for each column's type") from None


def check_trials(table: pa.Table) -> list[str]:
    """Problems with a physical-trial table ([] when sound): nulls, duplicate ids, unknown
    sources or hand frames, non-unit quaternions, masses and stabilities out of range, trial
    counts below 1, a waypoint count the stability does not fit, and a physical_success that
    does not follow from grasped and stability."""
    problems = []
    seen: set[str] = set()
    for row in table.to_pylist():
        tid = row["trial_id"]
        nulls = [c for c in COLUMNS if row[c] is None and c not in NULLABLE]
        if nulls:
            problems.append(f"{tid}: null {nulls}")
            continue
        if tid in seen:
            problems.append(f"{tid}: duplicate trial_id")
        seen.add(tid)
        if row["source"] not in SOURCES:
            problems.append(f"{tid}: source {row['source']!r} is not one of {list(SOURCES)}")
        if row["hand_frame"] not in HAND_FRAMES:
            problems.append(f"{tid}: hand_frame {row['hand_frame']!r} is not one of "
                            f"{list(HAND_FRAMES)}")
        for name in ("object_quat", "hand_quat"):
            norm = math.sqrt(sum(q * q for q in row[name]))
            if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
                problems.append(f"{tid}: {name} has norm {norm:.6g}, not 1")
        values = [*row["object_pos"], *row["hand_pos"], row["mass"], row["stability"]]
        if not all(math.isfinite(v) for v in values):
            problems.append(f"{tid}: a position, the mass or the stability is not finite")
            continue
        if row["mass"] <= 0:
            problems.append(f"{tid}: mass {row['mass']} kg is not positive")
        if row["trials"] < 1:
            problems.append(f"{tid}: trials {row['trials']} is below 1")
        if not 0.0 <= row["stability"] <= 1.0:
            problems.append(f"{tid}: stability {row['stability']} is outside 0..1")
        n = row["stability_waypoints"]
        if n is not None and n not in waypoint_candidates(row["stability"]):
            problems.append(f"{tid}: stability {row['stability']} is not a whole number of "
                            f"1/{n} steps (stability_waypoints {n})")
        if row["physical_success"] != is_physical_success(row["grasped"], row["stability"]):
            problems.append(f"{tid}: physical_success {row['physical_success']} does not match "
                            f"grasped {row['grasped']} and stability {row['stability']}")
    return problems


def write_trials(table_or_rows, path: str | os.PathLike) -> Path:
    """Write physical trials (a pyarrow Table or row dicts) to the Parquet file ``path``.

    The rows are checked (:func:`check_trials`) and written to a temporary name beside ``path``,
    then renamed over it, so ``path`` holds the old file or the complete new one, never half of
    one. Returns ``path``. PhysicalTrialError when a row does not fit the schema.
    """
    path = Path(path)
    table = _as_table(table_or_rows)
    problems = check_trials(table)
    if problems:
        shown = "; ".join(problems[:5]) + (f"; and {len(problems) - 5} more"
                                           if len(problems) > 5 else "")
        raise PhysicalTrialError(f"{path}: not written, {len(problems)} bad row(s): {shown}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{path.name}.partial")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_trials(path: str | os.PathLike) -> pa.Table:
    """The physical-trial table in the Parquet file ``path`` (written by :func:`write_trials`),
    in the schema's column order. PhysicalTrialError when it is missing or not such a table."""
    path = Path(path)
    if not path.is_file():
        raise PhysicalTrialError(f"{path}: no such file; write one with graspsim physical "
                                 "import")
    try:
        table = pq.read_table(path)
    except (pa.ArrowInvalid, OSError) as exc:
        raise PhysicalTrialError(f"{path}: not a Parquet file ({exc})") from None
    meta = table.schema.metadata or {}
    if meta.get(b"graspsim.format") != FORMAT.encode():
        raise PhysicalTrialError(f"{path}: not a graspsim physical-trial table (no "
                                 f"graspsim.format = {FORMAT} in its metadata); write one with "
                                 "graspsim physical import")
    version = meta.get(b"graspsim.format_version", b"").decode()
    if version != str(FORMAT_VERSION):
        raise PhysicalTrialError(f"{path}: physical-trial format version {version!r}; this "
                                 f"graspsim reads version {FORMAT_VERSION}: import it again")
    return _as_table(table).replace_schema_metadata(trials_schema(
        {k.decode(): v.decode() for k, v in meta.items()}).metadata)
