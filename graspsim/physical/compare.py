"""Simulated labels against physical outcomes: agreement figures, per object and per setup.

:func:`agreement` compares one boolean physical outcome column (``physical_success`` or
``grasped``) with the replay's simulated label and success rate, over the grasps that were
replayed (a grasp with no valid trial has no label and is counted apart):

- ``n_grasps`` (rows given), ``n_replayed`` (rows with a simulated label);
- ``accuracy``, ``balanced_accuracy`` (mean of the two classes' recalls), ``precision`` and
  ``recall`` of the simulated label for the physical success, ``majority_baseline`` (accuracy of
  always predicting the physical majority class), ``confusion`` (``{"tp", "fp", "fn", "tn"}``);
- ``auroc``: the area under the ROC curve of the simulated success rate as a score of the
  physical outcome (ties count half; None with one class);
- ``reliability``: bins of the simulated success rate (edges 0, 0.2, ..., 1) with the physical
  frequency and count in each;
- ``per_object`` and ``per_planner``: lists of records with the same keys (no nesting), by the
  table's ``object`` and ``setup`` (GRASPA's grasp planner).

No MuJoCo here: the inputs are plain columns.
"""

from __future__ import annotations

import numpy as np

#: Bin edges of the reliability diagram (simulated success rate).
RELIABILITY_EDGES = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)


def auroc(score, truth) -> float | None:
    """Area under the ROC curve of ``score`` for boolean ``truth`` (scikit-learn's
    ``roc_auc_score``: ties count half); None when ``truth`` holds one class."""
    from sklearn.metrics import roc_auc_score

    truth = np.asarray(truth, dtype=bool)
    if truth.all() or not truth.any():
        return None
    return float(roc_auc_score(truth, np.asarray(score, dtype=float)))


def _ratio(a: int, b: int) -> float | None:
    return a / b if b else None


def _figures(label, rate, truth) -> dict:
    label, truth = np.asarray(label, dtype=bool), np.asarray(truth, dtype=bool)
    tp = int((label & truth).sum())
    fp = int((label & ~truth).sum())
    fn = int((~label & truth).sum())
    tn = int((~label & ~truth).sum())
    n = len(truth)
    recalls = [r for r in (_ratio(tp, tp + fn), _ratio(tn, tn + fp)) if r is not None]
    majority = max(int(truth.sum()), n - int(truth.sum()))
    return {"n_replayed": n, "accuracy": _ratio(tp + tn, n),
            "balanced_accuracy": float(np.mean(recalls)) if recalls else None,
            "precision": _ratio(tp, tp + fp), "recall": _ratio(tp, tp + fn),
            "auroc": auroc(rate, truth), "majority_baseline": _ratio(majority, n),
            "physical_rate": _ratio(int(truth.sum()), n),
            "simulated_rate": _ratio(int(label.sum()), n),
            "confusion": {"tp": tp, "fp": fp, "fn": fn, "tn": tn}}


def reliability(rate, truth) -> list[dict]:
    """Per bin of the simulated success rate: its range, count and physical frequency."""
    rate, truth = np.asarray(rate, dtype=float), np.asarray(truth, dtype=bool)
    out = []
    edges = RELIABILITY_EDGES
    for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        inside = (rate >= lo) & ((rate < hi) if k < len(edges) - 2 else (rate <= hi))
        n = int(inside.sum())
        out.append({"low": lo, "high": hi, "n": n,
                    "mean_simulated": float(rate[inside].mean()) if n else None,
                    "physical_frequency": float(truth[inside].mean()) if n else None})
    return out


def agreement(rows: list[dict], truth_column: str) -> dict:
    """The figures of the module docstring for ``rows`` (each with ``sim_label``,
    ``sim_success_rate``, ``truth_column``, ``object`` and ``setup``, the planner)."""
    done = [r for r in rows if r.get("sim_label") is not None]

    def figures(subset: list[dict]) -> dict:
        return _figures([r["sim_label"] for r in subset], [r["sim_success_rate"] for r in subset],
                        [bool(r[truth_column]) for r in subset])

    out = {"truth": truth_column, "n_grasps": len(rows), **figures(done),
           "reliability": reliability([r["sim_success_rate"] for r in done],
                                      [bool(r[truth_column]) for r in done])}
    for key, field, name in (("per_object", "object", "object"),
                             ("per_planner", "setup", "planner")):
        groups = sorted({r[field] for r in rows})
        out[key] = [{name: g, "n_grasps": sum(r[field] == g for r in rows),
                     **figures([r for r in done if r[field] == g])} for g in groups]
    return out


def seed_agreement(first: list[dict], second: list[dict]) -> dict:
    """How often two replays of the same grasps with other trial seeds give the same label."""
    by_id = {r["trial_id"]: r["sim_label"] for r in second}
    pairs = [(r["sim_label"], by_id.get(r["trial_id"])) for r in first]
    pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
    same = sum(a == b for a, b in pairs)
    return {"n": len(pairs), "same_label": same,
            "agreement": same / len(pairs) if pairs else None}


def stability_agreement(rows: list[dict]) -> dict:
    """The replay's mean stability score (``sim_stability``: the share of GRASPA's rotated
    waypoints held) against the physical ``stability``, over the rows that have both: ``n``,
    ``mean_absolute_error``, ``spearman`` (scipy's rank correlation; None when either side is
    constant) and ``exact`` (the share whose rounded simulated quarter equals the physical)."""
    from scipy.stats import spearmanr

    pairs = [(r["sim_stability"], r["stability"]) for r in rows
             if r.get("sim_stability") is not None and r.get("stability") is not None]
    if not pairs:
        return {"n": 0, "mean_absolute_error": None, "spearman": None, "exact": None}
    sim, phys = np.asarray(pairs, dtype=float).T
    constant = np.ptp(sim) == 0 or np.ptp(phys) == 0
    return {"n": len(pairs), "mean_absolute_error": float(np.abs(sim - phys).mean()),
            "spearman": None if constant else float(spearmanr(sim, phys).statistic),
            "exact": float(np.mean(np.round(sim * 4) == np.round(phys * 4)))}
