"""Sequential decision (``[shake] sequential_decision``): a grasp's trials stop once its label
can no longer change; the label is the one all the trials give."""

from __future__ import annotations

import itertools

import pytest

from graspsim.errors import ConfigError
from graspsim.schema import held, label_settled
from graspsim.sim import ShakeConfig, TrialRunner, reference_grasp, shake_scene


def _labels_of_every_completion(successes, failures, remaining, threshold):
    """The labels (None: no valid trial) over every way the remaining trials can end."""
    labels = set()
    for rest in itertools.product(("success", "failure", "invalid"), repeat=remaining):
        s = successes + rest.count("success")
        valid = s + failures + rest.count("failure")
        labels.add(None if valid == 0 else bool(held(s / valid, threshold)))
    return labels


@pytest.mark.parametrize("threshold", [0.8, 0.5, 1.0])
def test_a_label_is_settled_exactly_when_no_way_the_remaining_trials_end_can_change_it(
        threshold):
    for n in range(0, 7):
        for successes in range(n + 1):
            for failures in range(n - successes + 1):
                remaining = n - successes - failures
                settled = len(_labels_of_every_completion(successes, failures, remaining,
                                                          threshold)) == 1
                assert label_settled(successes, failures, remaining, threshold) == settled, \
                    (successes, failures, remaining, threshold)


def test_hand_solved_cases_of_the_thesis_rule():
    assert label_settled(8, 0, 2, 0.8)  # 8 of 10 even if both fail
    assert not label_settled(7, 0, 3, 0.8)
    assert label_settled(0, 3, 7, 0.8)  # at best 7 of 10
    assert not label_settled(0, 2, 8, 0.8)  # 8 of 10 is still possible
    # 4 held, 1 failed, 1 left: a failure gives 4/6, an invalid trial 4/5 = 0.8: not settled
    assert not label_settled(4, 1, 1, 0.8)
    assert not label_settled(0, 0, 3, 0.8) and label_settled(0, 0, 0, 0.8)


@pytest.mark.parametrize("grasp_name, trials_run", [("wrap", 5), ("beside", 2)])
def test_the_label_is_that_of_all_trials_from_the_first_trials_alone(grasp_name, trials_run):
    config = ShakeConfig.preset("lean")
    grasp = reference_grasp("soda_can", grasp_name)
    scene = shake_scene("soda_can", config.scene)
    full = TrialRunner(scene, config).shake(grasp, trials=6, seed=3, nthread=1,
                                            with_closed=False)
    sequential_config = ShakeConfig.preset("lean", sequential_decision=True)
    early = TrialRunner(scene, sequential_config).shake(grasp, trials=6, seed=3, nthread=1,
                                                        with_closed=False)
    assert early.label == full.label
    assert len(early.trials) == trials_run < len(full.trials) == 6
    # the trials run are the full run's first ones, perturbed and ended alike
    for a, b in zip(early.trials, full.trials, strict=False):
        assert a.perturbation == b.perturbation
        assert (a.status, a.slip_total) == (b.status, b.slip_total)
    assert early.success_rate == (1.0 if grasp_name == "wrap" else 0.0)


def test_the_setting_keeps_the_config_hash_when_off_and_refuses_a_non_boolean():
    assert "sequential_decision" not in ShakeConfig().to_dict()
    assert ShakeConfig(sequential_decision=True).to_dict()["sequential_decision"] is True
    assert ShakeConfig.from_dict({"sequential_decision": True}).sequential_decision
    with pytest.raises(ConfigError, match="sequential_decision must be true or false"):
        ShakeConfig(sequential_decision="yes")
