"""Precision-filtered grasp prediction: the thesis' kd-tree, classifiers, filter and experiment.

Imports no MuJoCo: it reads any labelled table (features, surrogate energy, ground truth).
"""

from graspsim.learn.classifiers import (
    CLASSIFIER_LABELS,
    GlobalGPClassifier,
    GlobalLogisticRegression,
    LocalLogisticRegression,
    make_classifier,
)
from graspsim.learn.kdtree import (
    KDTreePartition,
)

__all__ = [
    "CLASSIFIER_LABELS",
    "GlobalGPClassifier",
    "GlobalLogisticRegression",
    "KDTreePartition",
    "LocalLogisticRegression",
    "make_classifier",
]
