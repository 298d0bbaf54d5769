"""One truth: a dataset carries its success threshold (its manifest's ``[shake]
success_threshold``) and learning reads it from there; another threshold only with
``threshold_override``, which the records name."""

from __future__ import annotations

import dataclasses
import json

import pytest

from graspsim.learn import ExperimentConfig, make_surrogate_grasps, run_experiment
from graspsim.learn.dataset import DatasetError, _manifest_threshold
from graspsim.learn.experiment import agreed_threshold
from graspsim.learn.trust import trust_records
from graspsim.schema import SUCCESS_THRESHOLD


def _grasps(own):
    return dataclasses.replace(make_surrogate_grasps(150, seed=4), success_threshold=own,
                               source="a dataset")


def test_the_datasets_own_threshold_is_the_truth():
    assert agreed_threshold(_grasps(None), 0.9) == 0.9  # a table without one: the caller's
    assert agreed_threshold(_grasps(0.7)) == 0.7  # the default follows the dataset
    assert agreed_threshold(_grasps(0.7), 0.7) == 0.7
    with pytest.raises(DatasetError, match=r"labelled at success rate >= 0.7.*0.9 was asked.*"
                                           "threshold_override = true"):
        agreed_threshold(_grasps(0.7), 0.9)
    assert agreed_threshold(_grasps(0.7), 0.9, override=True) == 0.9
    assert SUCCESS_THRESHOLD == 0.8


def test_the_experiment_learns_at_the_datasets_threshold():
    config = ExperimentConfig(n_splits=2, bin_sizes=(30,), energy_thresholds=(30.0,), n_jobs=1)
    result = run_experiment(_grasps(0.6), config)
    assert result.config.success_threshold == 0.6 and not result.config.threshold_override
    asked = config.replace(success_threshold=0.9, threshold_override=True)
    assert run_experiment(_grasps(0.6), asked).config.success_threshold == 0.9
    assert asked.to_dict()["threshold_override"] is True  # run.json names it


def test_trust_records_name_an_override():
    kwargs = dict(surrogate="energy", threshold=30.0, targets=(0.8,), n_splits=2,
                  classifiers=("global_lr",))
    own = trust_records(_grasps(0.7), **kwargs)
    assert all("threshold_override" not in r for r in own)
    other = trust_records(_grasps(0.7), success_threshold=0.9, threshold_override=True,
                          **kwargs)
    assert all(r["threshold_override"] and r["success_threshold"] == 0.9 for r in other)


def test_a_dataset_folders_manifest_gives_its_threshold(tmp_path):
    (tmp_path / "_manifest.json").write_text(json.dumps(
        {"config": {"shake": {"success_threshold": 0.7}}}))
    assert _manifest_threshold(tmp_path) == 0.7
    assert _manifest_threshold(tmp_path / "nowhere") is None
