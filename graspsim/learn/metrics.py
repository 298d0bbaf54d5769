"""Scores of selective predictions: confusion counts, precision, recall, false-positive rate and the
true-positive rate reached at a given false-positive rate (the prediction-cutoff sweep).

Undefined rates (0 / 0) are NaN, never 0: a split where nothing is predicted positive has no
precision, and is left out of means and counted instead.
"""

from __future__ import annotations

import numpy as np

#: Order of the last axis of confusion-count arrays.
COUNT_NAMES: tuple[str, ...] = ("tp", "fp", "fn", "tn")


def confusion_counts(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """``truth, predicted : (n,) bool`` -> ``(4,) int``: TP, FP, FN, TN."""
    truth = np.asarray(truth, dtype=bool)
    predicted = np.asarray(predicted, dtype=bool)
    tp = int(np.count_nonzero(truth & predicted))
    fp = int(np.count_nonzero(~truth & predicted))
    fn = int(np.count_nonzero(truth & ~predicted))
    return np.array([tp, fp, fn, len(truth) - tp - fp - fn], dtype=np.int64)


def _ratio(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
    numerator = np.asarray(numerator, dtype=np.float64)
    denominator = np.asarray(denominator, dtype=np.float64)
    out = np.full(np.broadcast(numerator, denominator).shape, np.nan)
    np.divide(numerator, denominator, out=out, where=denominator > 0)
    return out


def rates(counts: np.ndarray) -> dict[str, np.ndarray]:
    """Rates from ``counts : (..., 4) int`` (TP, FP, FN, TN) -> dict of ``(...)`` float arrays.

    ``precision = TP/(TP+FP)``, ``recall = TP/(TP+FN)``, ``fpr = FP/(FP+TN)``, NaN where the
    denominator is 0; ``predicted`` is the number of points (accepted predictions) and
    ``predicted_positive = TP + FP``.
    """
    counts = np.asarray(counts)
    tp, fp, fn, tn = (counts[..., k] for k in range(4))
    return {
        "precision": _ratio(tp, tp + fp),
        "recall": _ratio(tp, tp + fn),
        "fpr": _ratio(fp, fp + tn),
        "predicted": (tp + fp + fn + tn).astype(np.float64),
        "predicted_positive": (tp + fp).astype(np.float64),
    }


def tpr_at_fpr(truth: np.ndarray, score: np.ndarray, fpr_levels) -> np.ndarray:
    """Best true-positive rate over prediction cutoffs whose false-positive rate is at most each
    level.

    Parameters
    ----------
    truth : (n,) bool
        Ground-truth success.
    score : (n,) float
        Predicted probability of success; a cutoff ``t`` predicts positive where ``score >= t``.
    fpr_levels : (k,) float in [0, 1]

    Returns
    -------
    (k,) float
        NaN when ``truth`` lacks positives or negatives (the ROC curve is undefined). Agrees with
        the step-wise maximum of :func:`sklearn.metrics.roc_curve`.
    """
    truth = np.asarray(truth, dtype=bool)
    score = np.asarray(score, dtype=np.float64)
    levels = np.asarray(fpr_levels, dtype=np.float64)
    n_pos = int(truth.sum())
    n_neg = len(truth) - n_pos
    if n_pos == 0 or n_neg == 0:
        return np.full(levels.shape, np.nan)
    order = np.argsort(-score, kind="stable")
    score, truth = score[order], truth[order]
    # One ROC point per distinct score: everything at or above it is predicted positive.
    last_of_value = np.r_[np.flatnonzero(np.diff(score) != 0), len(score) - 1]
    tpr = np.r_[0.0, np.cumsum(truth)[last_of_value] / n_pos]
    fpr = np.r_[0.0, np.cumsum(~truth)[last_of_value] / n_neg]
    # fpr is non-decreasing along the curve, so the best tpr within a level is at its last point.
    reach = np.searchsorted(fpr, levels + 1e-12, side="right") - 1
    return tpr[reach]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95% by default) of a proportion k / n ((0, 1) for n = 0)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(centre - half), float(centre + half)
