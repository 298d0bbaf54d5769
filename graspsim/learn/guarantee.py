"""A precision filter with a guarantee: the accepted region's precision is at least ``target``
with probability at least ``1 - delta`` over the calibration data.

The thesis accepts a kd-tree leaf when the point estimate of its calibration precision reaches
the cutoff. With leaves of under 30 training points a leaf holds a handful of calibration
positives, so that estimate is noisy and the promise is not kept. Per-leaf confidence bounds do
not help: with five positives, even 5 of 5 correct gives a one-sided 90% Clopper-Pearson lower
bound of 0.63. So the guarantee is made for a *pooled* set of leaves, with Learn-then-Test's
fixed-sequence testing (Angelopoulos et al. 2021):

1. The calibration rows are split (seeded) into an *ordering* part and a *testing* part
   (``order_fraction``).
2. On the ordering part the leaves are ranked by their smoothed precision ``(TP + 1) / (TP + FP
   + 2)`` (ties: more positive predictions first). Prefixes of that ranking are nested candidate
   regions ``S_1 ⊂ S_2 ⊂ ...``, fixed before the testing part's labels are looked at.
3. On the testing part, each region's pooled precision ``TP / (TP + FP)`` over the points it
   predicts positive gets a one-sided Clopper-Pearson lower bound at level ``delta``
   (:func:`precision_lower_bound`). Regions are tested in order, the first ones skipped while
   they hold fewer positive predictions than any bound could certify (``min_predictions``, a
   count that uses no label; so is skipping a leaf that adds no testing prediction: the
   hypotheses then depend on the testing rows' features but never on their labels, and the
   guarantee holds given those features); the filter accepts the last region whose bound reaches
   ``target``
   before the first that does not. Testing nested hypotheses in a fixed order, each at level
   ``delta``, and stopping at the first failure keeps the family-wise error at ``delta``: the
   accepted region's true precision is below ``target`` with probability at most ``delta``.

The guarantee is about the region's precision on the population the calibration rows are drawn
from. A test third's realized precision is itself a sample: a region whose true precision is just
above ``target`` falls below it on about half of the test sets, which is why the method certifies
with a margin (the lower bound) and why the violation rates it is judged by carry their own
sampling error.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from scipy.stats import beta, binom
from sklearn.base import BaseEstimator, ClassifierMixin

from graspsim.learn.filtering import SelectivePrediction, _check_fraction


def precision_lower_bound(true_positive, n_predicted, delta: float) -> np.ndarray:
    """One-sided Clopper-Pearson lower bound at level ``delta`` of a precision TP / n.

    ``true_positive``, ``n_predicted``: int arrays (or scalars). 0 where TP = 0 or n = 0.
    """
    tp = np.asarray(true_positive, dtype=np.float64)
    n = np.asarray(n_predicted, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        bound = beta.ppf(delta, np.maximum(tp, 1.0), np.maximum(n - tp + 1.0, 1.0))
    return np.where((tp > 0) & (n > 0), bound, 0.0)


def min_predictions(target: float, delta: float) -> int:
    """Fewest positive predictions whose bound can reach ``target`` (all of them correct):
    the smallest n with ``target ** n <= delta``."""
    return max(1, math.ceil(math.log(delta) / math.log(target))) if target > 0 else 1


def certification_probability(n_predictions: int, precision: float, target: float,
                              delta: float) -> float:
    """The chance that a region fixed in advance is certified: with ``n_predictions`` positive
    predictions among the calibration rows, each correct with probability ``precision``, that
    their one-sided Clopper-Pearson bound at level ``delta`` (:func:`precision_lower_bound`)
    reaches ``target``. ``P(K >= k*)`` for ``K ~ Binomial(n, precision)``, ``k*`` the fewest
    correct predictions whose bound reaches the target; 0 when even ``n`` of ``n`` does not
    (fewer than :func:`min_predictions`).

    It measures what a calibration set of a given size can certify at all: a region known
    before any label is read and tested once, with no ordering split and no multiplicity, is
    the most favourable case of every method here."""
    n = int(n_predictions)
    if n < min_predictions(target, delta):
        return 0.0
    k = np.arange(n + 1)
    reaching = np.flatnonzero(precision_lower_bound(k, np.full_like(k, n), delta) >= target)
    if not len(reaching):
        return 0.0
    return float(binom.sf(reaching[0] - 1, n, precision))


def rank_leaves(true_positive, n_predicted, prior=0.5, strength: float = 2.0) -> np.ndarray:
    """Leaves from the most to the least promising by their smoothed precision
    ``(TP + s m) / (TP + FP + s)`` (by default ``(TP + 1) / (TP + FP + 2)``), ties broken by
    more positive predictions first.

    ``true_positive``, ``n_predicted``: ``(n_leaves,)`` counts of the *ordering* data;
    ``prior`` (``m``): a number or ``(n_leaves,)`` prior precisions, worth ``strength``
    (``s``) predictions.
    """
    tp = np.asarray(true_positive, dtype=np.float64)
    n = np.asarray(n_predicted, dtype=np.float64)
    return np.lexsort((-n, -(tp + strength * np.asarray(prior)) / (n + strength)))


def fixed_sequence_test(order, true_positive, n_predicted, target: float, delta: float,
                        max_prefix: int | None = None, start: int = 1) -> tuple[int, float, int]:
    """Learn-then-Test's fixed-sequence test of the nested regions ``order[:1], order[:2], ...``.

    ``true_positive``, ``n_predicted``: ``(n_leaves,)`` counts of the *testing* data, which must
    not have chosen ``order``. Regions with fewer positive predictions than any bound could
    certify (:func:`min_predictions`) or that add no testing prediction are skipped (label-free
    choices); the rest are tested in order at level ``delta`` until the first whose Clopper-Pearson
    bound is below ``target``. Only the first ``max_prefix`` leaves are considered (all by
    default), and only the prefixes of at least ``start`` leaves (a label-free choice too: it
    must not look at the testing data's outcomes). Returns ``(accepted prefix length, its
    bound, regions tested)``; ``(0, 0.0, k)`` when nothing is certified.
    """
    order = np.asarray(order, dtype=np.intp)
    if max_prefix is not None:
        order = order[:max_prefix]
    cum_tp = np.cumsum(np.asarray(true_positive)[order])
    cum_n = np.cumsum(np.asarray(n_predicted)[order])
    bounds = precision_lower_bound(cum_tp, cum_n, delta)
    first = min_predictions(target, delta)
    accepted_prefix, bound, tested = 0, 0.0, 0
    for k in range(len(order)):
        if k + 1 < start or cum_n[k] < first or (k > 0 and cum_n[k] == cum_n[k - 1]):
            # too few predictions for any bound to reach the target, or a leaf that adds no
            # testing prediction (the region stays the first prefix with that evidence)
            continue
        tested += 1
        if bounds[k] < target:
            break
        accepted_prefix, bound = k + 1, float(bounds[k])
    return accepted_prefix, bound, tested


class GuaranteedPrecisionFilter(SelectivePrediction, ClassifierMixin, BaseEstimator):
    """A fitted classifier that predicts only in a region certified to have precision >= target.

    ``fit`` takes the calibration set with *ground-truth* labels; the wrapped classifier and the
    partition must already be fitted (on the training third, with the surrogate label).
    ``predict`` keeps scikit-learn's contract; :meth:`predict_selective` adds the accept mask.

    Parameters
    ----------
    classifier : binary classifier with ``predict_proba``, fitted unless ``prefit=False``
    partition : :class:`~graspsim.learn.kdtree.KDTreePartition` (anything with ``apply``),
        fitted unless ``prefit=False``
    target : float in (0, 1)
        Precision to certify.
    delta : float in (0, 1)
        Allowed probability that the certified region's precision is below ``target``.
    prediction_cutoff : float in [0, 1]
        Probability of success at or above which a point is predicted positive.
    order_fraction : float in (0, 1)
        Share of the calibration rows that orders the leaves; the rest tests.
    random_state : int
        Seed of the ordering / testing split of the calibration rows.
    prefit : bool
        As :class:`~graspsim.learn.filtering.PrecisionFilter`'s: False fits clones of the
        classifier and partition on ``fit``'s ``(X, y)`` first.

    Attributes
    ----------
    classifier_, partition_ : the fitted classifier and partition
    classes_ : (2,) array
    leaf_order_ : (n_leaves,) int
        Leaves from the most to the least promising (ordering part).
    leaf_accepted_ : (n_leaves,) bool
        Leaves of the certified region (all False when nothing is certified).
    certified_bound_ : float
        The accepted region's lower bound on the testing part (0.0 when nothing is certified).
    n_tested_ : int
        Candidate regions tested.
    """

    def __init__(self, classifier, partition, target: float = 0.9, delta: float = 0.1,
                 prediction_cutoff: float = 0.5, order_fraction: float = 0.5,
                 random_state: int = 0, prefit: bool = True):
        self.classifier, self.partition, self.prefit = classifier, partition, prefit
        self.target, self.delta = target, delta
        self.prediction_cutoff, self.order_fraction = prediction_cutoff, order_fraction
        self.random_state = random_state

    def _check_params(self) -> None:
        for name in ("target", "delta", "order_fraction"):
            value = getattr(self, name)
            if (not isinstance(value, numbers.Real) or isinstance(value, bool)
                    or not 0.0 < float(value) < 1.0):
                raise ValueError(f"{name} must be a number strictly between 0 and 1, "
                                 f"got {value!r}")
        _check_fraction("prediction_cutoff", self.prediction_cutoff)

    def fit(self, X, y) -> GuaranteedPrecisionFilter:
        """Certify on ``X : (n, d) float`` with ground truth ``y : (n,)`` in ``classes_``."""
        self._check_params()
        X, truth = self._calibration_truth(X, y)
        predicted = self._positive(X)
        leaves = self.partition_.apply(X)
        n_leaves = self.partition_.n_leaves_

        def counts(rows):
            tp = np.bincount(leaves[rows & predicted & truth], minlength=n_leaves)
            n = np.bincount(leaves[rows & predicted], minlength=n_leaves)
            return tp, n

        # the ordering part ranks the leaves; only the testing part's labels test them (ranking
        # on the testing rows themselves, even by a label-free score such as the classifier's
        # confidence, favours leaves whose sampled points sit where success is likely, and
        # certifies the sample instead of the region)
        rng = np.random.default_rng(self.random_state)
        order_rows = np.zeros(len(X), dtype=bool)
        order_rows[rng.permutation(len(X))[: int(round(self.order_fraction * len(X)))]] = True
        test_rows = ~order_rows
        tp_order, n_order = counts(order_rows)
        self.leaf_order_ = rank_leaves(tp_order, n_order)
        tp_test, n_test = counts(test_rows)
        accepted_prefix, bound, tested = fixed_sequence_test(
            self.leaf_order_, tp_test, n_test, self.target, self.delta)
        self.leaf_accepted_ = np.zeros(n_leaves, dtype=bool)
        self.leaf_accepted_[self.leaf_order_[:accepted_prefix]] = True
        self.certified_bound_ = bound
        self.n_tested_ = tested
        return self
