"""The precision filter: per-leaf precision by hand, and on data where the surrogate is good in one
half of the space and random in the other."""

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.metrics import precision_score, recall_score
from threadpoolctl import threadpool_limits

from graspsim.learn import (
    GlobalLogisticRegression,
    KDTreePartition,
    LocalLogisticRegression,
    PrecisionFilter,
    accepted_leaves,
    leaf_precision,
    make_surrogate_grasps,
    split_thirds,
    surrogate_labels,
    surrogate_trusted,
    truth_labels,
)


@pytest.fixture(autouse=True)
def single_threaded_blas():
    with threadpool_limits(limits=1):
        yield


def test_leaf_precision_by_hand():
    leaves = np.array([0, 0, 0, 1, 1, 2, 2, 2])
    predicted = np.array([1, 1, 0, 1, 1, 0, 0, 0], bool)
    truth = np.array([1, 0, 1, 0, 0, 1, 1, 0], bool)
    precision, n_predicted = leaf_precision(leaves, predicted, truth, n_leaves=4)
    # leaf 0: TP 1, FP 1; leaf 1: TP 0, FP 2; leaf 2: no positive prediction; leaf 3: empty
    np.testing.assert_array_equal(n_predicted, [2, 2, 0, 0])
    np.testing.assert_allclose(precision[:2], [0.5, 0.0])
    assert np.isnan(precision[2]) and np.isnan(precision[3])


def test_accepted_leaves_cutoff_and_undefined_policy():
    precision = np.array([0.5, 0.0, np.nan, 4 / 5, 0.9])
    # the default is the thesis' rule: an undefined leaf is not eliminated
    np.testing.assert_array_equal(accepted_leaves(precision, 0.5), [1, 0, 1, 1, 1])
    # 4/5 passes a cutoff of 0.8 even when the cutoff was computed as 0.1 * 8.
    np.testing.assert_array_equal(accepted_leaves(precision, 0.1 * 8, "abstain"),
                                  [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(accepted_leaves(precision, 0.8, "abstain"), [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(accepted_leaves(precision, None), [1, 1, 1, 1, 1])
    with pytest.raises(ValueError, match="undefined_precision"):
        accepted_leaves(precision, 0.8, "zero")


@pytest.fixture(scope="module")
def half_trusted():
    """Train, calibration and test thirds of 900 synthetic grasps in 3-D, and a fitted LR."""
    grasps = make_surrogate_grasps(900, 3, seed=11)
    rows = split_thirds(grasps.n_rows, split=0, seed=0)
    parts = {}
    for name, r in rows.items():
        parts[name] = (
            grasps.features[r],
            surrogate_labels(grasps.energy[r], 30.0),
            truth_labels(grasps.success_rate[r]).astype(int),
        )
    X_train, y_surrogate, _ = parts["train"]
    with threadpool_limits(limits=1):
        classifier = GlobalLogisticRegression().fit(X_train, y_surrogate)
    partition = KDTreePartition(bin_size=30).fit(X_train)
    return parts, classifier, partition


def test_filter_keeps_the_half_where_the_surrogate_is_good(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    X_test, _, truth_test = parts["test"]
    flt = PrecisionFilter(classifier, partition, precision_cutoff=0.8).fit(X_cal, truth_cal)
    labels, accept = flt.predict_selective(X_test)
    positive = labels == 1
    trusted = surrogate_trusted(X_test)
    # Positive predictions survive in the good half and are abstained in the random half.
    assert accept[positive & trusted].mean() > 0.8
    assert accept[positive & ~trusted].mean() < 0.2
    unfiltered = precision_score(truth_test, labels)
    filtered = precision_score(truth_test[accept], labels[accept])
    assert filtered > unfiltered + 0.2
    assert filtered > 0.85


def test_predicted_points_fall_as_the_cutoff_rises(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    X_test, _, _ = parts["test"]
    counts = []
    for cutoff in (None, 0.0, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0):
        flt = PrecisionFilter(classifier, partition, precision_cutoff=cutoff).fit(X_cal, truth_cal)
        counts.append(int(flt.accept(X_test).sum()))
    assert counts[0] == len(X_test)
    assert all(a >= b for a, b in zip(counts, counts[1:], strict=False)), counts
    assert counts[-1] < counts[0]


def test_precision_and_recall_agree_with_sklearn_on_accepted_points(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    X_test, _, truth_test = parts["test"]
    flt = PrecisionFilter(classifier, partition, precision_cutoff=0.7).fit(X_cal, truth_cal)
    labels, accept = flt.predict_selective(X_test)
    # The filter's calibration precision per leaf is sklearn's precision on that leaf.
    leaves = partition.apply(X_cal)
    cal_labels = flt.predict(X_cal)
    for leaf in range(partition.n_leaves_):
        at = leaves == leaf
        if cal_labels[at].sum():
            assert flt.leaf_precision_[leaf] == pytest.approx(
                precision_score(truth_cal[at], cal_labels[at])
            )
        else:
            assert np.isnan(flt.leaf_precision_[leaf])
    # And the test-time rates on the accepted points.
    tp = np.sum((labels == 1) & (truth_test == 1) & accept)
    fp = np.sum((labels == 1) & (truth_test == 0) & accept)
    fn = np.sum((labels == 0) & (truth_test == 1) & accept)
    assert tp / (tp + fp) == pytest.approx(precision_score(truth_test[accept], labels[accept]))
    assert tp / (tp + fn) == pytest.approx(recall_score(truth_test[accept], labels[accept]))


def test_predict_keeps_sklearns_contract(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    X_test, _, _ = parts["test"]
    flt = PrecisionFilter(classifier, partition, precision_cutoff=0.9).fit(X_cal, truth_cal)
    labels = flt.predict(X_test)
    assert labels.shape == (len(X_test),)  # a label for every point, abstained or not
    expected = (classifier.predict_proba(X_test)[:, 1] >= 0.5).astype(int)
    np.testing.assert_array_equal(labels, expected)
    np.testing.assert_array_equal(flt.predict_proba(X_test), classifier.predict_proba(X_test))
    assert 0.0 <= flt.score(X_test, parts["test"][2]) <= 1.0


def test_prediction_cutoff_moves_what_counts_as_positive(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    low = PrecisionFilter(classifier, partition, prediction_cutoff=0.3).fit(X_cal, truth_cal)
    high = PrecisionFilter(classifier, partition, prediction_cutoff=0.7).fit(X_cal, truth_cal)
    assert low.leaf_predicted_.sum() > high.leaf_predicted_.sum()


def test_undefined_precision_policy(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    X_test, _, _ = parts["test"]
    abstain = PrecisionFilter(
        classifier, partition, precision_cutoff=0.8, undefined_precision="abstain"
    ).fit(X_cal, truth_cal)
    accept = PrecisionFilter(classifier, partition, precision_cutoff=0.8).fit(X_cal, truth_cal)
    assert accept.get_params()["undefined_precision"] == "accept"  # the thesis' rule
    undefined = np.isnan(abstain.leaf_precision_)
    assert abstain.n_undefined_leaves_ == undefined.sum() > 0
    assert not abstain.leaf_accepted_[undefined].any()
    assert accept.leaf_accepted_[undefined].all()
    np.testing.assert_array_equal(
        abstain.leaf_accepted_[~undefined], accept.leaf_accepted_[~undefined]
    )
    assert accept.accept(X_test).sum() > abstain.accept(X_test).sum()


def test_filter_wraps_a_local_lr_with_its_own_tree(half_trusted):
    parts, _, _ = half_trusted
    X_train, y_surrogate, _ = parts["train"]
    X_cal, _, truth_cal = parts["calibration"]
    local = LocalLogisticRegression(bin_size=30).fit(X_train, y_surrogate)
    flt = PrecisionFilter(local, local.partition_, precision_cutoff=0.8).fit(X_cal, truth_cal)
    assert flt.leaf_accepted_.shape == (local.partition_.n_leaves_,)


def test_unfitted_parts_and_bad_parameters_are_refused(half_trusted):
    parts, classifier, partition = half_trusted
    X_cal, _, truth_cal = parts["calibration"]
    with pytest.raises(NotFittedError):
        PrecisionFilter(GlobalLogisticRegression(), partition).fit(X_cal, truth_cal)
    with pytest.raises(NotFittedError):
        PrecisionFilter(classifier, KDTreePartition()).fit(X_cal, truth_cal)
    with pytest.raises(NotFittedError):
        PrecisionFilter(classifier, partition).predict_selective(X_cal)
    with pytest.raises(ValueError, match="precision_cutoff"):
        PrecisionFilter(classifier, partition, precision_cutoff=1.5).fit(X_cal, truth_cal)
    with pytest.raises(ValueError, match="undefined_precision"):
        PrecisionFilter(classifier, partition, undefined_precision="zero").fit(X_cal, truth_cal)
    with pytest.raises(ValueError, match="not among the classifier's classes"):
        PrecisionFilter(classifier, partition).fit(X_cal, truth_cal + 5)
