"""Precision filtering (thesis section 3.2.2): abstain in the kd-tree leaves where a classifier
trained on the surrogate label has a history of low precision against the ground truth.

Three steps: (1) a classifier is trained on the surrogate label of the training set and a kd-tree
partition is built on the same set; (2) on a second, independent set with ground truth (the
thesis' "train2", here the *calibration* set) the precision ``TP / (TP + FP)`` of the classifier's
predictions at the prediction cutoff is computed per leaf; (3) at test time points in leaves whose
precision is below the precision cutoff are abstained.

A leaf where the classifier predicts no positive on the calibration set (or which holds no
calibration point) has undefined precision (0 / 0). What to do there is a policy,
``undefined_precision``: ``"accept"`` (the default, the thesis' rule: it eliminates "nodes with
a precision of less than this value", and such a node has no precision) or ``"abstain"`` (no
evidence of precision, so no prediction). Neither is a guarantee: see
:class:`graspsim.learn.GuaranteedPrecisionFilter`.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data

#: Policies for leaves whose calibration precision is undefined.
UNDEFINED_PRECISION_POLICIES: tuple[str, ...] = ("abstain", "accept")

#: Tolerance of the ``precision >= cutoff`` comparison, so that 4/5 passes a cutoff of 0.8 that
#: was written as 0.1 * 8.
PRECISION_TOLERANCE = 1e-9


def leaf_precision(
    leaves: np.ndarray, predicted: np.ndarray, truth: np.ndarray, n_leaves: int
) -> tuple[np.ndarray, np.ndarray]:
    """Precision of positive predictions per leaf.

    Parameters
    ----------
    leaves : (n,) int
        Leaf of each calibration point, in ``[0, n_leaves)``.
    predicted : (n,) bool
        Classifier predicts success (probability >= prediction cutoff).
    truth : (n,) bool
        Ground-truth success.
    n_leaves : int

    Returns
    -------
    precision : (n_leaves,) float
        ``TP / (TP + FP)``; NaN where the leaf has no positive prediction.
    n_predicted : (n_leaves,) int
        ``TP + FP`` per leaf.
    """
    leaves = np.asarray(leaves, dtype=np.intp)
    predicted = np.asarray(predicted, dtype=bool)
    truth = np.asarray(truth, dtype=bool)
    true_positive = np.bincount(leaves[predicted & truth], minlength=n_leaves)
    n_predicted = np.bincount(leaves[predicted], minlength=n_leaves)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(n_predicted > 0, true_positive / n_predicted, np.nan)
    return precision, n_predicted


def accepted_leaves(
    precision: np.ndarray, precision_cutoff: float | None, undefined_precision: str = "accept"
) -> np.ndarray:
    """Leaves kept by the filter: ``precision : (n_leaves,) float`` (NaN undefined) -> bool.

    ``precision_cutoff=None`` keeps every leaf (no filtering). Otherwise a leaf is kept when its
    precision is at least the cutoff ("nodes with a precision of less than this value are not
    predicted on"); undefined leaves follow ``undefined_precision``.
    """
    precision = np.asarray(precision, dtype=np.float64)
    if precision_cutoff is None:
        return np.ones(precision.shape, dtype=bool)
    _check_policy(undefined_precision)
    undefined = np.isnan(precision)
    keep = np.zeros(precision.shape, dtype=bool)
    keep[~undefined] = precision[~undefined] >= precision_cutoff - PRECISION_TOLERANCE
    keep[undefined] = undefined_precision == "accept"
    return keep


def _check_policy(policy: str) -> None:
    if policy not in UNDEFINED_PRECISION_POLICIES:
        raise ValueError(
            f"undefined_precision must be one of {UNDEFINED_PRECISION_POLICIES}, got {policy!r}"
        )


def _check_fraction(name: str, value, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if (
        not isinstance(value, numbers.Real)
        or isinstance(value, bool)
        or not 0.0 <= float(value) <= 1.0
    ):
        raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")


class SelectivePrediction:
    """Prediction for a fitted filter over ``classifier`` and ``partition``: every point gets the
    wrapped classifier's label at ``prediction_cutoff``; ``accept`` says where it stands (the
    fitted ``leaf_accepted_``). Shared by the thesis' and the guaranteed filter.

    With ``prefit=True`` (the thesis' use) the wrapped classifier and partition are fitted
    already, on the training third with the surrogate label, and ``fit`` only calibrates; with
    ``prefit=False`` ``fit`` first fits clones of them on its own ``(X, y)`` (scikit-learn's
    clone-and-fit contract, as ``SelectFromModel(prefit=False)``). Either way the fitted ones are
    ``classifier_`` and ``partition_``."""

    def _calibration_truth(self, X, y) -> tuple[np.ndarray, np.ndarray]:
        """Check ``(X, y)``, set ``classifier_``, ``partition_`` and ``classes_``; returns ``X``
        as floats and the ground truth ``y == classes_[1]``."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        if self.prefit:
            check_is_fitted(self.classifier)
            check_is_fitted(self.partition)
            self.classifier_, self.partition_ = self.classifier, self.partition
        else:
            self.classifier_ = clone(self.classifier).fit(X, y)
            self.partition_ = clone(self.partition).fit(X)
        classes = np.asarray(self.classifier_.classes_)
        if len(classes) != 2:
            raise ValueError("Only binary classification is supported: the classifier has "
                             f"classes {classes.tolist()}")
        unknown = np.setdiff1d(np.unique(y), classes)
        if unknown.size:
            raise ValueError(
                f"ground truth labels {unknown.tolist()} are not among the classifier's classes "
                f"{classes.tolist()}"
            )
        self.classes_ = classes
        return X, y == classes[1]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False
        return tags

    def _positive(self, X) -> np.ndarray:
        return self.classifier_.predict_proba(X)[:, 1] >= self.prediction_cutoff

    def predict_proba(self, X) -> np.ndarray:
        """The wrapped classifier's probabilities, ``(n, 2)``, for every point."""
        check_is_fitted(self, "leaf_accepted_")
        return self.classifier_.predict_proba(X)

    def predict(self, X) -> np.ndarray:
        """Label of every point of ``X : (n, d)`` at the prediction cutoff -> ``(n,)``."""
        check_is_fitted(self, "leaf_accepted_")
        return self.classes_[self._positive(X).astype(np.intp)]

    def accept(self, X) -> np.ndarray:
        """Whether the filter predicts each point: ``X : (n, d)`` -> ``(n,) bool``."""
        check_is_fitted(self, "leaf_accepted_")
        return self.leaf_accepted_[self.partition_.apply(X)]

    def predict_selective(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Labels and accept mask: ``X : (n, d)`` -> ``((n,) labels, (n,) bool)``.

        Labels are given for every point; the prediction stands only where the mask is True.
        """
        return self.predict(X), self.accept(X)


class PrecisionFilter(SelectivePrediction, ClassifierMixin, BaseEstimator):
    """A fitted classifier that abstains in the partition's low-precision leaves.

    ``fit`` is the calibration step: it takes the second training set with *ground-truth* labels;
    the wrapped classifier and partition must already be fitted on the first training set (they
    are not refitted). ``predict`` keeps scikit-learn's contract (a label for every point, the
    wrapped classifier's at the prediction cutoff); :meth:`predict_selective` adds the accept mask.

    Parameters
    ----------
    classifier : binary classifier with ``predict_proba``, fitted unless ``prefit=False``
        ``classes_[1]`` is the positive class (success).
    partition : :class:`~graspsim.learn.kdtree.KDTreePartition` (anything with ``apply``),
        fitted unless ``prefit=False``
    precision_cutoff : float in [0, 1] or None
        Leaves with calibration precision below it are abstained; None keeps all leaves.
    prediction_cutoff : float in [0, 1]
        Probability of the positive class at or above which a point is predicted positive.
    undefined_precision : "accept" or "abstain"
        Policy for leaves without a positive calibration prediction ("accept": the thesis' rule).
    prefit : bool
        True: ``classifier`` and ``partition`` are fitted already and ``fit`` only calibrates
        (NotFittedError otherwise); False: ``fit`` fits clones of them on its ``(X, y)`` first.

    Attributes
    ----------
    classifier_, partition_ : the fitted classifier and partition
    classes_ : (2,) array
        The wrapped classifier's classes.
    leaf_precision_ : (n_leaves,) float
        Calibration precision per leaf, NaN where undefined.
    leaf_predicted_ : (n_leaves,) int
        Positive calibration predictions per leaf (``TP + FP``).
    leaf_accepted_ : (n_leaves,) bool
        Leaves where the filter predicts.
    n_undefined_leaves_ : int
        Leaves whose precision is undefined (they follow ``undefined_precision``).
    """

    def __init__(
        self,
        classifier,
        partition,
        precision_cutoff: float | None = 0.8,
        prediction_cutoff: float = 0.5,
        undefined_precision: str = "accept",
        prefit: bool = True,
    ):
        self.classifier, self.partition, self.prefit = classifier, partition, prefit
        self.precision_cutoff, self.prediction_cutoff = precision_cutoff, prediction_cutoff
        self.undefined_precision = undefined_precision

    def fit(self, X, y) -> PrecisionFilter:
        """Calibrate on ``X : (n, d) float`` with ground truth ``y : (n,)`` in ``classes_``."""
        _check_fraction("precision_cutoff", self.precision_cutoff, allow_none=True)
        _check_fraction("prediction_cutoff", self.prediction_cutoff)
        _check_policy(self.undefined_precision)
        X, truth = self._calibration_truth(X, y)
        predicted = self._positive(X)
        leaves = self.partition_.apply(X)
        self.leaf_precision_, self.leaf_predicted_ = leaf_precision(
            leaves, predicted, truth, self.partition_.n_leaves_
        )
        self.leaf_accepted_ = accepted_leaves(
            self.leaf_precision_, self.precision_cutoff, self.undefined_precision
        )
        self.n_undefined_leaves_ = int(np.isnan(self.leaf_precision_).sum())
        return self
