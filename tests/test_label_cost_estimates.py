"""The label-cost benchmark's resampled agreements against exhaustive enumeration.

``experiments/benchmarks/label_cost.py`` pools a grasp's trials and computes, with
hypergeometric chances, how often a fresh run of n of them is labelled a success and how often
two disjoint runs agree. Small pools can be enumerated exactly, run by run.
"""

from __future__ import annotations

import importlib.util
import itertools
import math

import numpy as np
import pytest

from graspsim.paths import EXPERIMENTS_DIR

_SPEC = importlib.util.spec_from_file_location(
    "label_cost", EXPERIMENTS_DIR / "benchmarks" / "label_cost.py")
label_cost = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(label_cost)


def _labelled(run) -> bool:
    return sum(run) >= math.ceil(0.8 * len(run) - 1e-9)


@pytest.mark.parametrize("pool_size, held, n", [(10, 8, 5), (12, 9, 5), (9, 7, 4)])
def test_the_chance_of_a_success_label_is_the_share_of_runs_drawn_from_the_pool(pool_size, held,
                                                                                 n):
    pool = [1] * held + [0] * (pool_size - held)
    runs = list(itertools.combinations(pool, n))
    exact = sum(_labelled(r) for r in runs) / len(runs)
    assert label_cost._held_chance(pool_size, held, n) == pytest.approx(exact, abs=1e-12)


@pytest.mark.parametrize("pool_size, held, n", [(10, 8, 5), (11, 7, 5), (9, 6, 4)])
def test_two_disjoint_runs_agree_as_often_as_enumeration_says(pool_size, held, n):
    pool = [1] * held + [0] * (pool_size - held)
    agree = total = 0
    for first in itertools.combinations(range(pool_size), n):
        rest = [k for k in range(pool_size) if k not in first]
        for second in itertools.combinations(rest, n):
            a = _labelled([pool[k] for k in first])
            b = _labelled([pool[k] for k in second])
            agree += a == b
            total += 1
    assert label_cost._disjoint_agreement(pool_size, held, n) == pytest.approx(agree / total,
                                                                               abs=1e-12)


def test_resampled_agreements_of_grasps_that_always_or_never_hold():
    """(rate, label, seconds, trial successes) per grasp and run, as shake_task returns them."""
    def run(outcomes):
        return [(None, None, 0.0, list(o)) for o in outcomes]

    always, never = [True] * 10, [False] * 10
    refs = [run([always, never]) for _ in range(3)]
    fasts = [run([[True] * 5, [False] * 5]) for _ in range(2)]
    out = label_cost.resampled_agreements(refs, fasts, 10, 5, np.random.default_rng(0))
    assert out["noise_floor_agreement"] == out["label_agreement"] == 1.0
    assert out["gap"] == 0.0 and out["n_grasps"] == 2
    flipped = [run([[False] * 5, [True] * 5]) for _ in range(2)]  # every label the other way
    assert label_cost.resampled_agreements(refs, flipped, 10, 5,
                                           np.random.default_rng(0))["label_agreement"] == 0.0


@pytest.mark.parametrize("pool_size, held, n, m", [(12, 9, 3, 5), (11, 8, 4, 5), (10, 6, 5, 3)])
def test_disjoint_runs_of_different_lengths_agree_as_often_as_enumeration_says(pool_size, held,
                                                                              n, m):
    """A run of n trials (its own 0.8 rule) against a disjoint run of m: the trial count's share
    of a protocol's disagreement with the reference (``trials_only_agreement``)."""
    pool = [1] * held + [0] * (pool_size - held)
    agree = total = 0
    for first in itertools.combinations(range(pool_size), n):
        rest = [k for k in range(pool_size) if k not in first]
        for second in itertools.combinations(rest, m):
            agree += _labelled([pool[k] for k in first]) == _labelled([pool[k] for k in second])
            total += 1
    assert label_cost._disjoint_agreement(pool_size, held, n, m) == pytest.approx(
        agree / total, abs=1e-12)
    assert label_cost._disjoint_agreement(pool_size, held, n, m) == pytest.approx(
        label_cost._disjoint_agreement(pool_size, held, m, n), abs=1e-12)


def test_resampled_agreements_split_by_object_and_by_the_trial_count():
    def run(outcomes):
        return [(None, None, 0.0, list(o)) for o in outcomes]

    always, never, marginal = [True] * 10, [False] * 10, [True] * 7 + [False] * 3
    refs = [run([always, always, never, marginal]) for _ in range(3)]
    # the second grasp (a cup) has 2 valid protocol trials per run: too few to fill a run of 6,
    # so it is left out, and the names of the grasps after it must stay with their grasps
    fasts = [run([[True] * 6, [False] * 2, [False] * 6, [True] * 4 + [False] * 2])
             for _ in range(2)]
    out = label_cost.resampled_agreements(refs, fasts, 10, 6, np.random.default_rng(0),
                                          objects=["can", "cup", "can", "remote"])
    assert out["n_grasps"] == 3 and set(out["per_object"]) == {"can", "remote"}
    assert out["per_object"]["can"] == {"noise_floor_agreement": 1.0, "label_agreement": 1.0,
                                        "n_grasps": 2}
    remote = out["per_object"]["remote"]
    # the pooled marginal grasp: 21 of 30 reference trials held, 8 of 12 of the protocol's
    assert remote["noise_floor_agreement"] == pytest.approx(
        label_cost._disjoint_agreement(30, 21, 10), abs=1e-4)
    u_ref, u_fast = label_cost._held_chance(30, 21, 10), label_cost._held_chance(12, 8, 6)
    assert remote["label_agreement"] == pytest.approx(
        u_ref * u_fast + (1 - u_ref) * (1 - u_fast), abs=1e-4)
    assert out["trials_only_agreement"] == pytest.approx(
        (2 + label_cost._disjoint_agreement(30, 21, 6, 10)) / 3, abs=1e-4)
