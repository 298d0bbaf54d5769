"""What the experiment returns: per-split raw numbers and their summaries over splits.

Means and standard deviations are over the splits where a rate is defined; a split where it is
0 / 0 (for precision: nothing predicted positive among the accepted test points) is left out and
counted (``undefined_splits``), never scored as 0. Standard deviations use ``ddof=1`` (NaN, JSON
null, with fewer than two defined splits).
"""

from __future__ import annotations

import platform
from dataclasses import dataclass

import numpy as np

from graspsim import __version__
from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.config import ExperimentConfig
from graspsim.learn.metrics import COUNT_NAMES, rates


def mean_std(values: np.ndarray) -> tuple[float, float, int]:
    """``values : (n_splits,) float`` with NaN undefined -> (mean, std ddof=1, n undefined)."""
    values = np.asarray(values, dtype=np.float64)
    defined = values[~np.isnan(values)]
    n_undefined = int(len(values) - len(defined))
    mean = float(defined.mean()) if len(defined) else float("nan")
    std = float(defined.std(ddof=1)) if len(defined) > 1 else float("nan")
    return mean, std, n_undefined


def _position(values, value, what: str) -> int:
    """Index of ``value`` in a grid list (None matches None, numbers match to 1e-9)."""
    for i, v in enumerate(values):
        if v is None or value is None or isinstance(v, str) or isinstance(value, str):
            if v == value:
                return i
        elif abs(float(v) - float(value)) <= 1e-9:
            return i
    raise KeyError(f"{what} {value!r} is not in the experiment's grid {list(values)}")


@dataclass(frozen=True)
class ExperimentResult:
    """Per-split scores of every (energy threshold, classifier, bin size, precision cutoff).

    Axes: ``s`` splits, ``t`` energy thresholds, ``c`` classifiers, ``b`` bin sizes, ``k``
    precision cutoffs, ``f`` FPR levels, in the order of the config's lists.

    Attributes
    ----------
    config : ExperimentConfig
    counts : (s, t, c, b, k, 4) int
        TP, FP, FN, TN on the accepted test points (all test points when unfiltered).
    tpr_at_fpr : (s, t, c, b, k, f) float
        Best TPR over prediction cutoffs at FPR <= level, on the accepted test points; NaN where
        they lack a class.
    undefined_leaves : (s, t, c, b) int
        Leaves whose calibration precision is undefined (they follow the config's policy).
    n_leaves : (s, b) int
    seconds : (s, t, c) float
        Fit and predict time of each classifier (the local LR summed over bin sizes).
    convergence_warnings : (s, t, c) int
        scikit-learn ConvergenceWarnings caught while fitting.
    n_rows, n_dropped : int
    source : str
    feature_names : tuple of str
    surrogate_column, truth_column : str
    elapsed_seconds : float
        Wall time of the parallel splits.
    """

    config: ExperimentConfig
    counts: np.ndarray
    tpr_at_fpr: np.ndarray
    undefined_leaves: np.ndarray
    n_leaves: np.ndarray
    seconds: np.ndarray
    convergence_warnings: np.ndarray
    n_rows: int
    n_dropped: int
    source: str
    feature_names: tuple[str, ...]
    surrogate_column: str
    truth_column: str
    elapsed_seconds: float

    def table_setting(self, bin_size: int | None = None,
                      energy_threshold: float | None = None) -> tuple[int, float]:
        """``(bin_size, energy_threshold)``, each defaulting to the config's table setting."""
        cfg = self.config
        return (cfg.table_bin_size if bin_size is None else bin_size,
                cfg.table_energy_threshold if energy_threshold is None else energy_threshold)

    def index(self, classifier: str, bin_size: int, energy_threshold: float, cutoff):
        """Positions ``(t, c, b, k)`` of a cell in the arrays; KeyError if not in the grid."""
        cfg = self.config
        return (
            _position(cfg.energy_thresholds, energy_threshold, "energy threshold"),
            _position(cfg.classifiers, classifier, "classifier"),
            _position(cfg.bin_sizes, bin_size, "bin size"),
            _position(cfg.precision_cutoffs, cutoff, "precision cutoff"),
        )

    def split_metrics(
        self, classifier: str, bin_size: int, energy_threshold: float, cutoff
    ) -> dict[str, np.ndarray]:
        """Per-split numbers of one cell: ``(s,)`` arrays ``tp, fp, fn, tn, precision, recall,
        fpr, predicted, predicted_positive`` (NaN where undefined)."""
        t, c, b, k = self.index(classifier, bin_size, energy_threshold, cutoff)
        cell = self.counts[:, t, c, b, k]
        out = {name: cell[:, j].copy() for j, name in enumerate(COUNT_NAMES)}
        out.update(rates(cell))
        return out

    def split_tpr(self, classifier: str, bin_size: int, energy_threshold: float, cutoff):
        """Per-split TPR at each FPR level of one cell: ``(s, f)`` float."""
        t, c, b, k = self.index(classifier, bin_size, energy_threshold, cutoff)
        return self.tpr_at_fpr[:, t, c, b, k].copy()

    def seconds_per_split(self, classifier: str, energy_threshold: float | None = None) -> float:
        """Mean fit-and-predict seconds of one classifier per split (over thresholds if None)."""
        c = _position(self.config.classifiers, classifier, "classifier")
        if energy_threshold is None:
            return float(self.seconds[:, :, c].mean())
        t = _position(self.config.energy_thresholds, energy_threshold, "energy threshold")
        return float(self.seconds[:, t, c].mean())

    def _cells(self):
        cfg = self.config
        for t, threshold in enumerate(cfg.energy_thresholds):
            for b, bin_size in enumerate(cfg.bin_sizes):
                for c, classifier in enumerate(cfg.classifiers):
                    for k, cutoff in enumerate(cfg.precision_cutoffs):
                        yield (t, c, b, k), {
                            "classifier": classifier,
                            "classifier_label": CLASSIFIER_LABELS[classifier],
                            "bin_size": bin_size,
                            "energy_threshold": threshold,
                            "cutoff": cutoff,
                        }

    def summary(self) -> list[dict]:
        """One record per (energy threshold, bin size, classifier, cutoff); ``cutoff`` None is
        unfiltered. NaN means undefined in every split (``null`` in JSON)."""
        records = []
        for (t, c, b, k), key in self._cells():
            scores = rates(self.counts[:, t, c, b, k])
            record = dict(key)
            record["n_splits"] = self.config.n_splits
            for name in ("precision", "recall", "fpr", "predicted", "predicted_positive"):
                mean, std, n_undefined = mean_std(scores[name])
                record[f"{name}_mean"] = mean
                record[f"{name}_std"] = std
                if name == "precision":
                    record["undefined_splits"] = n_undefined
                elif name in ("recall", "fpr"):
                    record[f"{name}_undefined_splits"] = n_undefined
            filtered = key["cutoff"] is not None
            record["undefined_precision"] = self.config.undefined_precision if filtered else None
            record["undefined_leaves_mean"] = (
                float(self.undefined_leaves[:, t, c, b].mean()) if filtered else None
            )
            record["n_leaves_mean"] = float(self.n_leaves[:, b].mean())
            records.append(record)
        return records

    def tpr_summary(self) -> list[dict]:
        """The prediction-cutoff sweep: one record per cell and FPR level, with ``tpr_mean``,
        ``tpr_std`` and ``undefined_splits`` (accepted test points lacking a class)."""
        records = []
        for (t, c, b, k), key in self._cells():
            for f, level in enumerate(self.config.fpr_levels):
                mean, std, n_undefined = mean_std(self.tpr_at_fpr[:, t, c, b, k, f])
                records.append(
                    {**key, "fpr_level": level, "tpr_mean": mean, "tpr_std": std,
                     "undefined_splits": n_undefined}
                )
        return records

    def timing(self) -> dict[str, float]:
        """Mean fit-and-predict seconds per split and threshold of each classifier."""
        return {
            name: float(self.seconds[:, :, c].mean())
            for c, name in enumerate(self.config.classifiers)
        }

    def provenance(self) -> dict:
        """How the result was made: data, columns, config, versions, timing (JSON-ready)."""
        import joblib
        import sklearn

        return {
            "source": self.source,
            "n_rows": self.n_rows,
            "n_dropped_nonfinite": self.n_dropped,
            "feature_columns": list(self.feature_names),
            "surrogate_column": self.surrogate_column,
            "truth_column": self.truth_column,
            "config": self.config.to_dict(),
            "elapsed_seconds": self.elapsed_seconds,
            "seconds_per_split": self.timing(),
            "convergence_warnings": {
                name: int(self.convergence_warnings[:, :, c].sum())
                for c, name in enumerate(self.config.classifiers)
            },
            "versions": {
                "graspsim": __version__,
                "scikit-learn": sklearn.__version__,
                "numpy": np.__version__,
                "joblib": joblib.__version__,
                "python": platform.python_version(),
            },
        }
