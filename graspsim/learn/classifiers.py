"""The thesis' three classifiers (sections 3.2.3, 3.2.4 and 3.3), as scikit-learn estimators.

- :class:`GlobalGPClassifier`: standardise, PCA to the first two principal components, Gaussian
  process classifier (Laplace approximation, constant * RBF kernel with its hyperparameters fitted
  by maximum marginal likelihood).
- :class:`GlobalLogisticRegression`: standardise, L2-regularised ("ridge") logistic regression.
- :class:`LocalLogisticRegression`: one ridge logistic regression per leaf of the kd-tree built on
  the training set; a leaf that holds one class predicts that class's Laplace-smoothed frequency.

All three are trained on the surrogate label and output ``predict_proba``; the precision filter
(:mod:`graspsim.learn.filtering`) decides where their predictions are trusted.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.decomposition import PCA
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import RBF, ConstantKernel
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.multiclass import check_classification_targets, type_of_target
from sklearn.utils.validation import check_is_fitted, validate_data

from graspsim.learn.kdtree import KDTreePartition

#: Names used in configs, results and the command line, with the thesis' table headings.
CLASSIFIER_LABELS: dict[str, str] = {
    "global_gp": "Global GP",
    "global_lr": "Global LR",
    "local_lr": "Local LR",
}


def _fit_inputs(estimator, X, y):
    """Shared validation: finite 2-D ``X``, classification ``y`` with at least two classes."""
    X, y = validate_data(estimator, X, y, dtype=np.float64)
    check_classification_targets(y)
    classes = np.unique(y)
    if len(classes) < 2:
        raise ValueError(
            f"{type(estimator).__name__} needs samples of at least 2 classes, but the data "
            f"contains only one class: {classes[0]!r}"
        )
    return X, y, classes


class _PipelinePrediction:
    """``predict_proba`` and ``predict`` of an estimator whose fitted model is ``pipeline_``."""

    def predict_proba(self, X) -> np.ndarray:
        """``X : (n, d)`` -> ``(n, n_classes)`` probabilities, columns in ``classes_`` order."""
        check_is_fitted(self, "pipeline_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return self.pipeline_.predict_proba(X)

    def predict(self, X) -> np.ndarray:
        """Most probable class of each row of ``X : (n, d)`` -> ``(n,)``."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]


class GlobalGPClassifier(_PipelinePrediction, ClassifierMixin, BaseEstimator):
    """Global GP: ``StandardScaler -> PCA(n_components) -> GaussianProcessClassifier``.

    The thesis reduces the 11 metrics to two principal components because a GP is expensive in
    high dimension (section 3.3).

    Parameters
    ----------
    n_components : int
        Principal components kept (capped at the number of features and samples).
    kernel : sklearn kernel or None
        None means ``ConstantKernel(1.0) * RBF(1.0)`` with both hyperparameters fitted.
    optimizer : "fmin_l_bfgs_b" or None
        Passed to :class:`~sklearn.gaussian_process.GaussianProcessClassifier`; None keeps the
        kernel's hyperparameters fixed.
    n_restarts_optimizer : int
    random_state : int or None
        Only used by optimizer restarts.

    Attributes
    ----------
    classes_ : (n_classes,) array
    pipeline_ : sklearn.pipeline.Pipeline
        The fitted scaler, PCA and GP.
    n_features_in_ : int
    """

    def __init__(
        self,
        n_components: int = 2,
        kernel=None,
        optimizer: str | None = "fmin_l_bfgs_b",
        n_restarts_optimizer: int = 0,
        random_state=None,
    ):
        self.n_components, self.kernel = n_components, kernel
        self.optimizer, self.n_restarts_optimizer = optimizer, n_restarts_optimizer
        self.random_state = random_state

    def fit(self, X, y) -> GlobalGPClassifier:
        """Fit on ``X : (n, d) float`` and surrogate labels ``y : (n,)``."""
        X, y, _ = _fit_inputs(self, X, y)
        if not isinstance(self.n_components, numbers.Integral) or self.n_components < 1:
            raise ValueError(f"n_components must be a positive integer, got {self.n_components!r}")
        kernel = (
            ConstantKernel(1.0) * RBF(1.0) if self.kernel is None else clone(self.kernel)
        )
        n_components = int(min(self.n_components, X.shape[0], X.shape[1]))
        self.pipeline_ = Pipeline(
            [
                ("standardise", StandardScaler()),
                ("pca", PCA(n_components=n_components)),
                (
                    "gp",
                    GaussianProcessClassifier(
                        kernel=kernel,
                        optimizer=self.optimizer,
                        n_restarts_optimizer=self.n_restarts_optimizer,
                        # Each optimizer step finds its Laplace mode from zero (scikit-learn's
                        # default). A warm start (reusing the last step's mode) was 1.3x faster
                        # but not the same answer: after one extreme trial step the carried mode
                        # overflowed (log1p(exp) in _gpc.py) and poisoned every later step; on
                        # the thesis dataset 2 of 100 splits ended degenerate (log marginal
                        # likelihood -inf and -26,695; one probability for every grasp, 0 or 1).
                        warm_start=False,
                        random_state=self.random_state,
                    ),
                ),
            ]
        ).fit(X, y)
        self.classes_ = self.pipeline_.classes_
        return self


class GlobalLogisticRegression(_PipelinePrediction, ClassifierMixin, BaseEstimator):
    """Global ridge logistic regression: ``StandardScaler -> LogisticRegression(C)`` (L2).

    Parameters
    ----------
    C : float
        Inverse L2 regularisation strength (scikit-learn's ``C``; ``l1_ratio`` stays 0).
    max_iter : int

    Attributes
    ----------
    classes_ : (n_classes,) array
    pipeline_ : sklearn.pipeline.Pipeline
    n_iter_ : (1,) int
        Solver iterations.
    n_features_in_ : int
    """

    def __init__(self, C: float = 1.0, max_iter: int = 1000):
        self.C = C
        self.max_iter = max_iter

    def fit(self, X, y) -> GlobalLogisticRegression:
        """Fit on ``X : (n, d) float`` and surrogate labels ``y : (n,)``."""
        X, y, _ = _fit_inputs(self, X, y)
        self.pipeline_ = Pipeline(
            [
                ("standardise", StandardScaler()),
                ("ridge", LogisticRegression(C=self.C, l1_ratio=0.0, max_iter=self.max_iter)),
            ]
        ).fit(X, y)
        self.classes_ = self.pipeline_.classes_
        self.n_iter_ = self.pipeline_["ridge"].n_iter_
        return self


class LocalLogisticRegression(ClassifierMixin, BaseEstimator):
    """One ridge logistic regression per kd-tree leaf (thesis section 3.2.4). Binary only.

    Features are standardised once on the whole training set (not per leaf, which would blow up
    the tiny spread of a small leaf), the kd-tree is built on the training set with ``bin_size``
    and each leaf gets its own ``LogisticRegression(C)``. A point is routed to the model of the
    leaf it falls in. A leaf whose training points all have one class cannot fit a regression; it
    predicts the Laplace-smoothed frequency of the positive class, ``(k + s) / (m + 2 s)`` for ``k``
    positives among its ``m`` points with ``s = smoothing``.

    Parameters
    ----------
    bin_size : int, >= 2
        The kd-tree's bin size.
    C : float
        Inverse L2 regularisation strength of every leaf's regression.
    smoothing : float, > 0
        Pseudo-count ``s`` of the one-class leaves' frequency.
    max_iter : int

    Attributes
    ----------
    classes_ : (2,) array
    scaler_ : StandardScaler
    partition_ : KDTreePartition
        The tree; built on the raw features, which gives the same leaves as the standardised ones.
    leaf_models_ : list of LogisticRegression or None, one per leaf
    leaf_constant_ : (n_leaves,) float
        Smoothed positive-class frequency of the one-class leaves, NaN where a model was fitted.
    n_iter_ : (n_fitted_leaves,) int
        Solver iterations of each leaf that fitted a regression.
    n_features_in_ : int
    """

    def __init__(
        self, bin_size: int = 30, C: float = 1.0, smoothing: float = 1.0, max_iter: int = 1000
    ):
        self.bin_size, self.C = bin_size, C
        self.smoothing, self.max_iter = smoothing, max_iter

    def fit(self, X, y) -> LocalLogisticRegression:
        """Fit on ``X : (n, d) float`` and binary surrogate labels ``y : (n,)``."""
        X, y, classes = _fit_inputs(self, X, y)
        if len(classes) > 2:
            raise ValueError(
                "Only binary classification is supported. The type of the target is "
                f"{type_of_target(y)} ({len(classes)} classes)."
            )
        if not self.smoothing > 0:
            raise ValueError(f"smoothing must be > 0, got {self.smoothing!r}")
        self.classes_ = classes
        positive = y == classes[1]
        self.scaler_ = StandardScaler().fit(X)
        Z = self.scaler_.transform(X)
        self.partition_ = KDTreePartition(bin_size=self.bin_size).fit(X)
        models: list[LogisticRegression | None] = []
        constant = np.full(self.partition_.n_leaves_, np.nan)
        for leaf, rows in enumerate(self.partition_.leaf_indices_):
            k = int(positive[rows].sum())
            if 0 < k < len(rows):
                model = LogisticRegression(C=self.C, l1_ratio=0.0, max_iter=self.max_iter)
                models.append(model.fit(Z[rows], positive[rows]))
            else:
                models.append(None)
                constant[leaf] = (k + self.smoothing) / (len(rows) + 2 * self.smoothing)
        self.leaf_models_ = models
        self.leaf_constant_ = constant
        self.n_iter_ = np.asarray(
            [int(m.n_iter_[0]) for m in models if m is not None], dtype=np.intp
        )
        return self

    def predict_proba(self, X) -> np.ndarray:
        """``X : (n, d)`` -> ``(n, 2)`` probabilities, columns in ``classes_`` order."""
        check_is_fitted(self, "leaf_models_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        leaves = self.partition_.apply(X)
        Z = self.scaler_.transform(X)
        positive = np.empty(len(X))
        for leaf in np.unique(leaves):
            at = leaves == leaf
            model = self.leaf_models_[leaf]
            if model is None:
                positive[at] = self.leaf_constant_[leaf]
            else:
                positive[at] = model.predict_proba(Z[at])[:, 1]
        return np.column_stack([1.0 - positive, positive])

    def predict(self, X) -> np.ndarray:
        """Most probable class of each row of ``X : (n, d)`` -> ``(n,)``."""
        positive = self.predict_proba(X)[:, 1]
        return self.classes_[(positive > 0.5).astype(np.intp)]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False
        return tags


def make_classifier(
    name: str,
    *,
    bin_size: int = 30,
    lr_c: float = 1.0,
    gp_restarts: int = 0,
    random_state=None,
) -> BaseEstimator:
    """An unfitted classifier by its config name (a key of :data:`CLASSIFIER_LABELS`)."""
    if name == "global_gp":
        return GlobalGPClassifier(n_restarts_optimizer=gp_restarts, random_state=random_state)
    if name == "global_lr":
        return GlobalLogisticRegression(C=lr_c)
    if name == "local_lr":
        return LocalLogisticRegression(bin_size=bin_size, C=lr_c)
    raise ValueError(f"unknown classifier {name!r}; choose from {sorted(CLASSIFIER_LABELS)}")
