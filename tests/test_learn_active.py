"""The ground-truth test planner on pools whose answer is known in closed form, its replay, and
``graspsim active``."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from graspsim.cli import main
from graspsim.learn.active import TestPlanner, passing_count
from graspsim.learn.active_replay import coverage_ratio, replay_records
from graspsim.learn.guarantee import fixed_sequence_test, precision_lower_bound
from graspsim.learn.synthetic import make_surrogate_grasps


def _pool(leaf_precision, per_leaf, rng):
    """Every grasp predicted a success; leaf ``l`` holds ``per_leaf`` of them, each truly a
    success with probability ``leaf_precision[l]`` (so a region's true precision is the mean of
    its leaves' precisions: every leaf holds as many predicted successes)."""
    leaves = np.repeat(np.arange(len(leaf_precision)), per_leaf)
    truth = rng.uniform(size=len(leaves)) < np.asarray(leaf_precision)[leaves]
    return leaves, np.ones(len(leaves), dtype=bool), truth


def test_passing_count_is_the_bound_reaching_the_target():
    for n in (22, 40, 75):
        k = passing_count(n, 0.9, 0.1)
        assert precision_lower_bound(k, n, 0.1) >= 0.9 > precision_lower_bound(k - 1, n, 0.1)
    assert passing_count(21, 0.9, 0.1) == 22  # 0.9 ** 21 > 0.1: no count can certify
    assert passing_count(22, 0.9, 0.1) == 22  # all 22 correct: 0.9 ** 22 = 0.098


def test_plan_roles_budget_and_certification_sample():
    rng = np.random.default_rng(0)
    leaves, predicted, truth = _pool([1.0, 1.0, 1.0] + [0.5] * 7, 40, rng)
    predicted[::7] = False  # some predicted failures, which the active plan never tests
    planner = TestPlanner(leaves, predicted, budget=100, batch_size=20, random_state=1)
    batches = []
    while True:
        batch, role = planner.next_batch()
        if not len(batch):
            break
        if role == "explore" and batches and batches[-1][1] == "explore":
            assert len(batch) <= 20
        batches.append((batch, role))
        planner.record(batch, truth[batch])
    roles = [role for _, role in batches]
    assert roles == sorted(roles, key=["explore", "certify"].index)  # explore, then certify
    explored = np.concatenate([b for b, r in batches if r == "explore"])
    certified = np.concatenate([b for b, r in batches if r == "certify"])
    assert len(explored) == 50 and 0 < len(certified) <= 50
    assert len(np.unique(np.concatenate([explored, certified]))) == planner.spent
    # exploration and certification draw from disjoint, label-free halves of the pool
    assert not planner.certify_part[explored].any() and planner.certify_part[certified].all()
    assert predicted[explored].all() and predicted[certified].all()
    certificate = planner.certify()
    region = certificate.leaf_order[:certificate.candidate_leaves]
    assert np.isin(leaves[certified], region).all()  # drawn inside the candidate region
    accepted = np.flatnonzero(certificate.leaf_accepted)
    assert set(accepted) <= {0, 1, 2} and len(accepted) > 0  # only the perfect leaves
    assert certificate.accept(leaves, predicted).sum() == predicted[
        np.isin(leaves, accepted)].sum()
    with pytest.raises(ValueError, match="not proposed"):
        planner.record([int(np.flatnonzero(planner.role == "")[0])], [True])


def test_active_certifies_more_than_random_on_a_known_pool():
    """Three perfect leaves of ten: with 80 tests the active plan finds and certifies them far
    more often than random choice, which spends most tests elsewhere."""
    covered = {"active": 0, "random": 0}
    for seed in range(20):
        rng = np.random.default_rng(seed)
        leaves, predicted, truth = _pool([1.0, 1.0, 1.0] + [0.5] * 7, 40, rng)
        for strategy in covered:
            cert = TestPlanner(leaves, predicted, budget=80, strategy=strategy,
                               random_state=seed).run(lambda idx, t=truth: t[idx])
            assert set(np.flatnonzero(cert.leaf_accepted)) <= {0, 1, 2}
            covered[strategy] += int(cert.leaf_accepted.sum())
    assert covered["active"] >= 1.5 * covered["random"] and covered["active"] >= 30


@pytest.mark.parametrize("with_features", [False, True])
@pytest.mark.parametrize("strategy", ["active", "random"])
def test_the_certified_region_is_below_target_at_most_delta_of_the_time(strategy, with_features):
    """Leaves of true precision 0.97 and 0.8 (labels drawn afresh each run): a certified region
    mixing them can fall below 0.9; over 300 runs the share of certified regions whose true
    precision is below the target stays within delta (plus three binomial errors), although
    the active plan chooses its exploration tests by their labels, and (with features) ranks
    the leaves by a model fitted on those labels."""
    levels = np.array([0.97, 0.97, 0.8, 0.8, 0.8, 0.97, 0.8, 0.8])
    runs, violations = 300, 0
    for seed in range(runs):
        rng = np.random.default_rng([seed, 7])
        leaves, predicted, truth = _pool(levels, 40, rng)
        features = (levels[leaves] + rng.normal(0.0, 0.05, len(leaves)))[:, None] \
            if with_features else None
        cert = TestPlanner(leaves, predicted, budget=120, strategy=strategy, random_state=seed,
                           features=features).run(lambda idx, t=truth: t[idx])
        if cert.leaf_accepted.any():
            violations += levels[cert.leaf_accepted].mean() < 0.9
    assert violations / runs <= 0.1 + 3 * np.sqrt(0.1 * 0.9 / runs)


def test_planner_refuses_bad_parameters():
    leaves, predicted = np.zeros(10, dtype=int), np.ones(10, dtype=bool)
    for kwargs, message in ((dict(budget=0), "budget"), (dict(budget=5, strategy="greedy"),
                            "unknown strategy"), (dict(budget=5, target=1.0), "target"),
                            (dict(budget=5, certify_fraction=0.0), "certify_fraction")):
        with pytest.raises(ValueError, match=message):
            TestPlanner(leaves, predicted, **kwargs)
    with pytest.raises(ValueError, match="one length"):
        TestPlanner(leaves, predicted[:5], budget=5)
    planner = TestPlanner(leaves, predicted, budget=6, batch_size=2)
    planner.next_batch()
    with pytest.raises(RuntimeError, match="record the last exploration batch"):
        planner.next_batch()


def test_the_sequence_starts_where_the_region_holds_enough_tests():
    """The fixed-sequence test skips the prefixes below ``start``: one miss among the first
    leaf's 25 tests no longer ends the sequence before the region's 100 tests are pooled."""
    order = np.arange(4)
    n = np.array([25, 25, 25, 25])
    tp = np.array([24, 25, 25, 25])  # a miss in the first leaf
    assert fixed_sequence_test(order, tp, n, 0.9, 0.1) == (0, 0.0, 1)
    prefix, bound, tested = fixed_sequence_test(order, tp, n, 0.9, 0.1, start=3)
    assert (prefix, tested) == (4, 2) and bound == pytest.approx(
        float(precision_lower_bound(99, 100, 0.1)))
    # the planner starts at the smallest prefix of its candidate region holding 70% of the
    # region's certification tests
    leaves, predicted, truth = _pool([1.0, 0.95, 0.9, 0.95, 1.0, 0.9], 40,
                                     np.random.default_rng(0))
    planner = TestPlanner(leaves, predicted, budget=120, random_state=0)
    cert = planner.run(lambda idx: truth[idx])
    tp_cert, n_cert = planner._counts("certify")
    order = cert.leaf_order
    cum = np.cumsum(n_cert[order[:planner.candidate_leaves]])
    start = int(np.argmax(cum >= 0.7 * cum[-1])) + 1
    assert planner.candidate_leaves >= 2 and start > 1
    expected = fixed_sequence_test(order, tp_cert, n_cert, 0.9, 0.1,
                                   max_prefix=planner.candidate_leaves, start=start)
    assert (int(cert.leaf_accepted.sum()), cert.bound) == expected[:2]


def test_a_features_model_ranks_the_leaves_no_test_has_reached():
    """Truth rises with a feature; after exploration, leaves without a test are ranked by the
    model fitted on the tested ones, so the best untested leaf comes before the worst."""
    rng = np.random.default_rng(3)
    levels = np.linspace(0.3, 1.0, 12)
    leaves, predicted, truth = _pool(levels, 30, rng)
    x = (levels[leaves] + rng.normal(0.0, 0.02, len(leaves)))[:, None]
    planner = TestPlanner(leaves, predicted, budget=80, random_state=1, features=x)
    while True:
        batch, role = planner.next_batch()
        if role == "certify" or not len(batch):
            break
        planner.record(batch, truth[batch])
    tp, n = planner._counts("explore")
    prior = planner._feature_prior()
    assert prior is not None and np.corrcoef(prior, levels)[0, 1] > 0.9
    untested = np.flatnonzero(n == 0)
    if len(untested) >= 2:
        rank = {leaf: i for i, leaf in enumerate(planner.ranking())}
        best, worst = untested[np.argmax(levels[untested])], untested[np.argmin(levels[untested])]
        assert rank[best] < rank[worst]
    blind = TestPlanner(leaves, predicted, budget=80, random_state=1)
    assert blind._feature_prior() is None
    with pytest.raises(ValueError, match="features must be"):
        TestPlanner(leaves, predicted, budget=80, features=x[:5])


def test_active_certifies_a_quarter_more_than_random_on_the_half_trusted_table():
    """Issue 14's criterion at one budget on the table whose surrogate is right in half of the
    space (the README's 100-repeat figures: 2.2x at 300 tests, 5-95% 1.9-2.7)."""
    grasps = make_surrogate_grasps(1500, seed=1)
    records = replay_records(grasps, surrogate="energy_contact", threshold=30.0,
                             budgets=(300,), repeats=12, classifier="local_lr")
    ratio = coverage_ratio(records, 300, "active", "random")
    assert ratio["ratio"] is not None and ratio["ratio"] >= 1.25
    active = next(r for r in records if r["strategy"] == "active")
    assert active["precision"] > 0.9


def test_replay_on_the_half_trusted_table():
    grasps = make_surrogate_grasps(1200, seed=2)
    records = replay_records(grasps, surrogate="energy_contact", threshold=30.0,
                             budgets=(150,), repeats=6, classifier="global_lr",
                             strategies=("active", "random", "random_positive"))
    assert {r["strategy"] for r in records} == {"active", "random", "random_positive"}
    for r in records:
        assert r["budget"] == 150 and r["n_splits"] == 6 and 0 < r["spent"] <= 150
        assert 0.0 <= r["coverage"] <= 1.0 and len(r["coverage_by_repeat"]) == 6
        assert r["coverage"] == pytest.approx(np.mean(r["coverage_by_repeat"]), abs=1e-6)
    by = {r["strategy"]: r for r in records}
    assert by["active"]["coverage"] > max(0.05, by["random"]["coverage"])
    assert by["active"]["precision"] > 0.9
    ratio = coverage_ratio(records, 150, "active", "random_positive")
    assert ratio["repeats"] == 6 and (ratio["ratio"] is None or ratio["ratio"] > 0)


def test_cli_active_json_and_refusals(tmp_path, capsys):
    path = tmp_path / "grasps.parquet"
    pq.write_table(make_surrogate_grasps(400, seed=4).to_arrow(), path)
    assert main(["active", str(path), "--budget", "60,90", "--repeats", "2", "--classifier",
                 "global_lr", "--out", str(tmp_path / "a"), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    results, ratios = document["results"], document["ratios"]
    assert {(r["strategy"], r["budget"]) for r in results} == {
        (s, b) for s in ("active", "random") for b in (60, 90)}
    assert {"coverage", "precision", "violation_rate"} <= set(results[0])
    assert [q["budget"] for q in ratios] == [60, 90]
    assert json.loads((tmp_path / "a" / "active.json").read_text()) == document
    assert "| active | 60 |" in (tmp_path / "a" / "active.md").read_text()
    assert main(["active", str(path), "--budget", "60", "--strategies", "active,greedy"]) == 2
    assert "unknown ['greedy']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["active", str(path), "--budget", "0"])
    assert "budgets must be >= 1" in capsys.readouterr().err
