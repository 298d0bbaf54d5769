"""Franka's collision reflex, as a prior over what GRASPA does not record.

A Panda stops itself when the force it estimates at the hand passes its collision thresholds
(:data:`graspsim.physical.board.REFLEX_FORCE`, 20 N with ``franka_control``'s defaults in
franka_ros), and the motion it was executing is aborted: an approach that meets the board with
millimetres still to go ends there, in an error, and the grasp is not lifted. Whether
GRASPA-test's grasp server kept those defaults (many labs raise them for contact-rich tasks) is
not recorded, so the replay treats it as unknown: each trial whose commanded approach would press
the hand more than :data:`REFLEX_DEPTH` into the board (the arm, position-controlled and stiff,
reaches 20 N within about that: Franka's joint impedance of a few thousand N m/rad gives an
end-effector stiffness of the order of 10^4 N/m) is, with the setup's probability that the
reflex was armed at its defaults (``ReplaySetup.reflex``; :data:`REFLEX_PRIOR`, even odds, for
GRASPA's Panda), a trial that never lifted the object. The board only: an object the palm meets
can slide or tip, so the force there need not reach the threshold.
"""

from __future__ import annotations

import numpy as np

#: How far past contact (m) the commanded approach may press the hand into the board before the
#: arm's stiffness puts the reflex's 20 N on it.
REFLEX_DEPTH = 0.002
#: The probability that GRASPA's Panda ran with Franka's default collision thresholds: nothing
#: on record either way (even odds).
REFLEX_PRIOR = 0.5
#: The seed stream of the reflex draws, apart from the trials' own perturbations.
REFLEX_STREAM = 1_000_003


def pressing_trials(runner, grasp, trials: int, seed: int) -> list[bool]:
    """For each of ``trials`` perturbed trials (seeded as the runner seeds them), whether its
    commanded pose (before any stop) puts the hand more than :data:`REFLEX_DEPTH` into the
    board."""
    from graspsim.physical.impossible import board_depth, box_corners, hand_boxes, trial_poses

    corners = box_corners(hand_boxes(runner.scene, grasp))
    commanded = trial_poses(runner, grasp, trials, seed, reach=False)[:trials]
    return [board_depth(corners, close) > REFLEX_DEPTH for _, close in commanded]


def reflexes(pressing: list[bool], probability: float, seed: int) -> list[bool]:
    """Which trials the reflex stopped: each pressing trial with ``probability``, drawn from its
    own stream (``default_rng([seed, i, REFLEX_STREAM])``), so a trial's draw does not depend on
    the others."""
    return [bool(p) and np.random.default_rng([seed, i, REFLEX_STREAM]).random() < probability
            for i, p in enumerate(pressing)]


def with_reflexes(result, stopped: list[bool]):
    """``result`` (a ShakeResult) with each valid trial the reflex ``stopped`` a failure that
    never lifted the object, and its success rate and label recomputed
    (:func:`graspsim.physical.priors.with_trials`)."""
    import dataclasses

    from graspsim.physical.priors import with_trials

    return with_trials(result, {
        i: dataclasses.replace(o, status="failure", failure_mode="never_lifted",
                               failure_phase="lift", failure_time=None,
                               reason="Franka's collision reflex stopped the approach on the "
                               "board (ReplaySetup.reflex)")
        for i, (o, stop) in enumerate(zip(result.trials, stopped, strict=True))
        if stop and o.valid})
