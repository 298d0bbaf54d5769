"""Settings of the precision-filtering experiment, and reading them from a TOML file.

A config file is TOML. Its settings live in an ``[evaluate]`` table, so that one file can also
hold other commands' tables (which are ignored here); a file without an ``[evaluate]`` table is
read as top-level keys. Every key is checked: an unknown key or a bad value raises
:class:`graspsim.errors.ConfigError` naming the key. ``experiments/evaluate.toml`` holds the
thesis' settings; in ``precision_cutoffs`` the string ``"none"`` stands for "no filtering".
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path

from graspsim.errors import ConfigError, refuse_unknown_keys, whole_number
from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.filtering import UNDEFINED_PRECISION_POLICIES
from graspsim.schema import SUCCESS_THRESHOLD
from graspsim.tomlfile import read_toml

#: The thesis' experiment (section 3.3), the defaults of :class:`ExperimentConfig`: its splits,
#: its grid (kd-tree bin sizes, surrogate energy thresholds, precision cutoffs; None: no
#: filtering) and the setting of its Tables 4.1 and A.1 (binSize=30, energy=30). The numbers the
#: thesis reports live in :mod:`graspsim.report.thesis`.
THESIS_N_SPLITS = 100
THESIS_BIN_SIZES: tuple[int, ...] = (10, 20, 30, 40)
THESIS_ENERGY_THRESHOLDS: tuple[float, ...] = (20.0, 30.0, 40.0)
THESIS_CUTOFFS: tuple[float | None, ...] = (None, 0.5, 0.6, 0.7, 0.8, 0.9)
THESIS_BIN_SIZE = 30
THESIS_ENERGY_THRESHOLD = 30.0


@dataclass(frozen=True)
class ExperimentConfig:
    """The experiment's grid and settings; defaults are the thesis' (section 3.3).

    Attributes
    ----------
    n_splits : int
        Random splits of the data into thirds (train, calibration, test).
    seed : int
        Seed of the splits; split ``i`` depends only on ``seed`` and ``i``.
    bin_sizes : tuple of int
        kd-tree ``bin_size`` values.
    energy_thresholds : tuple of float
        Surrogate label: success when energy is below the threshold.
    precision_cutoffs : tuple of (float or None)
        Precision-filter cutoffs; None is the unfiltered classifier.
    prediction_cutoff : float
        Probability at or above which a point is predicted successful.
    success_threshold : float
        Ground truth: success when the success rate is at least this.
    fpr_levels : tuple of float
        False-positive rates at which the prediction-cutoff sweep reports the true-positive rate.
    classifiers : tuple of str
        Names in :data:`graspsim.learn.classifiers.CLASSIFIER_LABELS`.
    undefined_precision : str
        Policy for leaves without a positive calibration prediction: "accept" (the default, the
        thesis' rule: only "nodes with a precision of less than this value" are eliminated, and
        such a leaf has no precision) or "abstain".
    lr_c : float
        Inverse L2 regularisation strength of the global and local logistic regressions.
    gp_restarts : int
        Optimizer restarts of the GP's kernel hyperparameters.
    n_jobs : int
        joblib workers for the splits (-1: all cores).
    table_bin_size, table_energy_threshold : int, float or None
        Setting of the thesis-form tables; None picks the grid value closest to the thesis' 30.
    drop_nonfinite : bool
        Leave out rows with non-finite values instead of refusing the table.
    threshold_override : bool
        Learn at ``success_threshold`` even where the dataset was labelled at another one (its
        manifest's); without it the dataset's own threshold is the truth (see
        :func:`graspsim.learn.experiment.agreed_threshold`).
    """

    n_splits: int = THESIS_N_SPLITS
    seed: int = 0
    bin_sizes: tuple[int, ...] = THESIS_BIN_SIZES
    energy_thresholds: tuple[float, ...] = THESIS_ENERGY_THRESHOLDS
    precision_cutoffs: tuple[float | None, ...] = THESIS_CUTOFFS
    prediction_cutoff: float = 0.5
    success_threshold: float = SUCCESS_THRESHOLD
    fpr_levels: tuple[float, ...] = (0.05, 0.1, 0.2)
    classifiers: tuple[str, ...] = tuple(CLASSIFIER_LABELS)
    undefined_precision: str = "accept"
    lr_c: float = 1.0
    gp_restarts: int = 0
    n_jobs: int = 2
    table_bin_size: int | None = None
    table_energy_threshold: float | None = None
    drop_nonfinite: bool = field(default=False)
    threshold_override: bool = False

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "n_splits", whole_number("n_splits", self.n_splits, minimum=1))
        put(self, "seed", whole_number("seed", self.seed, minimum=0))
        put(self, "bin_sizes", _unique("bin_sizes", [
            whole_number("bin_sizes", v, minimum=2)
            for v in _sequence("bin_sizes", self.bin_sizes)
        ]))
        put(self, "energy_thresholds", _unique("energy_thresholds", [
            _number("energy_thresholds", v)
            for v in _sequence("energy_thresholds", self.energy_thresholds)
        ]))
        put(self, "precision_cutoffs", _unique("precision_cutoffs", [
            None if _is_none(v) else _number("precision_cutoffs", v, 0.0, 1.0)
            for v in _sequence("precision_cutoffs", self.precision_cutoffs)
        ]))
        put(self, "prediction_cutoff", _number("prediction_cutoff", self.prediction_cutoff, 0, 1))
        put(self, "success_threshold", _number("success_threshold", self.success_threshold))
        put(self, "fpr_levels", _unique("fpr_levels", [
            _number("fpr_levels", v, 0.0, 1.0) for v in _sequence("fpr_levels", self.fpr_levels)
        ]))
        names = _unique("classifiers", list(_sequence("classifiers", self.classifiers)))
        for name in names:
            if name not in CLASSIFIER_LABELS:
                raise ConfigError(
                    f"classifiers: unknown classifier {name!r}; "
                    f"choose from {list(CLASSIFIER_LABELS)}"
                )
        put(self, "classifiers", names)
        if self.undefined_precision not in UNDEFINED_PRECISION_POLICIES:
            raise ConfigError(
                f"undefined_precision: {self.undefined_precision!r} is not one of "
                f"{list(UNDEFINED_PRECISION_POLICIES)}"
            )
        put(self, "lr_c", _number("lr_c", self.lr_c, minimum=0.0, strict=True))
        put(self, "gp_restarts", whole_number("gp_restarts", self.gp_restarts, minimum=0))
        put(self, "n_jobs", whole_number("n_jobs", self.n_jobs, minimum=-1))
        if self.n_jobs == 0:
            raise ConfigError("n_jobs: 0 workers is not possible; use a positive number or -1")
        for flag in ("drop_nonfinite", "threshold_override"):
            if not isinstance(getattr(self, flag), bool):
                raise ConfigError(f"{flag}: expected true or false, got {getattr(self, flag)!r}")
        put(self, "table_bin_size", _table_value(
            "table_bin_size", self.table_bin_size, self.bin_sizes, THESIS_BIN_SIZE, integer=True
        ))
        put(self, "table_energy_threshold", _table_value(
            "table_energy_threshold", self.table_energy_threshold, self.energy_thresholds,
            THESIS_ENERGY_THRESHOLD, integer=False,
        ))

    def replace(self, **changes) -> ExperimentConfig:
        """A copy with some settings changed (validated again).

        A table setting that the new grid no longer contains is picked again from the grid
        (nearest the thesis' value) unless it is given in ``changes``.
        """
        for table_key, grid_key in (
            ("table_bin_size", "bin_sizes"),
            ("table_energy_threshold", "energy_thresholds"),
        ):
            if grid_key in changes and table_key not in changes:
                grid = _sequence(grid_key, changes[grid_key])
                if getattr(self, table_key) not in grid:
                    changes[table_key] = None
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-ready settings (None for "no filtering")."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


def config_from_mapping(settings: Mapping, *, where: str = "config") -> ExperimentConfig:
    """An :class:`ExperimentConfig` from TOML-style keys; unknown keys are refused by name."""
    refuse_unknown_keys(settings, ExperimentConfig, "key(s)", where=where)
    return ExperimentConfig(**dict(settings))


def load_config(path: str | Path) -> ExperimentConfig:
    """Read a TOML config: its ``[evaluate]`` table, or its top-level keys if it has none."""
    path = Path(path)
    return config_from_document(read_toml(path), where=str(path))


def config_from_document(document: dict, where: str = "config") -> ExperimentConfig:
    """The experiment of a parsed TOML document: its ``[evaluate]`` table, or its top-level keys
    if it has none (a file of pipeline tables and no [evaluate] gets the thesis' grid)."""
    if "evaluate" in document:
        settings = document["evaluate"]
        if not isinstance(settings, dict):
            raise ConfigError(f"{where}: 'evaluate' must be a table ([evaluate])")
        return config_from_mapping(settings, where=f"{where} [evaluate]")
    if {"dataset", "sampler", "shake"} & set(document):
        return ExperimentConfig()
    return config_from_mapping(document, where=where)


def _is_none(value) -> bool:
    return value is None or (isinstance(value, str) and value.strip().lower() == "none")


def _sequence(key: str, value):
    if isinstance(value, str | bytes) or not hasattr(value, "__iter__"):
        raise ConfigError(f"{key}: expected a list, got {value!r}")
    values = tuple(value)
    if not values:
        raise ConfigError(f"{key}: the list is empty; give at least one value")
    return values


def _unique(key: str, values: list) -> tuple:
    if len(set(values)) != len(values):
        raise ConfigError(f"{key}: values repeat in {values}")
    return tuple(values)


def _number(key: str, value, minimum=None, maximum=None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ConfigError(f"{key}: expected a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ConfigError(f"{key}: {value} must be {'>' if strict else '>='} {minimum}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{key}: {value} must be <= {maximum}")
    return value


def _table_value(key: str, value, grid: tuple, thesis_value, integer: bool):
    if value is None:
        return min(grid, key=lambda v: (abs(v - thesis_value), v))
    value = whole_number(key, value) if integer else _number(key, value)
    if value not in grid:
        grid_key = "bin_sizes" if integer else "energy_thresholds"
        raise ConfigError(f"{key}: {value} is not in {grid_key} {list(grid)}; add it there")
    return value


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value
