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
    min_predictions,
    precision_lower_bound,
)
from graspsim.learn.kdtree import KDTreePartition
from graspsim.learn.synthetic import make_surrogate_grasps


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
        clf, tree = _always_success(X_train), KDTreePartition(max_points=30).fit(X_train)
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
        clf, tree = _always_success(X_train), KDTreePartition(max_points=30).fit(X_train)
        X_cal, y_cal = _table(rng, 1500, p_of_x)
        g = GuaranteedPrecisionFilter(clf, tree, target=0.9, delta=0.1,
                                      order="calibration").fit(X_cal, y_cal)
        accepted = g.accept(fresh)
        if accepted.any():
            violations += p_of_x(fresh[accepted]).mean() < 0.9
        covered.append(accepted[fresh[:, 0] < 0.5].mean())
    assert violations / runs <= 0.1 + 2 * math.sqrt(0.1 * 0.9 / runs)
    assert np.mean(covered) > 0.5


def test_estimator_contract():
    X = np.random.default_rng(2).uniform(size=(100, 2))
    clf, tree = _always_success(X), KDTreePartition(max_points=20).fit(X)
    g = GuaranteedPrecisionFilter(clf, tree, target=0.8, delta=0.2)
    assert clone(g).get_params()["target"] == 0.8
    labels, accept = g.fit(X, np.ones(100, int)).predict_selective(X)
    assert labels.shape == accept.shape == (100,) and accept.all()  # 100 of 100 correct
    assert g.certified_bound_ == pytest.approx(0.2 ** (1 / 100))
    with pytest.raises(ValueError, match="target must be a number strictly between 0 and 1"):
        GuaranteedPrecisionFilter(clf, tree, target=1.0).fit(X, np.ones(100, int))
    with pytest.raises(ValueError, match="order must be one of"):
        GuaranteedPrecisionFilter(clf, tree, order="best").fit(X, np.ones(100, int))


def test_cli_trust_json_and_refusals(tmp_path, capsys):
    path = tmp_path / "grasps.parquet"
    pq.write_table(make_surrogate_grasps(240, seed=3).to_arrow(), path)
    assert main(["trust", str(path), "--splits", "3", "--out", str(tmp_path / "t"),
                 "--json"]) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    assert {r["method"] for r in results} == {"none", "thesis", "thesis_abstain", "guaranteed"}
    assert len(results) == 12 and all(r["n_splits"] == 3 for r in results)
    for r in results:
        assert 0.0 <= r["coverage"] <= 1.0 and r["threshold"] == 30.0
        assert r["direction"] == "lower" and r["target"] == 0.9 and r["delta"] == 0.1
        if r["violation_rate"] is not None:  # empty splits count as kept promises
            assert r["violations_per_split"] == pytest.approx(
                r["violation_rate"] * (r["n_splits"] - r["empty_splits"]) / r["n_splits"])
    none = [r for r in results if r["method"] == "none"]
    assert all(r["empty_splits"] == 0 for r in none)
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

    assert set(SURROGATES) == {*ENERGY_COLUMNS, "epsilon", "wrench_volume"}
    assert surrogate("energy_contact") == SURROGATES["energy_contact"]
    assert (surrogate("energy_contact").threshold, surrogate("epsilon").higher_is_success) == (
        30.0, True)
    given = surrogate("energy_contact", threshold=20.0)
    assert (given.threshold, given.higher_is_success, given.meaning) == (20.0, False, "given")
    with pytest.raises(ConfigError, match="has no documented threshold.*pass --threshold"):
        surrogate("my_score")
    assert surrogate("my_score", 0.5, True).higher_is_success
