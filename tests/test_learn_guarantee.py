"""The guaranteed precision filter against answers known in closed form, and ``graspsim trust``."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import binom
from sklearn.base import clone
from sklearn.dummy import DummyClassifier

from graspsim.cli import main
from graspsim.learn.filtering import PrecisionFilter
from graspsim.learn.guarantee import (
    GuaranteedPrecisionFilter,
    certification_probability,
    min_predictions,
    precision_lower_bound,
)
from graspsim.learn.kdtree import KDTreePartition
from graspsim.learn.synthetic import make_surrogate_grasps
from graspsim.learn.trust import ideal_coverage


def test_clopper_pearson_lower_bound_in_closed_form():
    # all n correct: the bound solves p ** n = delta
    for n in (5, 22, 100):
        assert precision_lower_bound(n, n, 0.1) == pytest.approx(0.1 ** (1 / n), rel=1e-9)
    # otherwise P(X >= tp | n, bound) = delta
    bound = float(precision_lower_bound(45, 50, 0.1))
    assert binom.sf(44, 50, bound) == pytest.approx(0.1, rel=1e-6)
    assert precision_lower_bound(0, 10, 0.1) == 0.0 and precision_lower_bound(0, 0, 0.1) == 0.0
    # fewest predictions that can certify 0.9 at delta 0.1: 0.9^22 = 0.098 <= 0.1 < 0.9^21
    assert min_predictions(0.9, 0.1) == 22
    assert 0.9 ** 22 <= 0.1 < 0.9 ** 21


def test_certification_probability_in_closed_form_and_by_simulation():
    # 22 predictions certify 0.9 at delta 0.1 only when all are correct: p ** 22
    assert certification_probability(22, 0.95, 0.9, 0.1) == pytest.approx(0.95 ** 22, rel=1e-12)
    assert certification_probability(22, 1.0, 0.9, 0.1) == 1.0
    assert certification_probability(21, 1.0, 0.9, 0.1) == 0.0  # even 21 of 21: bound 0.896
    # the chance that the same Clopper-Pearson bound reaches the target, by simulation
    rng = np.random.default_rng(0)
    for n, p in ((64, 0.935), (130, 0.95), (40, 0.85)):
        correct = rng.binomial(n, p, 20_000)
        simulated = float(np.mean(precision_lower_bound(correct, np.full_like(correct, n), 0.1)
                                  >= 0.9))
        assert certification_probability(n, p, 0.9, 0.1) == pytest.approx(simulated, abs=0.012)
    # the thesis dataset's region (37% at 0.937) on a 174-row calibration third: certified in
    # about a third of the calibrations; on three times the rows in most of them
    thesis = {"coverage": 0.37, "precision": 0.937, "target": 0.9}
    small, large = ideal_coverage(thesis, 174, 0.1), ideal_coverage(thesis, 522, 0.1)
    assert 0.05 < small < 0.37 / 2 < large < 0.37
    assert ideal_coverage({**thesis, "precision": None}, 174, 0.1) is None


def _always_success(X):
    """A fitted classifier that predicts success everywhere (probability 1)."""
    return DummyClassifier(strategy="constant", constant=1).fit(X[:2], [0, 1])


def _table(rng, n, p_of_x):
    X = rng.uniform(0.0, 1.0, (n, 2))
    return X, (rng.uniform(size=n) < p_of_x(X)).astype(int)


def test_no_region_is_certified_where_every_region_is_below_target():
    """Truth 0.88 everywhere: every region's precision is 0.88 < 0.9, so any certified region is
    a violation; the guaranteed filter may certify one in at most delta of the calibrations,
    the thesis' point-estimate filter accepts leaves in most of them."""
    rng = np.random.default_rng(0)
    runs, certified, thesis_accepts = 200, 0, 0
    for _ in range(runs):
        X_train = rng.uniform(0.0, 1.0, (150, 2))
        clf, tree = _always_success(X_train), KDTreePartition(bin_size=30).fit(X_train)
        X_cal, y_cal = _table(rng, 300, lambda X: np.full(len(X), 0.88))
        g = GuaranteedPrecisionFilter(clf, tree, target=0.9, delta=0.1).fit(X_cal, y_cal)
        certified += bool(g.leaf_accepted_.any())
        t = PrecisionFilter(clf, tree, precision_cutoff=0.9,
                            undefined_precision="abstain").fit(X_cal, y_cal)
        thesis_accepts += bool(t.leaf_accepted_.any())
    se = math.sqrt(0.1 * 0.9 / runs)
    assert certified / runs <= 0.1 + 2 * se, certified
    assert thesis_accepts / runs > 0.9


def test_the_trusted_half_is_certified_and_the_guarantee_holds():
    """Truth 0.97 where x0 < 0.5, 0.6 elsewhere: the true precision of a certified region is its
    area-weighted truth, computed on a large fresh sample; below 0.9 in at most delta of the
    calibrations, while most of the trusted half is certified."""
    def p_of_x(X):
        return np.where(X[:, 0] < 0.5, 0.97, 0.6)

    rng = np.random.default_rng(1)
    fresh = rng.uniform(0.0, 1.0, (200_000, 2))
    runs, violations, covered = 40, 0, []
    for _ in range(runs):
        X_train = rng.uniform(0.0, 1.0, (300, 2))
        clf, tree = _always_success(X_train), KDTreePartition(bin_size=30).fit(X_train)
        X_cal, y_cal = _table(rng, 1500, p_of_x)
        g = GuaranteedPrecisionFilter(clf, tree, target=0.9, delta=0.1).fit(X_cal, y_cal)
        accepted = g.accept(fresh)
        if accepted.any():
            violations += p_of_x(fresh[accepted]).mean() < 0.9
        covered.append(accepted[fresh[:, 0] < 0.5].mean())
    assert violations / runs <= 0.1 + 2 * math.sqrt(0.1 * 0.9 / runs)
    assert np.mean(covered) > 0.5


def test_estimator_contract():
    X = np.random.default_rng(2).uniform(size=(100, 2))
    clf, tree = _always_success(X), KDTreePartition(bin_size=20).fit(X)
    g = GuaranteedPrecisionFilter(clf, tree, target=0.8, delta=0.2)
    again = clone(g).set_params(classifier=clf, partition=tree)  # clone unfits the inner models
    assert again.get_params()["target"] == 0.8 and again.fit(X, np.ones(100, int)) is again
    labels, accept = g.fit(X, np.ones(100, int)).predict_selective(X)
    assert labels.shape == accept.shape == (100,) and accept.all()  # 50 of 50 tested correct
    assert g.certified_bound_ == pytest.approx(0.2 ** (1 / 50))  # half the rows order, half test
    with pytest.raises(ValueError, match="target must be a number strictly between 0 and 1"):
        GuaranteedPrecisionFilter(clf, tree, target=1.0).fit(X, np.ones(100, int))
    with pytest.raises(ValueError, match=r"ground truth labels \['yes'\] are not among"):
        g.fit(X, np.array(["yes"] * 100))


class _TrueRate(DummyClassifier):
    """A fitted classifier that returns the true success rate of each point."""

    def __init__(self, rate=None):
        self.rate = rate

    def fit(self, X, y):
        self.classes_ = np.array([0, 1])
        return self

    def predict_proba(self, X):
        p = self.rate(np.asarray(X))
        return np.stack([1.0 - p, p], axis=1)


def test_ranking_by_the_testing_rows_own_scores_would_certify_the_sample():
    """A fine checkerboard of success rates 1.0 and 0.76: every leaf's true precision is 0.88 <
    0.9, and a classifier that knows the rate point by point. Ranking leaves by its confidence on
    the testing rows would pick the leaves whose points fell on the 1.0 squares and certify them;
    the held-out ordering part cannot, so regions are certified in at most delta of the runs."""
    def rate(X):
        return np.where((np.floor(X[:, 0] * 40) + np.floor(X[:, 1] * 40)) % 2 == 0, 1.0, 0.76)

    rng = np.random.default_rng(4)
    runs, certified = 150, 0
    for _ in range(runs):
        X_train = rng.uniform(size=(200, 2))
        tree = KDTreePartition(bin_size=10).fit(X_train)
        clf = _TrueRate(rate).fit(X_train, None)
        X_cal, y_cal = _table(rng, 300, rate)
        certified += GuaranteedPrecisionFilter(clf, tree).fit(X_cal, y_cal).leaf_accepted_.any()
    assert certified / runs <= 0.1 + 2 * math.sqrt(0.1 * 0.9 / runs)


def test_cli_trust_json_and_refusals(tmp_path, capsys):
    path = tmp_path / "grasps.parquet"
    pq.write_table(make_surrogate_grasps(240, seed=3).to_arrow(), path)
    assert main(["trust", str(path), "--splits", "3", "--out", str(tmp_path / "t"),
                 "--json"]) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    assert {r["method"] for r in results} == {"none", "thesis", "thesis_abstain", "guaranteed",
                                              "ltt"}
    assert len(results) == 15 and all(r["n_splits"] == 3 for r in results)
    for r in results:
        assert 0.0 <= r["coverage"] <= 1.0 and r["threshold"] == 30.0
        assert r["direction"] == "lower" and r["target"] == 0.9 and r["delta"] == 0.1
        if r["violation_rate"] is not None:  # empty splits count as kept promises
            assert r["violations_per_split"] == pytest.approx(
                r["violation_rate"] * (r["n_splits"] - r["empty_splits"]) / r["n_splits"])
    none = [r for r in results if r["method"] == "none"]
    assert all(r["empty_splits"] == 0 for r in none)
    # the guaranteed methods carry the yardstick of what the calibration third allows
    assert all(("ideal_coverage" in r) == (r["method"] in ("guaranteed", "ltt")) for r in results)
    assert all(0.0 <= r["ideal_coverage"] <= 1.0 for r in results if "ideal_coverage" in r)
    saved = json.loads((tmp_path / "t" / "trust.json").read_text())["results"]
    assert saved == results and (tmp_path / "t" / "trust.md").is_file()
    assert main(["trust", str(path), "--splits", "2", "--surrogate", "epsilon",
                 "--threshold", "0.5", "--higher-is-success", "--json"]) == 0
    flipped = json.loads(capsys.readouterr().out)["results"]
    assert {r["direction"] for r in flipped} == {"higher"}
    # a documented surrogate brings its own direction and threshold (epsilon: > 0)
    assert main(["trust", str(path), "--splits", "2", "--surrogate", "epsilon", "--json"]) == 0
    documented = json.loads(capsys.readouterr().out)["results"]
    assert {(r["direction"], r["threshold"]) for r in documented} == {("higher", 0.0)}
    with pytest.raises(SystemExit):
        main(["trust", str(path), "--target", "1.5"])
    assert "expected a number in (0, 1)" in capsys.readouterr().err
    assert main(["trust", str(path), "--surrogate", "nonesuch"]) == 2
    assert "'nonesuch' has no documented threshold" in capsys.readouterr().err
    assert main(["trust", str(path), "--surrogate", "nonesuch", "--threshold", "1"]) == 2
    assert "missing column(s) ['nonesuch']" in capsys.readouterr().err


def test_documented_surrogates_and_their_overrides():
    from graspsim.errors import ConfigError
    from graspsim.learn.surrogates import SURROGATES, surrogate
    from graspsim.schema import ENERGY_COLUMNS

    assert set(SURROGATES) == {*ENERGY_COLUMNS, "epsilon", "wrench_volume", "nominal_held"}
    assert (SURROGATES["nominal_held"].threshold, SURROGATES["nominal_held"].higher_is_success) \
        == (0.5, True)  # the unperturbed trial held: 1, else 0
    assert surrogate("energy_contact") == SURROGATES["energy_contact"]
    assert (surrogate("energy_contact").threshold, surrogate("epsilon").higher_is_success) == (
        30.0, True)
    given = surrogate("energy_contact", threshold=20.0)
    assert (given.threshold, given.higher_is_success, given.meaning) == (20.0, False, "given")
    with pytest.raises(ConfigError, match="has no documented threshold.*pass --threshold"):
        surrogate("my_score")
    assert surrogate("my_score", 0.5, True).higher_is_success
