"""Precision-filtered grasp prediction: the thesis' kd-tree, classifiers, filter and experiment.

Imports no MuJoCo: it reads any labelled table (features, surrogate energy, ground truth).
"""

from graspsim.learn.active import (
    Certificate,
    TestPlanner,
)
from graspsim.learn.active_replay import (
    coverage_ratio,
    replay_records,
)
from graspsim.learn.classifiers import (
    CLASSIFIER_LABELS,
    GlobalGPClassifier,
    GlobalLogisticRegression,
    LocalLogisticRegression,
    make_classifier,
)
from graspsim.learn.config import (
    ExperimentConfig,
    config_from_mapping,
    load_config,
)
from graspsim.learn.dataset import (
    DatasetError,
    LabelledGrasps,
    grasps_from_columns,
    read_grasps,
)
from graspsim.learn.experiment import (
    FittedSplit,
    check_grasps,
    fit_split,
    run_experiment,
    split_thirds,
    supported_config,
    surrogate_labels,
    truth_labels,
    usable_thresholds,
)
from graspsim.learn.filtering import (
    UNDEFINED_PRECISION_POLICIES,
    PrecisionFilter,
    accepted_leaves,
    leaf_precision,
)
from graspsim.learn.guarantee import (
    GuaranteedPrecisionFilter,
    certification_probability,
    precision_lower_bound,
)
from graspsim.learn.kdtree import (
    KDTreePartition,
)
from graspsim.learn.ltt import LearnThenTestFilter
from graspsim.learn.metrics import (
    confusion_counts,
    rates,
    tpr_at_fpr,
)
from graspsim.learn.results import (
    ExperimentResult,
)
from graspsim.learn.synthetic import (
    make_surrogate_grasps,
    surrogate_trusted,
)

__all__ = [
    "Certificate",
    "TestPlanner",
    "coverage_ratio",
    "replay_records",
    "CLASSIFIER_LABELS",
    "UNDEFINED_PRECISION_POLICIES",
    "DatasetError",
    "ExperimentConfig",
    "ExperimentResult",
    "FittedSplit",
    "GlobalGPClassifier",
    "GlobalLogisticRegression",
    "KDTreePartition",
    "LabelledGrasps",
    "LocalLogisticRegression",
    "PrecisionFilter",
    "GuaranteedPrecisionFilter",
    "LearnThenTestFilter",
    "precision_lower_bound",
    "certification_probability",
    "accepted_leaves",
    "check_grasps",
    "config_from_mapping",
    "confusion_counts",
    "fit_split",
    "grasps_from_columns",
    "leaf_precision",
    "load_config",
    "make_classifier",
    "make_surrogate_grasps",
    "rates",
    "read_grasps",
    "run_experiment",
    "split_thirds",
    "supported_config",
    "surrogate_labels",
    "surrogate_trusted",
    "tpr_at_fpr",
    "truth_labels",
    "usable_thresholds",
]
