"""Learn-then-Test on the classifier's confidence, through MAPIE: a second guaranteed method.

:class:`LearnThenTestFilter` accepts the points whose predicted probability of success reaches a
threshold ``lambda`` chosen by MAPIE's ``BinaryClassificationController`` (``risk="precision"``,
Angelopoulos et al., "Learn then Test", 2021): every threshold of a grid fixed before any label
is seen (``prediction_cutoff``, ``prediction_cutoff + step``, ..., 0.99) is a hypothesis "the
precision of {p >= lambda} is below ``target``", tested on the calibration set's ground truth
with MAPIE's p-value (Hoeffding-Bentkus), and its Bonferroni-Holm procedure keeps the family-
wise error at ``delta``; among the thresholds whose precision is certified, the lowest (the
largest accepted set) is used. With probability at least ``1 - delta`` over the calibration
draw, the accepted set's precision is at least ``target``. When no threshold is certified the
filter accepts nothing (``threshold_`` is infinite).

It differs from :class:`~graspsim.learn.guarantee.GuaranteedPrecisionFilter` in what it
certifies: a confidence level of the classifier instead of a region of kd-tree leaves, and it
needs no ordering half (the grid is fixed in advance), so the whole calibration third tests.
The grid starts at the prediction cutoff so that the accepted points are predicted successes.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data


class LearnThenTestFilter(ClassifierMixin, BaseEstimator):
    """A fitted classifier that abstains below a confidence certified by Learn-then-Test.

    ``fit`` is the calibration step (ground-truth labels; the wrapped classifier is already
    fitted on the surrogate labels and is not refitted). ``predict`` keeps scikit-learn's
    contract (a label for every point at ``prediction_cutoff``); :meth:`predict_selective` adds
    the accept mask.

    Parameters
    ----------
    classifier : fitted binary classifier with ``predict_proba``
    target, delta : float in (0, 1)
        Precision to certify and the allowed probability that it is not met.
    prediction_cutoff : float in (0, 1)
        Probability at which the classifier predicts success; the grid's first threshold.
    step : float in (0, 1)
        Spacing of the threshold grid.

    Attributes
    ----------
    threshold_ : float
        The certified threshold (``inf``: nothing certified).
    valid_thresholds_ : (m,) float
        Every threshold of the grid whose precision was certified.
    classes_ : (2,) the wrapped classifier's classes.
    """

    def __init__(self, classifier, target: float = 0.9, delta: float = 0.1,
                 prediction_cutoff: float = 0.5, step: float = 0.01):
        self.classifier, self.target, self.delta = classifier, target, delta
        self.prediction_cutoff, self.step = prediction_cutoff, step

    def _check_params(self) -> None:
        for name in ("target", "delta", "prediction_cutoff", "step"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Real) or not 0.0 < float(value) < 1.0:
                raise ValueError(f"{name} must be a number strictly between 0 and 1, got "
                                 f"{value!r}")

    def grid(self) -> np.ndarray:
        """The thresholds tested, fixed before any label is seen."""
        return np.round(np.arange(self.prediction_cutoff, 1.0 - 1e-9, self.step), 10)

    def fit(self, X, y) -> LearnThenTestFilter:
        """Calibrate on ground truth ``y : (n,)`` of ``X : (n, d)``."""
        from mapie.risk_control import BinaryClassificationController

        self._check_params()
        check_is_fitted(self.classifier)
        X, y = validate_data(self, X, y, reset=True)
        check_classification_targets(y)
        self.classes_ = np.asarray(self.classifier.classes_)
        if len(self.classes_) != 2:
            raise ValueError("LearnThenTestFilter needs a binary classifier")
        unknown = sorted(set(np.unique(y).tolist()) - set(self.classes_.tolist()), key=str)
        if unknown:
            raise ValueError(f"ground truth labels {unknown} are not among the classifier's "
                             f"classes {self.classes_.tolist()}")
        truth = (y == self.classes_[1]).astype(np.int64)
        controller = BinaryClassificationController(
            self.classifier.predict_proba, risk="precision", target_level=float(self.target),
            confidence_level=1.0 - float(self.delta), list_predict_params=self.grid())
        with warnings.catch_warnings():
            # MAPIE's notes that no threshold, or every one, is certified: the result says so
            # (threshold_ inf, or the grid's first)
            warnings.filterwarnings("ignore", message="No predict parameters")
            warnings.filterwarnings("ignore", message="All provided predict_params")
            controller.calibrate(X, truth)
        valid = np.asarray(controller.valid_predict_params, dtype=np.float64).ravel()
        self.valid_thresholds_ = np.sort(valid)
        self.threshold_ = float(valid.min()) if valid.size else float("inf")
        return self

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self, "threshold_")
        return self.classifier.predict_proba(validate_data(self, X, reset=False))

    def predict(self, X) -> np.ndarray:
        """Label of every point at the prediction cutoff -> ``(n,)``."""
        positive = self.predict_proba(X)[:, 1] >= self.prediction_cutoff
        return self.classes_[positive.astype(np.intp)]

    def accept(self, X) -> np.ndarray:
        """Whether the filter predicts each point (confidence at least ``threshold_``)."""
        return self.predict_proba(X)[:, 1] >= self.threshold_

    def predict_selective(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Labels and accept mask: ``X : (n, d)`` -> ``((n,) labels, (n,) bool)``."""
        return self.predict(X), self.accept(X)
