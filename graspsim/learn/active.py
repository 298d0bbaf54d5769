"""Where to test next: spend ground-truth tests where they enlarge the certified region.

Every grasp of a *pool* has features and a cheap surrogate label; the ground truth (shake trials,
or physical tests) is expensive and a ``budget`` of tests is to be spent. A classifier trained on
the surrogate labels of the whole pool predicts success, a kd-tree partitions the pool, and, as
in :class:`~graspsim.learn.guarantee.GuaranteedPrecisionFilter`, the certified region is a
prefix of a ranking of the leaves whose pooled precision (true successes among the predicted
successes it accepts) has a one-sided Clopper-Pearson lower bound >= ``target`` at level
``delta``. The pool is split once, seeded and without looking at any label, into an exploration
part and a certification part (``certify_fraction`` of it), so that exploration never uses up
the grasps certification draws from. :class:`TestPlanner` chooses the grasps to test in two
stages:

1. **Exploration** (the first ``1 - certify_fraction`` of the budget, in batches of
   ``batch_size``, from the exploration part). Its tests only *rank* the leaves, so they may
   be chosen any way at all:
   ``"active"`` tests predicted successes in the leaves whose membership of the region is most
   uncertain, weighted by the coverage they hold: leaf ``l`` scores ``w_l q_l (1 - q_l)``, where
   ``w_l`` is its number of predicted successes in the pool and ``q_l = P(p_l >= target)`` under
   a Beta(1 + TP, 1 + FP) posterior of its precision (a point chosen in a batch counts as an
   expected half-observation, so a batch spreads over leaves). The leaf scores are recomputed
   after each batch; within a leaf the grasp is drawn uniformly.
2. **Certification** (the rest of the budget, drawn at once and handed out in batches). The
   leaves are ranked by the exploration tests: by the smoothed precision of their counts, as
   the guaranteed filter ranks them, or, given the pool's ``features``, by
   ``(TP + s m) / (n + s)``, where ``m`` is the mean success probability that a logistic
   regression of the exploration tests' truth on the features gives the leaf's predicted
   successes and ``s = prior_strength`` (10 pseudo-tests): the model carries what the tested
   leaves say to the leaves no test reached. ``"active"`` then picks the candidate region
   ``S_K`` (a prefix) that maximises the expected certified coverage ``W_K P(pass_K)`` under
   the exploration estimate of its pooled precision, and draws the certification tests *at
   random inside it* (from the certification part): a leaf with probability proportional to
   its predicted successes ``w_l`` (the pool's label-free estimate of the region's make-up),
   then a grasp uniformly among that leaf's untested predicted successes. The baselines draw
   theirs first and then pick ``S_K`` the same way, from the tests they drew. The
   fixed-sequence test of the guaranteed filter runs on these tests over the prefixes of
   ``S_K``, starting at the smallest prefix that holds ``start_fraction`` (70%) of ``S_K``'s
   certification tests: a prefix of a few leaves holds too few tests for its bound to pass
   (22 of 22 are needed for 0.9 at delta 0.1), and its one miss would end the sequence before
   the region is pooled. Tests that ``S_K`` has no room for stay unspent (reported).

Why the certificate holds: the certification tests are chosen without looking at any
certification label, and they are (approximately, see below) a random sample of the region's
predicted successes, which is what the Clopper-Pearson bound assumes; a uniform sample of
``S_K`` restricted to one of its prefixes is a uniform sample of that prefix, so the nested
tests stay valid. The exploration tests, which are *not* a random sample, never enter a bound:
this is the "certify on a randomly drawn part" design, with the random part drawn inside the
region the chosen part found. Assumptions: the pool is a random sample of the grasps the
certificate speaks for (its leaf shares stand for theirs); the ranking, the candidate region
and the starting prefix use the exploration tests and the *number* of certification tests per
leaf, never a certification outcome, so they are label-free choices of the hypotheses that
the test then checks; a leaf whose untested grasps run out
during the draw drops out and the others are renormalised (an approximation when the region is
small against the certification budget).

Baselines, with the same budget, the same two stages and the same certification:
``"random"`` draws every test uniformly from the untested pool; ``"random_positive"`` draws
uniformly from the untested predicted successes (the obvious improvement a user makes by hand).
"""

from __future__ import annotations

import dataclasses
import numbers

import numpy as np
from scipy.stats import beta, binom

from graspsim.learn.guarantee import (
    fixed_sequence_test,
    min_predictions,
    precision_lower_bound,
    rank_leaves,
)
from graspsim.learn.kdtree import KDTreePartition

STRATEGIES: tuple[str, ...] = ("active", "random", "random_positive")
#: Pseudo-tests of the features model's prior in a leaf's ranking score (0: counts only).
PRIOR_STRENGTH = 10.0
#: Fewest exploration tests (of predicted successes) the features model is fitted on.
MIN_PRIOR_TESTS = 10
#: The fixed-sequence test starts at the smallest prefix of the candidate region holding this
#: share of the region's certification tests.
START_FRACTION = 0.7
ROLES: tuple[str, ...] = ("explore", "certify")


@dataclasses.dataclass(frozen=True)
class Certificate:
    """The region a planner's tests certify: ``leaf_accepted`` (n_leaves,) bool, its lower
    bound (0.0 when nothing is certified), the leaf ranking and the candidate prefix length."""

    leaf_accepted: np.ndarray
    bound: float
    leaf_order: np.ndarray
    candidate_leaves: int

    def accept(self, leaves, predicted) -> np.ndarray:
        """Accepted as trusted successes: predicted success in a certified leaf, (n,) bool."""
        return np.asarray(predicted, dtype=bool) & self.leaf_accepted[np.asarray(leaves)]


def passing_count(n: int, target: float, delta: float) -> int:
    """Fewest true successes among ``n`` tested predicted successes whose bound reaches
    ``target`` (``n + 1`` when none does)."""
    if n < min_predictions(target, delta):
        return n + 1
    ks = np.arange(n + 1)
    ok = precision_lower_bound(ks, np.full(n + 1, n), delta) >= target
    return int(ks[ok][0]) if ok.any() else n + 1


class TestPlanner:
    """Chooses the next grasps of a pool to test (see the module docstring).

    Parameters
    ----------
    leaves : (n,) int
        kd-tree leaf of each pool grasp.
    predicted : (n,) bool
        The classifier (trained on the surrogate) predicts success.
    budget : int
        Tests to spend.
    n_leaves : int, default ``leaves.max() + 1``
    target, delta : float in (0, 1)
    batch_size : int
        Tests per batch (exploration recomputes its leaf scores after each).
    certify_fraction : float in (0, 1)
        Share of the budget kept for certification, and share of the pool (a seeded,
        label-free split, ``certify_part``) that certification draws from; exploration draws
        from the rest, so it never uses up the grasps certification needs.
    strategy : one of :data:`STRATEGIES`
    random_state : int or sequence of int
    features : (n, d) float, optional
        The pool's features, for the ranking's logistic-regression prior (without them the
        ranking uses the counts alone).
    prior_strength : float >= 0
        Pseudo-tests of that prior in a leaf's score (:data:`PRIOR_STRENGTH`; 0: counts only).
    start_fraction : float in [0, 1]
        Share of the candidate region's certification tests the first tested prefix holds
        (:data:`START_FRACTION`; 0: the first prefix with enough tests, as the guaranteed
        filter does).
    """

    __test__ = False  # not a pytest class, despite its name

    def __init__(self, leaves, predicted, *, budget: int, n_leaves: int | None = None,
                 target: float = 0.9, delta: float = 0.1, batch_size: int = 50,
                 certify_fraction: float = 0.5, strategy: str = "active", random_state=0,
                 features=None, prior_strength: float = PRIOR_STRENGTH,
                 start_fraction: float = START_FRACTION):
        self.leaves = np.asarray(leaves, dtype=np.intp)
        self.predicted = np.asarray(predicted, dtype=bool)
        if self.leaves.ndim != 1 or self.leaves.shape != self.predicted.shape:
            raise ValueError("leaves and predicted must be 1-D arrays of one length")
        self.features = None if features is None else np.asarray(features, dtype=np.float64)
        if self.features is not None and (self.features.ndim != 2
                                          or len(self.features) != len(self.leaves)):
            raise ValueError("features must be (n, d), one row per pool grasp")
        if not isinstance(prior_strength, numbers.Real) or prior_strength < 0:
            raise ValueError(f"prior_strength must be a number >= 0, got {prior_strength!r}")
        if not isinstance(start_fraction, numbers.Real) or not 0.0 <= start_fraction <= 1.0:
            raise ValueError(f"start_fraction must be a number in [0, 1], got {start_fraction!r}")
        self.prior_strength, self.start_fraction = float(prior_strength), float(start_fraction)
        self.n_leaves = int(self.leaves.max()) + 1 if n_leaves is None else int(n_leaves)
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy {strategy!r}; choose from {list(STRATEGIES)}")
        for name, value in (("target", target), ("delta", delta),
                            ("certify_fraction", certify_fraction)):
            if not isinstance(value, numbers.Real) or not 0.0 < float(value) < 1.0:
                raise ValueError(f"{name} must be a number strictly between 0 and 1, "
                                 f"got {value!r}")
        for name, value in (("budget", budget), ("batch_size", batch_size)):
            if not isinstance(value, numbers.Integral) or value < 1:
                raise ValueError(f"{name} must be a whole number >= 1, got {value!r}")
        self.budget, self.batch_size, self.strategy = int(budget), int(batch_size), strategy
        self.target, self.delta = float(target), float(delta)
        self.n_certify = int(round(certify_fraction * self.budget))
        self.n_explore = self.budget - self.n_certify
        self.rng = np.random.default_rng(random_state)
        self.weight = np.bincount(self.leaves[self.predicted], minlength=self.n_leaves)
        # a label-free, seeded split of the pool: exploration never uses up the grasps that
        # certification draws from, and those stay a random part of the pool
        self.certify_part = np.zeros(len(self.leaves), dtype=bool)
        self.certify_part[self.rng.permutation(len(self.leaves))[
            : int(round(certify_fraction * len(self.leaves)))]] = True
        self.truth = np.full(len(self.leaves), -1, dtype=np.int8)  # -1 untested, else 0/1
        self.role = np.full(len(self.leaves), "", dtype=object)
        self._certify_queue: np.ndarray | None = None  # drawn once exploration ends
        self._order: np.ndarray | None = None  # the leaf ranking fixed at that moment
        self._handed = 0
        self.candidate_leaves = 0  # leaves certification may accept (0 before it is drawn)

    # -- the loop -----------------------------------------------------------------------------

    @property
    def tested(self) -> np.ndarray:
        return self.truth >= 0

    def next_batch(self) -> tuple[np.ndarray, str]:
        """``(pool indices, role)`` of the next batch; an empty array when the plan is done.
        Exploration batches need :meth:`record` before the next one is asked for."""
        if self._certify_queue is None:
            explored = int((self.role == "explore").sum())
            if explored < self.n_explore:
                if ((self.role == "explore") & ~self.tested).any():
                    raise RuntimeError("record the last exploration batch before asking for more")
                picks = self._explore(min(self.batch_size, self.n_explore - explored))
                if len(picks):
                    self.role[picks] = "explore"
                    return picks, "explore"
            self._certify_queue = self._certification_draw()
            self.role[self._certify_queue] = "certify"
        batch = self._certify_queue[self._handed:self._handed + self.batch_size]
        self._handed += len(batch)
        return batch, "certify"

    def record(self, indices, truth) -> None:
        """Ground truth (bool) of tested pool grasps ``indices``."""
        indices = np.asarray(indices, dtype=np.intp)
        truth = np.asarray(truth, dtype=bool)
        if indices.shape != truth.shape:
            raise ValueError("one truth value per index")
        if (self.role[indices] == "").any():
            raise ValueError("a recorded grasp was not proposed by this planner")
        self.truth[indices] = truth.astype(np.int8)

    def run(self, truth_of) -> Certificate:
        """Run the plan to its end with ``truth_of(indices) -> (m,) bool`` and certify."""
        while True:
            batch, _ = self.next_batch()
            if not len(batch):
                return self.certify()
            self.record(batch, truth_of(batch))

    @property
    def spent(self) -> int:
        return int(self.tested.sum())

    # -- counts, ranking and the certificate --------------------------------------------------

    def _counts(self, role: str) -> tuple[np.ndarray, np.ndarray]:
        rows = self.tested & (self.role == role) & self.predicted
        tp = np.bincount(self.leaves[rows & (self.truth == 1)], minlength=self.n_leaves)
        n = np.bincount(self.leaves[rows], minlength=self.n_leaves)
        return tp, n

    def ranking(self) -> np.ndarray:
        """Leaves, most promising first, by the exploration tests: each leaf's precision
        estimate ``(TP + s m) / (n + s)``, where ``m`` is the mean probability of success that a
        logistic regression of the exploration tests' truth on the features gives the leaf's
        predicted successes and ``s`` is ``prior_strength`` (without features, or before the
        tests hold both outcomes, the smoothed precision of the counts alone)."""
        tp, n = self._counts("explore")
        prior = self._feature_prior()
        if prior is None:
            return rank_leaves(tp, n)
        return rank_leaves(tp, n, prior, self.prior_strength)

    def _feature_prior(self) -> np.ndarray | None:
        """Per leaf, the mean predicted probability of success of its predicted successes from
        a logistic regression of the exploration tests' truth on the features; None when there
        are no features, no prior weight or too few tests of both outcomes."""
        rows = self.tested & (self.role == "explore") & self.predicted
        if self.features is None or self.prior_strength == 0:
            return None
        y = self.truth[rows]
        if rows.sum() < MIN_PRIOR_TESTS or y.min() == y.max():
            return None
        from threadpoolctl import threadpool_limits

        from graspsim.learn.classifiers import GlobalLogisticRegression

        with threadpool_limits(limits=1):  # as every fit here: a resumed plan replays it exactly
            model = GlobalLogisticRegression().fit(self.features[rows], y)
            probability = model.predict_proba(self.features[self.predicted])[:, 1]
        leaves = self.leaves[self.predicted]
        total = np.bincount(leaves, weights=probability, minlength=self.n_leaves)
        return total / np.maximum(self.weight, 1)

    def certify(self) -> Certificate:
        """The certified region from the certification tests recorded so far."""
        order = self.ranking() if self._order is None else self._order
        tp, n = self._counts("certify")
        cum_n = np.cumsum(n[order[:self.candidate_leaves]])
        start = 1
        if len(cum_n) and cum_n[-1] > 0:  # label-free: counts of tests, not their outcomes
            start = int(np.searchsorted(cum_n, self.start_fraction * cum_n[-1] - 1e-9)) + 1
        prefix, bound, _ = fixed_sequence_test(order, tp, n, self.target, self.delta,
                                               max_prefix=self.candidate_leaves, start=start)
        accepted = np.zeros(self.n_leaves, dtype=bool)
        accepted[order[:prefix]] = True
        return Certificate(accepted, bound, order, self.candidate_leaves)

    # -- choosing ---------------------------------------------------------------------------

    def _free(self, role: str) -> np.ndarray:
        """Untested grasps of the part of the pool that ``role`` draws from, (n,) bool."""
        return (self.role == "") & (self.certify_part == (role == "certify"))

    def _untested(self, role: str, positives_only: bool) -> np.ndarray:
        free = self._free(role)
        return np.flatnonzero(free & self.predicted if positives_only else free)

    def _explore(self, size: int) -> np.ndarray:
        if self.strategy != "active":
            return self._uniform(size, "explore", self.strategy == "random_positive")
        tp, n = (c.astype(np.float64) for c in self._counts("explore"))
        left = np.bincount(self.leaves[self._untested("explore", True)], minlength=self.n_leaves)
        picks = []
        for _ in range(size):
            q = beta.sf(self.target, tp + 1.0, n - tp + 1.0)
            score = np.where(left > 0, self.weight * q * (1.0 - q), -1.0)
            if score.max() < 0:
                break
            leaf = int(self.rng.choice(np.flatnonzero(score == score.max())))
            picks.append(self._draw_in_leaf(leaf, picks, "explore"))
            left[leaf] -= 1
            tp[leaf] += 0.5 * (tp[leaf] + 1.0) / (n[leaf] + 2.0)  # an expected half-observation
            n[leaf] += 0.5
        return np.asarray(picks, dtype=np.intp)

    def _draw_in_leaf(self, leaf: int, taken, role: str) -> int:
        rows = np.setdiff1d(np.flatnonzero(self._free(role) & self.predicted
                                           & (self.leaves == leaf)), taken)
        return int(self.rng.choice(rows))

    def _uniform(self, size: int, role: str, positives_only: bool) -> np.ndarray:
        rows = self._untested(role, positives_only)
        return self.rng.permutation(rows)[:size].astype(np.intp)

    def _certification_draw(self) -> np.ndarray:
        self._order = self.ranking()
        if self.strategy != "active":
            picks = self._uniform(self.n_certify, "certify", self.strategy == "random_positive")
            drawn = np.bincount(self.leaves[picks[self.predicted[picks]]],
                                minlength=self.n_leaves)
            self.candidate_leaves = self._candidate_prefix(self._order, drawn)
            return picks
        self.candidate_leaves = self._candidate_prefix(self._order)
        region = self._order[:self.candidate_leaves]
        left = np.bincount(self.leaves[self._untested("certify", True)],
                           minlength=self.n_leaves)
        picks: list[int] = []
        while len(picks) < self.n_certify:
            open_leaves = region[left[region] > 0]
            if not len(open_leaves):
                break  # the region has no untested grasp left: the rest stays unspent
            p = self.weight[open_leaves] / self.weight[open_leaves].sum()
            leaf = int(self.rng.choice(open_leaves, p=p))
            picks.append(self._draw_in_leaf(leaf, picks, "certify"))
            left[leaf] -= 1
        return np.asarray(picks, dtype=np.intp)

    def _candidate_prefix(self, order: np.ndarray, drawn: np.ndarray | None = None) -> int:
        """Prefix length maximising the expected certified coverage ``W_K P(pass_K)``, with
        ``P(pass_K)`` from the exploration estimate of the prefix's pooled precision and its
        certification tests: ``drawn`` per leaf when they are drawn already (the random
        strategies), else as many as the prefix has room for (active draws inside it)."""
        tp, n = self._counts("explore")
        cum_w = np.cumsum(self.weight[order])
        cum_p = (np.cumsum(tp[order]) + 1.0) / (np.cumsum(n[order]) + 2.0)
        if drawn is None:
            left = np.bincount(self.leaves[self._untested("certify", True)],
                               minlength=self.n_leaves)
            cum_draws = np.minimum(self.n_certify, np.cumsum(left[order]))
        else:
            cum_draws = np.cumsum(drawn[order])
        best, best_value = 1, -1.0
        for k in range(len(order)):
            draws = int(cum_draws[k])
            need = passing_count(draws, self.target, self.delta)
            value = cum_w[k] * (binom.sf(need - 1, draws, cum_p[k]) if need <= draws else 0.0)
            if value > best_value + 1e-12:
                best, best_value = k + 1, value
        return best


def pool_planner(features, surrogate_values, *, threshold: float, higher_is_success: bool,
                 budget: int, classifier: str = "local_lr", bin_size: int = 30,
                 prediction_cutoff: float = 0.5, random_state=0, **planner) -> TestPlanner:
    """A :class:`TestPlanner` for a pool known only by its features and surrogate values, as
    ``graspsim generate`` with ``[plan] tests`` and the replay build it: the classifier is
    trained on the whole pool's surrogate labels (success is ``value < threshold``, or ``>``
    with ``higher_is_success``), the kd-tree of ``bin_size`` points per leaf on its features.
    ``planner`` holds TestPlanner's other keywords (target, delta, batch_size, ...).

    ``random_state`` (an int or a sequence of ints) seeds the planner, and the classifier
    through an int drawn from it. Raises ValueError when the pool's surrogate labels have one
    class (nothing to learn).
    """
    from threadpoolctl import threadpool_limits

    from graspsim.learn.classifiers import make_classifier

    X = np.asarray(features, dtype=np.float64)
    values = np.asarray(surrogate_values, dtype=np.float64)
    y = (values > threshold) if higher_is_success else (values < threshold)
    if y.all() or not y.any():
        word = "success" if y.all() else "failure"
        raise ValueError(f"every one of the {len(y)} pool grasps is a surrogate {word} "
                         f"(threshold {threshold:g}): there is nothing to learn where to test; "
                         "sample more grasps or choose another surrogate or threshold")
    seed = int(np.random.SeedSequence(random_state).generate_state(1)[0])  # sklearn takes an int
    with threadpool_limits(limits=1):
        model = make_classifier(classifier, bin_size=bin_size, random_state=seed)
        model.fit(X, y.astype(np.int64))
        predicted = model.predict_proba(X)[:, 1] >= prediction_cutoff
    partition = KDTreePartition(bin_size=bin_size).fit(X)
    return TestPlanner(partition.apply(X), predicted, budget=budget,
                       n_leaves=partition.n_leaves_, random_state=random_state, features=X,
                       **planner)
