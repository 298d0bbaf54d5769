"""Labelled grasp tables for the learning stage: features, surrogate energy and ground truth.

A table comes from the generator's Parquet dataset (a file or a directory of shards), from any
CSV file, or from columns in memory. Column names default to :mod:`graspsim.schema`'s.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pa_csv
import pyarrow.dataset as pa_ds

from graspsim.errors import GraspsimError
from graspsim.integrity import check_files, planned_tests
from graspsim.schema import METRIC_NAMES, SURROGATE_COLUMN, TRUTH_COLUMN

#: The simulated surrogate column, present only with ``[shake] nominal_trial``.
NOMINAL_COLUMN = "nominal_held"


class DatasetError(GraspsimError, ValueError):
    """A table the learning stage cannot use: missing or non-numeric columns, non-finite values,
    too few rows or a label with a single class."""


@dataclass(frozen=True)
class LabelledGrasps:
    """Grasps with features, the surrogate energy and the ground-truth success rate.

    Attributes
    ----------
    features : (n, d) float
        Grasp metrics, one column per name in ``feature_names`` (units as in the schema).
    energy : (n,) float
        Surrogate energy, lower is better (GraspIt! energy units).
    success_rate : (n,) float
        Ground truth: fraction of shake trials that held, 0..1 (or a 0/1 label).
    feature_names : tuple of d str
    surrogate_column, truth_column : str
        Where ``energy`` and ``success_rate`` came from.
    source : str
        Path or description of the table.
    n_dropped : int
        Rows left out because a value was not finite (only with ``drop_nonfinite``).
    kept_rows : (n,) int or None
        Positions in the source table of the rows kept (:func:`grasps_from_columns` sets it;
        None for a table made otherwise, such as the synthetic one).
    success_threshold : float or None
        The success threshold the table's labels were made with: a ``graspsim generate``
        folder's (its manifest's ``[shake] success_threshold``), None for a table that carries
        none (a CSV, a Parquet file), which is learned at the caller's threshold.
    """

    features: np.ndarray
    energy: np.ndarray
    success_rate: np.ndarray
    feature_names: tuple[str, ...]
    surrogate_column: str = SURROGATE_COLUMN
    truth_column: str = TRUTH_COLUMN
    source: str = "<memory>"
    n_dropped: int = 0
    kept_rows: np.ndarray | None = None
    success_threshold: float | None = None

    @property
    def n_rows(self) -> int:
        return int(self.features.shape[0])

    def description(self) -> dict:
        """Where the table came from and what it holds: ``n_rows``, ``n_dropped``, ``source``,
        ``feature_names``, ``surrogate_column``, ``truth_column`` (a result's provenance)."""
        return {"n_rows": self.n_rows, "n_dropped": self.n_dropped, "source": self.source,
                "feature_names": self.feature_names, "surrogate_column": self.surrogate_column,
                "truth_column": self.truth_column}

    def columns(self) -> dict[str, np.ndarray]:
        """The table as named ``(n,)`` columns (to write it as CSV or Parquet)."""
        out = {name: self.features[:, j] for j, name in enumerate(self.feature_names)}
        out[self.surrogate_column] = self.energy
        out[self.truth_column] = self.success_rate
        return out

    def to_arrow(self) -> pa.Table:
        return pa.table(self.columns())


def grasps_from_columns(
    columns: Mapping[str, Sequence[float]] | pa.Table,
    features: Sequence[str] | None = None,
    surrogate: str = SURROGATE_COLUMN,
    truth: str = TRUTH_COLUMN,
    *,
    source: str = "<memory>",
    drop_nonfinite: bool = False,
) -> LabelledGrasps:
    """Pick and check the learning columns of a table.

    Parameters
    ----------
    columns : mapping of name -> (n,) numbers, or a pyarrow Table
    features : names of the d feature columns; None means ``schema.METRIC_NAMES``
    surrogate, truth : names of the energy and success-rate columns
    drop_nonfinite : leave out rows with a NaN, infinite or missing value (counted in
        ``n_dropped``) instead of refusing the table
    """
    feature_names = tuple(METRIC_NAMES if features is None else features)
    if not feature_names:
        raise DatasetError("no feature columns given; name at least one with --features")
    wanted = [*feature_names, surrogate, truth]
    duplicated = sorted({name for name in wanted if wanted.count(name) > 1})
    if duplicated:
        raise DatasetError(
            f"column(s) {duplicated} are named twice among the features, surrogate and truth; "
            "each role needs its own column"
        )
    table = columns if isinstance(columns, pa.Table) else None
    available = list(table.column_names if table is not None else columns.keys())
    missing = [name for name in wanted if name not in available]
    if NOMINAL_COLUMN in wanted and (NOMINAL_COLUMN in missing or (
            table is not None and table.column(NOMINAL_COLUMN).null_count == table.num_rows
            and table.num_rows)):
        raise DatasetError(
            f"{source}: {NOMINAL_COLUMN} is recorded only by datasets generated with [shake] "
            "nominal_trial = true (experiments/thesis.toml sets it); regenerate the dataset "
            "with it, or choose another surrogate")
    if missing:
        raise DatasetError(
            f"{source}: missing column(s) {missing}; the table has {available}. "
            "Name the right ones with --features COL,COL,..., --surrogate COL and --truth COL"
        )
    arrays = {}
    for name in wanted:
        values = table.column(name) if table is not None else columns[name]
        arrays[name] = _as_float(values, name, source)
    n_rows = {len(a) for a in arrays.values()}
    if len(n_rows) != 1:
        raise DatasetError(f"{source}: columns have different lengths {sorted(n_rows)}")
    stacked = np.column_stack([arrays[name] for name in wanted])
    finite = np.isfinite(stacked).all(axis=1)
    n_bad = int((~finite).sum())
    if n_bad and not drop_nonfinite:
        bad_columns = [
            name for j, name in enumerate(wanted) if not np.isfinite(stacked[:, j]).all()
        ]
        empty = [name for j, name in enumerate(wanted[:len(feature_names)])
                 if not np.isfinite(stacked[:, j]).any()]
        hint = (f"; {empty} are missing in every row, as a hand without those metrics (the "
                "parallel-jaw gripper, user hands) records them: pass --features (or "
                "[evaluate] features) without them") if empty else ""
        raise DatasetError(
            f"{source}: {n_bad} row(s) have NaN, infinite or missing values in {bad_columns}; "
            "fix the data, or set drop_nonfinite = true in the [evaluate] config to leave them "
            f"out{hint}"
        )
    stacked = stacked[finite]
    d = len(feature_names)
    return LabelledGrasps(
        features=np.ascontiguousarray(stacked[:, :d]),
        energy=stacked[:, d].copy(),
        success_rate=stacked[:, d + 1].copy(),
        feature_names=feature_names,
        surrogate_column=surrogate,
        truth_column=truth,
        source=source,
        n_dropped=n_bad,
        kept_rows=np.flatnonzero(finite),
    )


def _as_float(values, name: str, source: str) -> np.ndarray:
    """A column as ``(n,) float``, nulls as NaN; non-numeric columns are refused by name."""
    try:
        if isinstance(values, pa.ChunkedArray | pa.Array):
            return pc.cast(values, pa.float64()).to_numpy(zero_copy_only=False)
        return np.asarray(values, dtype=np.float64).reshape(-1)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError, TypeError, ValueError) as exc:
        raise DatasetError(
            f"{source}: column {name!r} is not numeric ({exc}); choose numeric columns"
        ) from None


def read_grasps(
    path: str | Path,
    features: Sequence[str] | None = None,
    surrogate: str = SURROGATE_COLUMN,
    truth: str = TRUTH_COLUMN,
    *,
    drop_nonfinite: bool = False,
) -> LabelledGrasps:
    """Read a labelled table: a Parquet file, a directory of Parquet shards, or a CSV file.

    Only the named columns are read. See :func:`grasps_from_columns` for the arguments. The
    shards of a ``graspsim generate`` folder are checked against its manifest's checksums
    first (:func:`graspsim.integrity.check_files`).
    """
    path = Path(path)
    if not path.exists():
        raise DatasetError(
            f"dataset {path} does not exist; give a Parquet file or folder, or a CSV"
        )
    wanted = [*(METRIC_NAMES if features is None else features), surrogate, truth]
    if path.is_dir():
        shards = sorted(p for p in path.rglob("*.parquet") if p.is_file())
        if not shards:
            raise DatasetError(f"dataset folder {path} holds no *.parquet file")
        # a graspsim dataset folder: every shard must match its manifest's checksum
        check_files(path, [p.name for p in shards if p.parent == path])
        _warn_if_planned(path)
        table = _read_parquet([str(p) for p in shards], wanted, path)
    elif path.suffix.lower() == ".csv":
        try:
            table = pa_csv.read_csv(path)
        except (pa.ArrowInvalid, OSError) as exc:
            raise DatasetError(f"cannot read CSV {path}: {exc}") from None
    elif path.suffix.lower() in (".parquet", ".pq"):
        table = _read_parquet([str(path)], wanted, path)
    else:
        raise DatasetError(
            f"dataset {path}: unknown format {path.suffix!r}; use .parquet, a folder of "
            "Parquet shards, or .csv"
        )
    grasps = grasps_from_columns(
        table, features, surrogate, truth, source=str(path), drop_nonfinite=drop_nonfinite
    )
    own = _manifest_threshold(path) if path.is_dir() else None
    return grasps if own is None else dataclasses.replace(grasps, success_threshold=own)


def _manifest_threshold(path: Path) -> float | None:
    """The ``[shake] success_threshold`` a dataset folder's manifest records (None without)."""
    try:
        manifest = json.loads((path / "_manifest.json").read_text())
        value = manifest["config"]["shake"]["success_threshold"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return float(value)


class PlannedDatasetWarning(UserWarning):
    """The table is a planned dataset's shaken grasps, which are not a random sample."""


def _warn_if_planned(path: Path) -> None:
    """Warn when ``path`` is a planned dataset (``graspsim generate --plan-tests``): its labelled
    rows are the test planner's picks, exploration ones chosen by uncertainty."""
    try:
        manifest = json.loads((path / "_manifest.json").read_text())
        tests = planned_tests(manifest)
    except (OSError, ValueError, AttributeError):
        return
    if tests:
        warnings.warn(
            f"{path} is a planned dataset (--plan-tests {tests}): its labelled rows are the test "
            "planner's picks, and the exploration ones (test_role 'explore') are not a random "
            "sample, so rates and precisions measured on them are biased; its certificate is "
            "in the manifest's 'plan'", PlannedDatasetWarning, stacklevel=3)


def _read_parquet(files: list[str], wanted: list[str], path: Path) -> pa.Table:
    try:
        dataset = pa_ds.dataset(files, format="parquet")
        present = [name for name in wanted if name in dataset.schema.names]
        if len(present) < len(set(wanted)):
            # Let grasps_from_columns name the missing columns, with the full list.
            return pa.table({name: pa.array([], pa.float64()) for name in dataset.schema.names})
        return dataset.to_table(columns=present)
    except (pa.ArrowInvalid, OSError) as exc:
        raise DatasetError(f"cannot read Parquet dataset {path}: {exc}") from None
