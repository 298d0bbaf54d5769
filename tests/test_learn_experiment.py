"""The 100-split experiment, run small: splits, aggregation, agreement with sklearn.metrics."""

import numpy as np
import pytest
from sklearn.metrics import precision_score, recall_score

from graspsim.learn import (
    DatasetError,
    ExperimentConfig,
    LabelledGrasps,
    fit_split,
    make_surrogate_grasps,
    run_experiment,
    split_thirds,
    surrogate_trusted,
)
from graspsim.learn.results import mean_std

CONFIG = ExperimentConfig(
    n_splits=6, bin_sizes=(20, 30), energy_thresholds=(30.0,), n_jobs=1, seed=3
)


@pytest.fixture(scope="module")
def grasps():
    return make_surrogate_grasps(450, 4, seed=2)


@pytest.fixture(scope="module")
def result(grasps):
    return run_experiment(grasps, CONFIG)


def test_split_thirds_are_disjoint_complete_and_seeded():
    rows = split_thirds(10, split=4, seed=1)
    assert [len(rows[p]) for p in ("train", "calibration", "test")] == [4, 3, 3]
    np.testing.assert_array_equal(np.sort(np.concatenate(list(rows.values()))), np.arange(10))
    again = split_thirds(10, split=4, seed=1)
    assert all(np.array_equal(rows[p], again[p]) for p in rows)
    other = split_thirds(10, split=5, seed=1)
    assert not np.array_equal(rows["train"], other["train"])


def test_result_arrays_have_the_grid_shape(result):
    cfg = CONFIG
    shape = (cfg.n_splits, 1, 3, 2, len(cfg.precision_cutoffs))
    assert result.counts.shape == (*shape, 4)
    assert result.tpr_at_fpr.shape == (*shape, len(cfg.fpr_levels))
    # Every test point is scored when unfiltered.
    n_test = len(split_thirds(450, 0, cfg.seed)["test"])
    np.testing.assert_array_equal(result.counts[..., 0, :].sum(axis=-1), n_test)
    assert len(result.summary()) == 1 * 2 * 3 * len(cfg.precision_cutoffs)


def test_predicted_points_fall_monotonically_with_the_cutoff(result):
    predicted = result.counts.sum(axis=-1)  # (s, t, c, b, k), cutoffs None, 0.5, ..., 0.9
    assert np.all(np.diff(predicted, axis=-1) <= 0)
    assert np.all(predicted[..., -1] < predicted[..., 0])


def test_filtering_raises_precision_for_every_classifier(result):
    for name in CONFIG.classifiers:
        unfiltered = result.split_metrics(name, 30, 30.0, None)["precision"]
        filtered = result.split_metrics(name, 30, 30.0, 0.8)["precision"]
        assert np.nanmean(filtered) > np.nanmean(unfiltered) + 0.15, name


@pytest.mark.parametrize("classifier", ["global_gp", "global_lr", "local_lr"])
@pytest.mark.parametrize("cutoff", [None, 0.6, 0.8])
def test_per_split_scores_agree_with_sklearn_metrics(grasps, result, classifier, cutoff):
    metrics = result.split_metrics(classifier, 20, 30.0, cutoff)
    for split in (0, 4):
        fitted = fit_split(
            grasps, classifier, bin_size=20, energy_threshold=30.0, split=split, config=CONFIG
        )
        X_test, truth_test = fitted.part("test")
        labels, accept = fitted.precision_filter(cutoff).predict_selective(X_test)
        y, pred = truth_test[accept].astype(int), labels[accept]
        assert metrics["predicted"][split] == accept.sum()
        if pred.sum():
            assert metrics["precision"][split] == pytest.approx(precision_score(y, pred))
        else:
            assert np.isnan(metrics["precision"][split])
        if y.sum():
            assert metrics["recall"][split] == pytest.approx(recall_score(y, pred))


def test_local_lr_partition_is_the_filters_partition(grasps):
    fitted = fit_split(grasps, "local_lr", bin_size=20, energy_threshold=30.0, config=CONFIG)
    X_test, _ = fitted.part("test")
    np.testing.assert_array_equal(
        fitted.classifier.partition_.apply(X_test), fitted.partition.apply(X_test)
    )


def test_summary_leaves_undefined_splits_out_of_the_mean(result):
    for record in result.summary():
        m = result.split_metrics(
            record["classifier"], record["bin_size"], record["energy_threshold"], record["cutoff"]
        )
        precision = m["precision"]
        assert record["undefined_splits"] == int(np.isnan(precision).sum())
        assert record["undefined_splits"] == int((m["predicted_positive"] == 0).sum())
        if record["undefined_splits"] < len(precision):
            assert record["precision_mean"] == pytest.approx(np.nanmean(precision))
        assert record["predicted_mean"] == pytest.approx(m["predicted"].mean())
        assert record["cutoff"] is None or record["undefined_precision"] == "accept"


def test_mean_std_never_scores_undefined_as_zero():
    mean, std, n_undefined = mean_std(np.array([0.8, np.nan, 0.9, np.nan]))
    assert (mean, n_undefined) == (pytest.approx(0.85), 2)
    assert std == pytest.approx(np.std([0.8, 0.9], ddof=1))
    mean, std, n_undefined = mean_std(np.array([np.nan, np.nan]))
    assert np.isnan(mean) and np.isnan(std) and n_undefined == 2


def test_a_surrogate_that_lies_everywhere_leaves_precision_undefined():
    # Energy is low exactly where the grasps fail: every leaf's calibration precision is 0, so
    # a 0.5 precision filter abstains everywhere and nothing is predicted positive.
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(240, 2))
    success = (X[:, 0] > 0.5).astype(float)
    energy = np.where(success == 1, 50.0, 10.0) + rng.uniform(0, 1, 240)
    grasps = LabelledGrasps(X, energy, success, ("a", "b"))
    config = ExperimentConfig(
        n_splits=4, bin_sizes=(20,), energy_thresholds=(30.0,), classifiers=("global_lr",),
        precision_cutoffs=(None, 0.5), n_jobs=1, undefined_precision="abstain",
    )
    records = run_experiment(grasps, config).summary()
    unfiltered, filtered = records
    assert unfiltered["undefined_splits"] == 0 and unfiltered["precision_mean"] < 0.1
    assert filtered["undefined_splits"] == 4 and np.isnan(filtered["precision_mean"])
    assert filtered["predicted_mean"] == 0
    # the thesis' rule keeps the leaves that predict no success (no precision to fall short):
    # their points are predicted (as failures), and still no success is
    _, kept = run_experiment(grasps, config.replace(undefined_precision="accept")).summary()
    assert kept["undefined_splits"] == 4 and np.isnan(kept["precision_mean"])
    assert kept["predicted_mean"] > 0


def test_parallel_splits_give_the_same_result(grasps, result):
    config = CONFIG.replace(n_jobs=2, classifiers=("global_lr", "local_lr"))
    parallel = run_experiment(grasps, config)
    np.testing.assert_array_equal(parallel.counts, result.counts[:, :, 1:])
    np.testing.assert_allclose(parallel.tpr_at_fpr, result.tpr_at_fpr[:, :, 1:], equal_nan=True)


def test_fitted_split_filter_masks_the_untrusted_half(grasps):
    fitted = fit_split(grasps, "global_gp", bin_size=30, energy_threshold=30.0, config=CONFIG)
    X_test, _ = fitted.part("test")
    labels, accept = fitted.precision_filter(0.8).predict_selective(X_test)
    positive = labels == 1
    assert accept[positive & ~surrogate_trusted(X_test)].mean() < 0.3
    assert accept[positive & surrogate_trusted(X_test)].mean() > 0.6


def test_bad_data_is_refused_with_the_fix(grasps):
    few = LabelledGrasps(grasps.features[:8], grasps.energy[:8], grasps.success_rate[:8],
                         grasps.feature_names)
    with pytest.raises(DatasetError, match="at least 9"):
        run_experiment(few, CONFIG)
    one_truth = LabelledGrasps(grasps.features, grasps.energy, np.ones(450), grasps.feature_names)
    with pytest.raises(DatasetError, match="ground truth has a single class"):
        run_experiment(one_truth, CONFIG)
    with pytest.raises(DatasetError, match="energy threshold 1000 gives a single surrogate class"):
        run_experiment(grasps, CONFIG.replace(energy_thresholds=(1000.0,)))


def test_a_training_third_with_one_surrogate_class_is_named():
    # Two grasps below the threshold: some split puts both outside the training third.
    rng = np.random.default_rng(1)
    X = rng.uniform(size=(30, 2))
    energy = np.full(30, 50.0)
    energy[:2] = 10.0
    grasps = LabelledGrasps(X, energy, (X[:, 0] > 0.5).astype(float), ("a", "b"))
    config = ExperimentConfig(n_splits=20, bin_sizes=(10,), energy_thresholds=(30.0,), n_jobs=1)
    with pytest.raises(DatasetError, match=r"split \d+, energy threshold 30: the training third"):
        run_experiment(grasps, config)


def test_learning_imports_no_mujoco():
    import subprocess
    import sys

    code = "import sys, graspsim.learn; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
