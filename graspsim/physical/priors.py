"""What GRASPA does not record about its fingertips, as a prior sampled per trial.

The Franka Hand's stock fingertips are not on record in GRASPA, and no published value of their
compliance was found: rigid plastic and rubbery pads hold differently. So each trial's pads are,
with the setup's probability (``ReplaySetup.soft_prior``; even odds for the candidate that
samples every unknown jointly), compliant, with MuJoCo's default soft contact on the object
(:data:`graspsim.physical.replay.SOFT_CONTACT`, a 20 ms time constant), and otherwise graspsim's
stiff 4 ms. The draw of trial i comes from its own stream (``default_rng([seed, i,
SOFT_STREAM])``), apart from the trial's perturbation, which stays ``default_rng([seed, i])``
either way: the same trial with softer pads, not another trial. With the collision reflex's
prior (:mod:`graspsim.physical.reflex`) and the camera-robot error's spread as the per-trial
noise, the simulated rate is a probability over what is not known.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: The seed stream of the fingertip draws, apart from the trials' and the reflex's.
SOFT_STREAM = 1_000_033


def soft_trials(trials: int, probability: float, seed: int) -> list[bool]:
    """Which of ``trials`` trials have compliant pads: each with ``probability``."""
    return [np.random.default_rng([seed, i, SOFT_STREAM]).random() < probability
            for i in range(trials)]


def run_trials(runner, grasp, indices: list[int], seed: int) -> list:
    """Outcomes of the trials ``indices`` of ``grasp`` on ``runner``, each perturbed as
    :meth:`graspsim.sim.rollout.TrialRunner.shake` perturbs trial i (``default_rng([seed,
    i])``)."""
    from graspsim.sim.trajectory import perturbation

    if not indices:
        return []
    model, hand, palm = runner.grasp_model(grasp)
    prepared = [runner.prepare(grasp, model, hand, palm,
                               perturbation(np.random.default_rng([seed, i]), runner.config))
                for i in indices]
    return runner.run(prepared, min(len(prepared), 2))


def with_trials(result, replaced: dict):
    """``result`` (a ShakeResult) with the outcomes of ``replaced`` (trial index -> outcome) in
    their places, and its success rate and label recomputed."""
    from graspsim.sim.rollout import rate_and_label

    trials = [replaced.get(i, o) for i, o in enumerate(result.trials)]
    rate, label = rate_and_label(trials, result.config.success_threshold)
    return dataclasses.replace(result, trials=trials, success_rate=rate, label=label)
