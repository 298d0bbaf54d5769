"""The thesis' experiment (section 3.3): random thirds, three classifiers, kd-tree precision filter.

For every split the rows are shuffled and cut into thirds: *train* (classifiers fitted on the
surrogate label ``energy < threshold``; kd-trees built on its features), *calibration* (the thesis'
"train2": per-leaf precision against the ground truth ``success_rate >= 0.8``) and *test* (scored
against the ground truth). The unfiltered classifiers use the same thirds and ignore the
calibration one. Each classifier is fitted once per split and threshold (the local LR once per bin
size) and reused for every precision cutoff; each kd-tree is built once per split and bin size.
Splits run in parallel with joblib and depend only on ``(seed, split)``, so the result does not
depend on ``n_jobs``.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
from joblib import Parallel, delayed
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits

from graspsim.learn.classifiers import make_classifier
from graspsim.learn.config import ExperimentConfig
from graspsim.learn.dataset import DatasetError, LabelledGrasps
from graspsim.learn.filtering import PrecisionFilter, accepted_leaves, leaf_precision
from graspsim.learn.kdtree import KDTreePartition
from graspsim.learn.metrics import confusion_counts, tpr_at_fpr
from graspsim.learn.results import ExperimentResult
from graspsim.schema import SUCCESS_THRESHOLD, held

#: The thirds of every split, in the order of the shuffled rows.
SPLIT_PARTS: tuple[str, ...] = ("train", "calibration", "test")
#: Fewest rows in each third.
MIN_ROWS_PER_PART = 3


def split_thirds(n_rows: int, split: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Rows of split number ``split``: ``{"train", "calibration", "test"} -> (m,) int``.

    A seeded permutation cut with :func:`numpy.array_split` (the first thirds get the extra
    rows). It depends only on ``(seed, split)``.
    """
    rng = np.random.default_rng([seed, split])
    parts = np.array_split(rng.permutation(n_rows), len(SPLIT_PARTS))
    return dict(zip(SPLIT_PARTS, parts, strict=True))


def _split_random_state(split: int, seed: int) -> int:
    """Seed for the classifiers' own randomness in a split (GP optimizer restarts)."""
    return int(np.random.default_rng([seed, split, 1]).integers(2**31 - 1))


def surrogate_labels(energy: np.ndarray, threshold: float) -> np.ndarray:
    """Surrogate success: ``energy : (n,) float`` below ``threshold`` -> ``(n,) int`` 0/1."""
    return (np.asarray(energy) < threshold).astype(np.int64)


def agreed_threshold(grasps: LabelledGrasps, requested: float = SUCCESS_THRESHOLD,
                     override: bool = False) -> float:
    """The success threshold to learn ``grasps`` against: one truth, the dataset's own.

    A table that carries its threshold (a ``graspsim generate`` folder: its manifest's
    ``[shake] success_threshold``, ``grasps.success_threshold``) is learned at it; the
    ``requested`` default (:data:`graspsim.schema.SUCCESS_THRESHOLD`) follows it. Another
    ``requested`` value is used only with ``override`` (``threshold_override = true``, which the
    run's records name); without it DatasetError says both and the fix. A table that carries
    none is learned at ``requested``."""
    own = grasps.success_threshold
    if own is None or math.isclose(own, requested) or override:
        return requested
    if math.isclose(requested, SUCCESS_THRESHOLD):
        return own
    raise DatasetError(
        f"{grasps.source} was labelled at success rate >= {own:g} (its manifest's [shake] "
        f"success_threshold), but {requested:g} was asked: leave success_threshold out to learn "
        "against the dataset's own truth, or set threshold_override = true to learn against "
        "another one (the records say so)")


def truth_labels(success_rate: np.ndarray,
                 success_threshold: float = SUCCESS_THRESHOLD) -> np.ndarray:
    """Ground-truth success: ``success_rate : (n,) float`` at least the threshold -> bool."""
    return held(success_rate, success_threshold)


def check_grasps(grasps: LabelledGrasps, config: ExperimentConfig) -> None:
    """Refuse a table the experiment cannot use, naming the problem and the fix."""
    n = grasps.n_rows
    need = MIN_ROWS_PER_PART * len(SPLIT_PARTS)
    if n < need:
        raise DatasetError(
            f"{grasps.source}: {n} usable row(s), but splitting into train, calibration and test "
            f"thirds needs at least {need} ({MIN_ROWS_PER_PART} per third); use more grasps"
        )
    truth = truth_labels(grasps.success_rate, config.success_threshold)
    if truth.all() or not truth.any():
        raise DatasetError(
            f"{grasps.source}: the ground truth has a single class: {int(truth.sum())} of {n} "
            f"grasps have {grasps.truth_column} >= {config.success_threshold}; precision and "
            "recall need successes and failures (check the truth column or success_threshold)"
        )
    low, high = float(grasps.energy.min()), float(grasps.energy.max())
    for threshold in config.energy_thresholds:
        k = int(surrogate_labels(grasps.energy, threshold).sum())
        if k < 2 or n - k < 2:
            raise DatasetError(
                f"{grasps.source}: energy threshold {threshold:g} gives a single surrogate class "
                f"({k} of {n} grasps have {grasps.surrogate_column} below it; energies span "
                f"[{low:g}, {high:g}]); choose energy_thresholds inside that range"
            )


def usable_thresholds(grasps: LabelledGrasps, config: ExperimentConfig
                      ) -> tuple[tuple[float, ...], dict[float, str]]:
    """The energy thresholds the experiment can use on ``grasps``, and why the others cannot.

    :func:`run_experiment` refuses a grid in which some split's training third has a single
    surrogate class (every grasp above, or every grasp below, the threshold). That is known
    before any fitting, from the splits' rows.
    """
    dropped = {}
    trains = [split_thirds(grasps.n_rows, k, config.seed)["train"]
              for k in range(config.n_splits)]
    for threshold in config.energy_thresholds:
        labels = surrogate_labels(grasps.energy, threshold)
        below_all = int(labels.sum())
        for k, rows in enumerate(trains):
            y = labels[rows]
            if y.min() == y.max():
                dropped[threshold] = (
                    f"{below_all} of {grasps.n_rows} grasps have energy below {threshold:g}; the "
                    f"training third of split {k} has {'none' if y.max() == 0 else 'only those'}")
                break
    kept = tuple(t for t in config.energy_thresholds if t not in dropped)
    return kept, dropped


def supported_config(grasps: LabelledGrasps, config: ExperimentConfig, warn=None
                     ) -> tuple[ExperimentConfig, dict[float, str]]:
    """``config`` less the energy thresholds ``grasps`` cannot support (:func:`usable_thresholds`)
    and why each was left out; DatasetError when none is left. ``warn(threshold, why)``, if
    given, is told of each one left out first (also when none is left)."""
    kept, dropped = usable_thresholds(grasps, config)
    for threshold, why in dropped.items():
        if warn is not None:
            warn(threshold, why)
    if not kept:
        raise DatasetError(
            "no energy threshold of " + str([f"{t:g}" for t in config.energy_thresholds])
            + " splits every training third into both surrogate classes ("
            + "; ".join(dropped.values()) + "); generate more grasps")
    if dropped:
        config = config.replace(energy_thresholds=kept)
    return config, dropped


def _fit_on_surrogate(name, X, y, *, bin_size, config, split, threshold):
    if y.min() == y.max():
        raise DatasetError(
            f"split {split}, energy threshold {threshold:g}: the training third has a single "
            f"surrogate class ({int(y.sum())} of {len(y)} grasps below the threshold); choose "
            "energy_thresholds nearer the middle of the energies, or use more grasps"
        )
    classifier = make_classifier(
        name,
        bin_size=bin_size,
        lr_c=config.lr_c,
        gp_restarts=config.gp_restarts,
        random_state=_split_random_state(split, config.seed),
    )
    return classifier.fit(X, y)


def _evaluate_split(X, energy, truth, split: int, config: ExperimentConfig):
    """Scores of one split: counts, TPR at the FPR levels, undefined leaves, leaves, seconds.

    BLAS runs single-threaded inside a split: the splits are the unit of parallelism, and on
    matrices this small (a GP's 174 x 174 kernel) a threaded BLAS is many times slower.
    """
    with threadpool_limits(limits=1):
        return _evaluate_split_single_thread(X, energy, truth, split, config)


def _evaluate_split_single_thread(X, energy, truth, split: int, config: ExperimentConfig):
    rows = split_thirds(len(X), split, config.seed)
    X_train, X_cal, X_test = (X[rows[part]] for part in SPLIT_PARTS)
    truth_cal, truth_test = truth[rows["calibration"]], truth[rows["test"]]
    n_thr, n_clf = len(config.energy_thresholds), len(config.classifiers)
    n_bin, n_cut = len(config.bin_sizes), len(config.precision_cutoffs)
    counts = np.zeros((n_thr, n_clf, n_bin, n_cut, 4), dtype=np.int64)
    tpr = np.full((n_thr, n_clf, n_bin, n_cut, len(config.fpr_levels)), np.nan)
    undefined = np.zeros((n_thr, n_clf, n_bin), dtype=np.int64)
    seconds = np.zeros((n_thr, n_clf))
    n_warnings = np.zeros((n_thr, n_clf), dtype=np.int64)

    partitions = [KDTreePartition(bin_size=b).fit(X_train) for b in config.bin_sizes]
    leaves_cal = [p.apply(X_cal) for p in partitions]
    leaves_test = [p.apply(X_test) for p in partitions]
    n_leaves = np.array([p.n_leaves_ for p in partitions], dtype=np.int64)

    for ti, threshold in enumerate(config.energy_thresholds):
        y_train = surrogate_labels(energy[rows["train"]], threshold)
        for ci, name in enumerate(config.classifiers):
            start = time.perf_counter()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConvergenceWarning)
                probabilities = []  # per bin size: (calibration (m,), test (m,)) P(success)
                for bi, bin_size in enumerate(config.bin_sizes):
                    if bi and name != "local_lr":  # a global classifier ignores the bin size
                        probabilities.append(probabilities[0])
                        continue
                    model = _fit_on_surrogate(
                        name, X_train, y_train, bin_size=bin_size, config=config,
                        split=split, threshold=threshold,
                    )
                    probabilities.append(
                        (model.predict_proba(X_cal)[:, 1], model.predict_proba(X_test)[:, 1])
                    )
            seconds[ti, ci] = time.perf_counter() - start
            n_warnings[ti, ci] = sum(issubclass(w.category, ConvergenceWarning) for w in caught)
            for w in caught:
                if not issubclass(w.category, ConvergenceWarning):
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

            for bi in range(n_bin):
                p_cal, p_test = probabilities[bi]
                predicted_test = p_test >= config.prediction_cutoff
                precision, _ = leaf_precision(
                    leaves_cal[bi], p_cal >= config.prediction_cutoff, truth_cal,
                    partitions[bi].n_leaves_,
                )
                undefined[ti, ci, bi] = int(np.isnan(precision).sum())
                for ki, cutoff in enumerate(config.precision_cutoffs):
                    keep = accepted_leaves(precision, cutoff, config.undefined_precision)
                    accept = keep[leaves_test[bi]]
                    counts[ti, ci, bi, ki] = confusion_counts(
                        truth_test[accept], predicted_test[accept]
                    )
                    tpr[ti, ci, bi, ki] = tpr_at_fpr(
                        truth_test[accept], p_test[accept], config.fpr_levels
                    )
    return counts, tpr, undefined, n_leaves, seconds, n_warnings


def run_experiment(
    grasps: LabelledGrasps, config: ExperimentConfig | None = None
) -> ExperimentResult:
    """Run the whole grid over ``config.n_splits`` random splits of ``grasps``.

    Returns an :class:`~graspsim.learn.results.ExperimentResult` holding the per-split raw
    numbers (confusion counts on the accepted test points, TPR at the FPR levels) and their
    summaries. Raises :class:`~graspsim.learn.dataset.DatasetError` for unusable data.
    """
    config = ExperimentConfig() if config is None else config
    threshold = agreed_threshold(grasps, config.success_threshold, config.threshold_override)
    if threshold != config.success_threshold:
        config = config.replace(success_threshold=threshold)
    check_grasps(grasps, config)
    X = np.ascontiguousarray(grasps.features, dtype=np.float64)
    energy = np.asarray(grasps.energy, dtype=np.float64)
    truth = truth_labels(grasps.success_rate, config.success_threshold)
    start = time.perf_counter()
    outcomes = Parallel(n_jobs=config.n_jobs)(
        delayed(_evaluate_split)(X, energy, truth, split, config)
        for split in range(config.n_splits)
    )
    elapsed = time.perf_counter() - start
    counts, tpr, undefined, n_leaves, seconds, n_warnings = (
        np.stack(arrays) for arrays in zip(*outcomes, strict=True)
    )
    return ExperimentResult(
        config=config, counts=counts, tpr_at_fpr=tpr, undefined_leaves=undefined,
        n_leaves=n_leaves, seconds=seconds, convergence_warnings=n_warnings,
        elapsed_seconds=elapsed, **grasps.description())


@dataclass(frozen=True)
class FittedSplit:
    """The models of one split, as :func:`run_experiment` fits them (for figures and checks).

    Attributes
    ----------
    split : int
    rows : dict of "train", "calibration", "test" -> (m,) int
        Rows of ``grasps`` in each third.
    classifier : fitted classifier (trained on the surrogate label of the train third)
    partition : fitted KDTreePartition (built on the train third's features)
    grasps : LabelledGrasps
    config : ExperimentConfig
    bin_size : int
    energy_threshold : float
    """

    split: int
    rows: dict
    classifier: object
    partition: KDTreePartition
    grasps: LabelledGrasps
    config: ExperimentConfig
    bin_size: int
    energy_threshold: float

    def part(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Features ``(m, d)`` and ground truth ``(m,) bool`` of one third."""
        rows = self.rows[name]
        truth = truth_labels(self.grasps.success_rate[rows], self.config.success_threshold)
        return self.grasps.features[rows], truth

    def precision_filter(self, precision_cutoff: float | None) -> PrecisionFilter:
        """The precision filter at ``precision_cutoff``, calibrated on the calibration third."""
        X_cal, truth_cal = self.part("calibration")
        return PrecisionFilter(
            self.classifier,
            self.partition,
            precision_cutoff=precision_cutoff,
            prediction_cutoff=self.config.prediction_cutoff,
            undefined_precision=self.config.undefined_precision,
        ).fit(X_cal, truth_cal.astype(np.int64))


def fit_split(
    grasps: LabelledGrasps,
    classifier: str,
    *,
    bin_size: int,
    energy_threshold: float,
    split: int = 0,
    config: ExperimentConfig | None = None,
) -> FittedSplit:
    """Fit one classifier and kd-tree on the train third of split ``split``, as the experiment
    does (same rows, same models)."""
    config = ExperimentConfig() if config is None else config
    check_grasps(grasps, config.replace(energy_thresholds=(energy_threshold,)))
    rows = split_thirds(grasps.n_rows, split, config.seed)
    X_train = grasps.features[rows["train"]]
    y_train = surrogate_labels(grasps.energy[rows["train"]], energy_threshold)
    with threadpool_limits(limits=1):  # as in run_experiment, so the models are the same
        model = _fit_on_surrogate(
            classifier, X_train, y_train, bin_size=bin_size, config=config, split=split,
            threshold=energy_threshold,
        )
    partition = KDTreePartition(bin_size=bin_size).fit(X_train)
    return FittedSplit(split=split, rows=rows, classifier=model, partition=partition,
                       grasps=grasps, config=config, bin_size=bin_size,
                       energy_threshold=float(energy_threshold))
