"""Promised against delivered precision: the thesis' filter beside the guaranteed one.

Over seeded train / calibration / test thirds (the experiment's :func:`split_thirds`), for each
classifier trained on a surrogate label: ``none`` (every predicted success), ``thesis`` (the
thesis' point-estimate leaf filter at cutoff = target, :class:`PrecisionFilter`, leaves without a
calibration precision kept as the thesis' rule keeps them), ``thesis_abstain`` (the same with
those leaves abstained, the earlier default), ``guaranteed``
(:class:`GuaranteedPrecisionFilter` at ``target`` and ``delta``: a region of kd-tree leaves) and
``ltt`` (:class:`~graspsim.learn.ltt.LearnThenTestFilter`: MAPIE's Learn-then-Test on the
classifier's confidence, the same guarantee for a confidence threshold). Each is scored on the
test third by the points it accepts as predicted successes. Per (method, classifier) record:

- ``coverage``: mean share of the test points accepted as predicted successes;
- ``precision``: mean realized test precision over the splits where it is defined;
- ``violation_rate``: share of those splits whose realized precision is below ``target``, with
  ``violation_rate_se`` (its binomial error over the splits) and ``test_precision_se`` (the mean
  binomial error of a split's realized precision, the noise of a test third itself);
- ``empty_splits``: splits where nothing was accepted (precision undefined; an undefined number
  is None in every record);
- ``violations_per_split``: violations over all splits, an empty one counted as no violation
  (the guarantee's measure: a filter that accepts nothing promises nothing);
- ``ideal_coverage`` (guaranteed methods): what the calibration third's size allows. A region
  as large and as precise as the one the thesis filter delivers (its ``coverage`` and
  ``precision`` on the test thirds), had it been known in advance and tested once on the whole
  calibration third, would be certified with :func:`certification_probability` (averaged over
  the Binomial number of calibration rows it holds); that times its coverage. Not a bound on
  every region (a smaller, purer one may do better), but a yardstick: a guaranteed method near
  it is limited by the data, not by its design.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
from scipy.stats import binom
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits

from graspsim.jsonfile import json_ready
from graspsim.learn.config import ExperimentConfig
from graspsim.learn.dataset import LabelledGrasps
from graspsim.learn.experiment import (
    agreed_threshold,
    fit_split,
    split_thirds,
    surrogate_labels,
)
from graspsim.learn.filtering import PrecisionFilter
from graspsim.learn.guarantee import GuaranteedPrecisionFilter, certification_probability
from graspsim.learn.ltt import LearnThenTestFilter
from graspsim.schema import SUCCESS_THRESHOLD

METHODS = ("none", "thesis", "thesis_abstain", "guaranteed", "ltt")


def oriented(grasps: LabelledGrasps, higher_is_success: bool) -> LabelledGrasps:
    """The table with its surrogate turned so that "below the threshold" means success."""
    if not higher_is_success:
        return grasps
    return dataclasses.replace(grasps, energy=-np.asarray(grasps.energy, dtype=np.float64))


def _score(labels, accept, truth, positive) -> tuple[int, int]:
    chosen = accept & (labels == positive)
    return int(chosen.sum()), int((chosen & truth).sum())


def trust_records(grasps: LabelledGrasps, *, surrogate: str, threshold: float,
                  higher_is_success: bool = False, targets: tuple[float, ...] = (0.9,),
                  delta: float = 0.1, n_splits: int = 100, seed: int = 0, bin_size: int = 30,
                  classifiers: tuple[str, ...] = ("global_gp", "global_lr", "local_lr"),
                  success_threshold: float = SUCCESS_THRESHOLD,
                  acceptance: dict | None = None,
                  threshold_override: bool = False) -> list[dict]:
    """The records of one surrogate column (see the module docstring), for every target
    (each classifier is fitted once per split and filtered at every target). The truth is
    the table's own success threshold where it carries one
    (:func:`graspsim.learn.experiment.agreed_threshold`; another only with
    ``threshold_override``, and every record then names it).

    ``acceptance``: a dict to fill with ``(method, classifier, target) -> (accepted (n,),
    tested (n,))``, per row of the table the number of splits in which it was a test point
    accepted as a predicted success, and in which it was a test point (where each method
    trusts the surrogate: the report's maps)."""
    own = agreed_threshold(grasps, success_threshold, threshold_override)
    overridden = threshold_override and grasps.success_threshold is not None \
        and own != grasps.success_threshold
    success_threshold = own
    table = oriented(grasps, higher_is_success)
    cut = -threshold if higher_is_success else threshold
    targets = tuple(float(t) for t in targets)
    config = ExperimentConfig(n_splits=n_splits, seed=seed, bin_sizes=(bin_size,),
                              energy_thresholds=(cut,), precision_cutoffs=targets,
                              classifiers=classifiers, success_threshold=success_threshold,
                              undefined_precision="accept", n_jobs=1)
    per = {(m, c, t): [] for t in targets for m in METHODS for c in classifiers}
    converge_warnings = dict.fromkeys(classifiers, 0)  # counted, as the experiment counts them
    skipped = 0
    for split in range(n_splits):
        rows = split_thirds(table.n_rows, split, seed)
        y_train = surrogate_labels(table.energy[rows["train"]], cut)
        if y_train.min() == y_train.max():
            skipped += 1  # one surrogate class in the training third: nothing to learn
            continue
        for name in classifiers:
            with threadpool_limits(limits=1), warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConvergenceWarning)
                fitted = fit_split(table, name, bin_size=bin_size, energy_threshold=cut,
                                   split=split, config=config)
            converge_warnings[name] += sum(issubclass(w.category, ConvergenceWarning)
                                           for w in caught)
            for w in caught:
                if not issubclass(w.category, ConvergenceWarning):
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            X_cal, truth_cal = fitted.part("calibration")
            X_test, truth_test = fitted.part("test")
            # predicted success at the filters' own cutoff (predict's argmax can differ at 0.5)
            positive = fitted.classifier.classes_[1]
            labels = np.where(fitted.classifier.predict_proba(X_test)[:, 1]
                              >= config.prediction_cutoff, positive, fitted.classifier.classes_[0])
            everything = _score(labels, np.ones(len(X_test), bool), truth_test, positive)
            for target in targets:
                filters = {
                    "thesis": fitted.precision_filter(target),
                    "thesis_abstain": PrecisionFilter(
                        fitted.classifier, fitted.partition, precision_cutoff=target,
                        prediction_cutoff=config.prediction_cutoff,
                        undefined_precision="abstain").fit(X_cal, truth_cal.astype(np.int64)),
                    "guaranteed": GuaranteedPrecisionFilter(
                        fitted.classifier, fitted.partition, target=target, delta=delta,
                        prediction_cutoff=config.prediction_cutoff, random_state=split,
                    ).fit(X_cal, truth_cal.astype(np.int64)),
                    "ltt": LearnThenTestFilter(
                        fitted.classifier, target=target, delta=delta,
                        prediction_cutoff=config.prediction_cutoff,
                    ).fit(X_cal, truth_cal.astype(np.int64)),
                }
                per[("none", name, target)].append((everything, len(X_test)))
                for method, flt in filters.items():
                    _, accept = flt.predict_selective(X_test)
                    per[(method, name, target)].append(
                        (_score(labels, accept, truth_test, positive), len(X_test)))
                    if acceptance is not None:
                        counts = acceptance.setdefault(
                            (method, name, target),
                            (np.zeros(table.n_rows, np.int64), np.zeros(table.n_rows, np.int64)))
                        counts[0][rows["test"]] += accept & (labels == positive)
                        counts[1][rows["test"]] += 1
    records = [{**selection_summary(
                    runs, {"method": method, "classifier": name,
                           **surrogate_labels_of(surrogate, threshold, higher_is_success)},
                    target=target, delta=delta, skipped=skipped),
                "convergence_warnings": converge_warnings[name]}
               for (method, name, target), runs in per.items()]
    thesis = {(r["classifier"], r["target"]): r for r in records if r["method"] == "thesis"}
    n_calibration = len(split_thirds(table.n_rows, 0, seed)["calibration"])
    for r in records:
        if r["method"] in GUARANTEED_METHODS:
            r["ideal_coverage"] = ideal_coverage(thesis[(r["classifier"], r["target"])],
                                                 n_calibration, delta)
        if overridden:  # learned against another truth than the dataset's own: say which
            r["success_threshold"] = success_threshold
            r["threshold_override"] = True
    return [json_ready(r) for r in records]


#: The methods whose accepted set carries a precision guarantee.
GUARANTEED_METHODS = ("guaranteed", "ltt")


def ideal_coverage(thesis: dict, n_calibration: int, delta: float) -> float | None:
    """The ``ideal_coverage`` of the module docstring from the thesis filter's record; None
    when its precision is undefined."""
    coverage, precision = thesis["coverage"], thesis["precision"]
    if precision is None or not math.isfinite(precision) or not math.isfinite(coverage):
        return None
    # the region's share of the calibration rows is itself drawn: Binomial(n, coverage) of them
    counts = np.arange(n_calibration + 1)
    weights = binom.pmf(counts, n_calibration, coverage)
    chance = sum(w * certification_probability(m, precision, thesis["target"], delta)
                 for m, w in zip(counts, weights, strict=True) if w > 1e-12)
    return coverage * float(chance)


def surrogate_labels_of(surrogate: str, threshold: float, higher_is_success: bool) -> dict:
    """The record fields that say which surrogate label was trusted."""
    return {"surrogate": surrogate, "threshold": threshold,
            "direction": "higher" if higher_is_success else "lower"}


def selection_summary(runs, labels: dict, *, target: float, delta: float, skipped: int) -> dict:
    """A record of selective-prediction runs ``[((accepted, true accepted), test size), ...]``:
    ``labels`` first, then ``target``, ``delta`` and the measures of the module docstring."""
    coverage = [n / size for (n, _), size in runs]
    precision = [tp / n for (n, tp), _ in runs if n > 0]
    se = [math.sqrt(p * (1.0 - p) / n) for ((n, _), _), p in
          zip([r for r in runs if r[0][0] > 0], precision, strict=True)]
    violations = [p < target - 1e-12 for p in precision]
    rate = float(np.mean(violations)) if violations else float("nan")
    return {
        **labels, "target": target, "delta": delta,
        "coverage": float(np.mean(coverage)) if coverage else float("nan"),
        "precision": float(np.mean(precision)) if precision else float("nan"),
        "violation_rate": rate,
        "violation_rate_se": (math.sqrt(rate * (1 - rate) / len(violations))
                              if violations else float("nan")),
        # the guarantee's own measure: a split that accepts nothing promises nothing
        "violations_per_split": sum(violations) / len(runs) if runs else float("nan"),
        "test_precision_se": float(np.mean(se)) if se else float("nan"),
        "empty_splits": sum(1 for (n, _), _ in runs if n == 0),
        "n_splits": len(runs), "skipped_splits": skipped,
    }
