"""Sequential decision (``[shake] sequential_decision``): a grasp's trials stop once its label
can no longer change; the label is the one all the trials give."""

from __future__ import annotations

import itertools

import pytest

from graspsim.errors import ConfigError
from graspsim.schema import held, label_settled
from graspsim.sim import ShakeConfig, TrialRunner, reference_grasp, shake_scene
from graspsim.sim.outcome import TrialOutcome


def _labels_of_every_completion(successes, failures, remaining, threshold):
    """The labels (None: no valid trial) over every way the remaining trials can end."""
    labels = set()
    for rest in itertools.product(("success", "failure", "invalid"), repeat=remaining):
        s = successes + rest.count("success")
        valid = s + failures + rest.count("failure")
        labels.add(None if valid == 0 else bool(held(s / valid, threshold)))
    return labels


@pytest.mark.parametrize("threshold", [0.8, 0.5, 1.0, 0.1 * 7])  # 0.7000000000000001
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


class _Scripted(TrialRunner):
    """The rounds' bookkeeping alone: trial i "ends" as ``script[i]`` says (the physics of the
    rounds is tested on real grasps below); records each round's size."""

    def __init__(self, script, threshold=0.8):
        self.config = ShakeConfig(sequential_decision=True, success_threshold=threshold)
        self.script, self.rounds = script, []

    def run(self, prepared, nthread):
        self.rounds.append(len(prepared))
        return [TrialOutcome(self.script[i]) for i in prepared]


@pytest.mark.parametrize("script, rounds, label", [
    (["success"] * 10, [3, 3, 2], True),  # 8 of 10 once 8 held
    (["failure"] * 10, [3], False),  # three failures: at best 7 of 10
    # after 1 held and 2 failed, one more failure settles it (at best 7 of 10)
    (["success", "failure", "failure", "failure"] + ["success"] * 6, [3, 1], False),
    # 8 of 10 stays possible to the last trial: all of them run, one at a time at the end
    (["success", "failure", "success", "failure"] + ["success"] * 6, [3, 2, 1, 1, 1, 1, 1],
     True),
    # unstable and invalid trials leave the denominator: 7 held of 7 valid with 1 left settles
    (["success", "invalid", "unstable"] + ["success"] * 7, [3, 2, 2, 2], True),
    (["invalid"] * 10, [3, 2, 2, 1, 1, 1], None),  # no valid trial: every trial runs, no label
])
def test_rounds_are_the_fewest_trials_that_could_settle_the_label(script, rounds, label):
    runner = _Scripted(script)
    outcomes = runner.run_sequential(lambda i: i, len(script), 1)
    assert runner.rounds == rounds
    assert [o.status for o in outcomes] == script[:sum(rounds)]
    valid = [o for o in outcomes if o.valid]
    got = None if not valid else bool(held(sum(o.success for o in valid) / len(valid), 0.8))
    assert got == label
    full = [TrialOutcome(s) for s in script if s in ("success", "failure")]
    assert label == (None if not full else
                     bool(held(sum(o.success for o in full) / len(full), 0.8)))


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
