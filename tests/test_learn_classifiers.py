"""The three classifiers: scikit-learn's estimator checks, and that each is what the thesis says."""

import warnings
from pathlib import Path

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.decomposition import PCA
from sklearn.linear_model import LogisticRegression
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from graspsim.learn import (
    GlobalGPClassifier,
    GlobalLogisticRegression,
    GuaranteedPrecisionFilter,
    KDTreePartition,
    LocalLogisticRegression,
    PrecisionFilter,
    make_classifier,
    make_surrogate_grasps,
    surrogate_labels,
    surrogate_trusted,
)


@pytest.fixture(autouse=True)
def single_threaded_blas():
    # The experiment runs BLAS single-threaded per split; on these tiny matrices a threaded BLAS
    # is several times slower, so the tests do the same.
    with threadpool_limits(limits=1):
        yield


# The GP's checks run with fixed kernel hyperparameters (optimizer=None): the checks are about the
# estimator contract, and optimising on every check's data would take most of the test budget.
# The optimised GP is tested below.
@parametrize_with_checks(
    [
        GlobalGPClassifier(optimizer=None),
        GlobalLogisticRegression(),
        LocalLogisticRegression(bin_size=30),
        KDTreePartition(bin_size=10),
        PrecisionFilter(GlobalLogisticRegression(), KDTreePartition(bin_size=10),
                        precision_cutoff=0.5, prefit=False),
        GuaranteedPrecisionFilter(GlobalLogisticRegression(), KDTreePartition(bin_size=10),
                                  prefit=False),
    ]
)
def test_scikit_learn_estimator_checks(estimator, check):
    check(estimator)


@pytest.fixture(scope="module")
def train():
    grasps = make_surrogate_grasps(174, 11, seed=5)
    return grasps.features, surrogate_labels(grasps.energy, 30.0)


def test_global_gp_standardises_projects_to_two_components_and_fits_its_kernel(train):
    X, y = train
    gp = GlobalGPClassifier().fit(X, y)
    assert gp.pipeline_["pca"].n_components_ == 2
    initial = gp.pipeline_["gp"].kernel.theta
    assert not np.allclose(gp.pipeline_["gp"].kernel_.theta, initial)  # hyperparameters fitted
    # Its probabilities are a GP's on the first two principal components of standardised data.
    Z = PCA(n_components=2).fit_transform(StandardScaler().fit_transform(X))
    np.testing.assert_allclose(gp.pipeline_[:2].transform(X), Z, atol=1e-8)
    p = gp.predict_proba(X)
    assert p.shape == (len(X), 2) and np.allclose(p.sum(axis=1), 1)
    # Where the synthetic surrogate is consistent (not random) the GP reproduces it.
    trusted = surrogate_trusted(X)
    assert np.mean(gp.predict(X)[trusted] == y[trusted]) > 0.85


def test_global_lr_is_ridge_logistic_regression_on_standardised_features(train):
    X, y = train
    model = GlobalLogisticRegression(C=0.5).fit(X, y)
    Z = StandardScaler().fit_transform(X)
    reference = LogisticRegression(C=0.5, max_iter=1000).fit(Z, y)  # default: L2 penalty
    np.testing.assert_allclose(model.pipeline_["ridge"].coef_, reference.coef_, rtol=1e-5)
    np.testing.assert_allclose(model.predict_proba(X), reference.predict_proba(Z), atol=1e-7)


def test_local_lr_fits_one_ridge_regression_per_leaf(train):
    X, y = train
    model = LocalLogisticRegression(bin_size=30, C=1.0).fit(X, y)
    tree = KDTreePartition(bin_size=30).fit(X)
    assert [r.tolist() for r in model.partition_.leaf_indices_] == [
        r.tolist() for r in tree.leaf_indices_
    ]
    Z = StandardScaler().fit_transform(X)
    p = model.predict_proba(X)[:, 1]
    n_two_class = 0
    for rows in tree.leaf_indices_:
        k, m = int(y[rows].sum()), len(rows)
        if 0 < k < m:
            n_two_class += 1
            reference = LogisticRegression(C=1.0, max_iter=1000).fit(Z[rows], y[rows])
            np.testing.assert_allclose(p[rows], reference.predict_proba(Z[rows])[:, 1], atol=1e-6)
        else:  # one class: Laplace-smoothed frequency of the positive class
            np.testing.assert_allclose(p[rows], (k + 1) / (m + 2))
    assert n_two_class >= 1


def test_local_lr_one_class_leaf_predicts_the_smoothed_frequency():
    # Two well-separated clusters, each all one class: every leaf holds one class.
    X = np.vstack([np.zeros((8, 2)) + np.arange(8)[:, None] * 0.01, np.ones((8, 2)) * 10])
    y = np.r_[np.zeros(8, int), np.ones(8, int)]
    model = LocalLogisticRegression(bin_size=10, smoothing=1.0).fit(X, y)
    assert all(m is None for m in model.leaf_models_)
    p = model.predict_proba(np.array([[0.0, 0.0], [10.0, 10.0]]))[:, 1]
    np.testing.assert_allclose(p, [1 / 10, 9 / 10])  # (0 + 1) / (8 + 2), (8 + 1) / (8 + 2)


def test_local_lr_is_binary():
    X = np.random.default_rng(0).normal(size=(30, 2))
    with pytest.raises(ValueError, match="Only binary classification"):
        LocalLogisticRegression().fit(X, np.arange(30) % 3)


def test_single_class_training_set_is_refused_with_the_word_class():
    X = np.random.default_rng(0).normal(size=(20, 3))
    for name in ("global_gp", "global_lr", "local_lr"):
        with pytest.raises(ValueError, match="class"):
            make_classifier(name).fit(X, np.ones(20, int))


def test_make_classifier_names():
    assert isinstance(make_classifier("global_gp"), GlobalGPClassifier)
    assert make_classifier("local_lr", bin_size=20).bin_size == 20
    with pytest.raises(ValueError, match="unknown classifier"):
        make_classifier("local_gp")


def test_the_gp_fit_of_a_training_third_that_broke_a_warm_start_is_sane():
    """The training third of split 14 of the thesis dataset (seed 0, energy threshold 30,
    ``tests/data/gp_split14_train.csv``): with the Laplace mode warm-started between optimizer
    steps, one extreme step overflowed and left the fit degenerate (log marginal likelihood
    -inf, probability 0 for every grasp); each step starting from zero fits it without a
    floating-point warning."""
    data = np.loadtxt(Path(__file__).parent / "data" / "gp_split14_train.csv", delimiter=",",
                      skiprows=1)
    X, y = data[:, :-1], data[:, -1].astype(int)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        model = GlobalGPClassifier().fit(X, y)
    gp = model.pipeline_.named_steps["gp"]
    assert -100 < gp.log_marginal_likelihood_value_ < -40  # -63.96 measured
    p = model.predict_proba(X)[:, 1]
    assert p.min() < 0.1 and p.max() > 0.9
    reduced = model.pipeline_[:-1].transform(X)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        warm = clone(gp).set_params(warm_start=True).fit(reduced, y)
    # the degenerate fit it replaces (a scikit-learn that mends warm starts fails here: then
    # GlobalGPClassifier's warm_start comment can be revisited)
    assert not warm.log_marginal_likelihood_value_ > -1000
    assert np.ptp(warm.predict_proba(reduced)[:, 1]) < 1e-6
