"""Replaying the test planner on a labelled table: active choice against random at one budget.

For each repeat, a seeded third of the rows is held out (the experiment's :func:`split_thirds`
test third of split ``repeat``) to measure what a certificate delivers on grasps it has not seen;
the other two thirds are the *pool*. A classifier is trained on the pool's surrogate labels (the
surrogate is cheap, so every pool grasp has one) and a kd-tree is built on the pool's features;
both are shared by every strategy of the repeat. The planner (:class:`TestPlanner`) then spends
the budget on the pool, its truth revealed only for the grasps it chooses. Per (strategy,
budget) record, over the repeats (as :mod:`graspsim.learn.trust` reports them):

- ``coverage``: mean share of the held-out grasps accepted as predicted successes;
- ``precision``: mean realized held-out precision where something was accepted;
- ``violation_rate`` (with ``violation_rate_se``), ``violations_per_split`` (empty repeats count
  as no violation), ``test_precision_se`` and ``empty_splits``, as in ``graspsim trust``;
- ``spent``: mean tests spent (the active strategy leaves unspent what its region has no room
  for).

:func:`coverage_ratio` compares two strategies' coverages with a paired bootstrap over repeats.
"""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

from graspsim.jsonfile import json_ready
from graspsim.learn.active import STRATEGIES, TestPlanner
from graspsim.learn.classifiers import make_classifier
from graspsim.learn.dataset import LabelledGrasps
from graspsim.learn.experiment import (
    agreed_threshold,
    split_thirds,
    surrogate_labels,
    truth_labels,
)
from graspsim.learn.kdtree import KDTreePartition
from graspsim.learn.trust import oriented, selection_summary, surrogate_labels_of
from graspsim.schema import SUCCESS_THRESHOLD


def replay_runs(grasps: LabelledGrasps, *, surrogate: str, threshold: float,
                higher_is_success: bool = False, budgets=(100,), batch_size: int = 50,
                target: float = 0.9, delta: float = 0.1, repeats: int = 20, seed: int = 0,
                classifier: str = "global_lr", bin_size: int = 30,
                certify_fraction: float = 0.5, strategies=("active", "random"),
                success_threshold: float = SUCCESS_THRESHOLD,
                prediction_cutoff: float = 0.5, threshold_override: bool = False) -> dict:
    """Per (strategy, budget): the list over repeats of ``((accepted, true accepted), held
    out, spent)``; a repeat whose pool has one surrogate class is skipped (``"skipped"``). The
    truth is the table's own success threshold where it carries one
    (:func:`graspsim.learn.experiment.agreed_threshold`)."""
    success_threshold = agreed_threshold(grasps, success_threshold, threshold_override)
    for name in strategies:
        if name not in STRATEGIES:
            raise ValueError(f"unknown strategy {name!r}; choose from {list(STRATEGIES)}")
    table = oriented(grasps, higher_is_success)
    cut = -threshold if higher_is_success else threshold
    truth = truth_labels(table.success_rate, success_threshold)
    runs = {(s, int(b)): [] for s in strategies for b in budgets}
    skipped = 0
    for repeat in range(repeats):
        rows = split_thirds(table.n_rows, repeat, seed)
        held = rows["test"]
        pool = np.concatenate([rows["train"], rows["calibration"]])
        X_pool, X_held = table.features[pool], table.features[held]
        y_pool = surrogate_labels(table.energy[pool], cut)
        if y_pool.min() == y_pool.max():
            skipped += 1
            continue
        with threadpool_limits(limits=1):
            model = make_classifier(classifier, bin_size=bin_size,
                                    random_state=repeat).fit(X_pool, y_pool)
            pred_pool = model.predict_proba(X_pool)[:, 1] >= prediction_cutoff
            pred_held = model.predict_proba(X_held)[:, 1] >= prediction_cutoff
        partition = KDTreePartition(bin_size=bin_size).fit(X_pool)
        leaves_pool, leaves_held = partition.apply(X_pool), partition.apply(X_held)
        truth_pool, truth_held = truth[pool], truth[held]
        for b in budgets:
            for k, name in enumerate(strategies):
                planner = TestPlanner(leaves_pool, pred_pool, budget=int(b),
                                      n_leaves=partition.n_leaves_, target=target, delta=delta,
                                      batch_size=batch_size, certify_fraction=certify_fraction,
                                      strategy=name, random_state=[seed, repeat, int(b), k],
                                      features=X_pool)
                certificate = planner.run(truth_pool.__getitem__)
                accept = certificate.accept(leaves_held, pred_held)
                runs[(name, int(b))].append(((int(accept.sum()),
                                              int((accept & truth_held).sum())),
                                             len(held), planner.spent))
    return {"runs": runs, "skipped": skipped}


def replay_records(grasps: LabelledGrasps, *, surrogate: str, threshold: float,
                   higher_is_success: bool = False, target: float = 0.9, delta: float = 0.1,
                   classifier: str = "global_lr", **options) -> list[dict]:
    """The JSON-ready records of :func:`replay_runs` (see the module docstring); each record
    also carries ``coverage_by_repeat`` for :func:`coverage_ratio`."""
    out = replay_runs(grasps, surrogate=surrogate, threshold=threshold,
                      higher_is_success=higher_is_success, target=target, delta=delta,
                      classifier=classifier, **options)
    records = []
    for (strategy, budget), runs in out["runs"].items():
        labels = {"strategy": strategy, "budget": budget, "classifier": classifier,
                  **surrogate_labels_of(surrogate, threshold, higher_is_success)}
        records.append(json_ready({
            **selection_summary([(r[0], r[1]) for r in runs], labels, target=target,
                                delta=delta, skipped=out["skipped"]),
            "spent": float(np.mean([r[2] for r in runs])) if runs else float("nan"),
            "coverage_by_repeat": [round(n / size, 6) for (n, _), size, _ in runs]}))
    return records


def coverage_ratio(records: list[dict], budget: int, numerator: str = "active",
                   denominator: str = "random", n_boot: int = 2000, seed: int = 0) -> dict:
    """Mean coverage of ``numerator`` over ``denominator`` at ``budget``, with the 5-95% range of
    a paired bootstrap over repeats (``None`` where the denominator's coverage is 0)."""
    by = {(r["strategy"], r["budget"]): r for r in records}
    a = np.asarray(by[(numerator, budget)]["coverage_by_repeat"], dtype=np.float64)
    b = np.asarray(by[(denominator, budget)]["coverage_by_repeat"], dtype=np.float64)
    if len(a) != len(b):
        raise ValueError("the strategies were not replayed on the same repeats")
    if not len(a):  # every repeat skipped (one surrogate class in the pool)
        return {"budget": budget, "numerator": numerator, "denominator": denominator,
                "ratio": None, "ratio_p05": None, "ratio_p95": None, "repeats": 0}
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(a), size=(n_boot, len(a)))
    num, den = a[draws].mean(axis=1), b[draws].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = np.where(den > 0, num / den, np.nan)
    ratio = float(a.mean() / b.mean()) if b.mean() > 0 else None
    finite = boot[np.isfinite(boot)]
    low, high = (np.percentile(finite, [5, 95]) if len(finite) else (np.nan, np.nan))
    return {"budget": budget, "numerator": numerator, "denominator": denominator,
            "ratio": ratio, "ratio_p05": None if np.isnan(low) else float(low),
            "ratio_p95": None if np.isnan(high) else float(high),
            "repeats": len(a)}
