"""Column names, their values and the success rule shared by the scoring, dataset and learning
stages.

One place for the names, so that a dataset written by ``graspsim generate`` can be read by
``graspsim evaluate`` without a mapping. Units are given beside each name.
"""

from __future__ import annotations

import numpy as np

#: The thesis' eleven grasp metrics (Table 3.1), in its order.
METRIC_NAMES: tuple[str, ...] = (
    "equilateralness",          # 0..1, contact-triangle shape
    "grasp_volume",             # cm^3, fingertip/palm prism (0..~669)
    "finger_extension",         # 0..1, mean proximal flexion
    "finger_spread",            # 0..1, spread / pi
    "finger_limit",             # 0..1, distance of finger joints from their limits
    "parallel_symmetry",        # 0..0.5, grasp-centre offset along the principal axis / extent
    "perpendicular_symmetry",   # 0..0.5, offset across the principal axis / extent
    "volume_enclosed",          # 0..1, fraction of object volume inside the hand's hull
    "skewness",                 # degrees 0..180, approach axis vs principal axis
    "epsilon",                  # dimensionless 0..1, Ferrari-Canny L1 (6-D)
    "wrench_volume",            # dimensionless 0..2^6, 6-D GWS volume
)

#: GraspIt!-style energies, lower is better (see graspsim.scoring).
ENERGY_NAMES: tuple[str, ...] = (
    "contact",
    "potential_quality",
    "guided_potential_quality",
    "autograsp_quality",
)

#: Dataset column of each energy.
ENERGY_COLUMNS: tuple[str, ...] = tuple(f"energy_{name}" for name in ENERGY_NAMES)

#: The surrogate label's column: GraspIt!'s contact energy ("Hand Contacts", the planner's
#: default), mm-scaled and spread over tens, the scale the thesis' thresholds of 20, 30 and 40
#: fit. The guided potential-quality energy is negative (-epsilon) at every force closure, so
#: those thresholds would call every force-closure grasp a success, the top pinch of a tall box
#: that slips out included; it stays in the dataset for ``--surrogate`` to choose.
SURROGATE_COLUMN = "energy_contact"

#: The ground truth's column: fraction of valid shake trials that held, 0..1.
TRUTH_COLUMN = "success_rate"

#: A shake trial's status (:class:`graspsim.sim.TrialOutcome`; columns ``trial_status``,
#: ``nominal_status``, and the counts ``n_<status>``): success and failure are valid trials.
TRIAL_STATUSES: tuple[str, ...] = ("success", "failure", "unstable", "invalid")

#: A dataset record's status (column ``status``; :mod:`graspsim.data.record` says each).
RECORD_STATUSES: tuple[str, ...] = ("ok", "unlabelled", "unsampled", "error", "untested")
#: The statuses of the records a dataset rejects (its rejected file): not ok, not untested.
REJECTED_STATUSES: tuple[str, ...] = ("unlabelled", "unsampled", "error")

#: The success rule's default threshold: a grasp holds when at least this share of its valid
#: trials held (the thesis: 8 of 10). A dataset carries its own (its manifest's ``[shake]
#: success_threshold``); this is the default of every signature that takes one, and of a table
#: that carries none (a CSV).
SUCCESS_THRESHOLD = 0.8

#: Slack of the success rule: a rate a rounding error short of the threshold still holds. Rates
#: are k/n for a few trials n, so a real shortfall (of 0.8 = 4/5, say: at least 1/(5 n)) is
#: far larger.
SUCCESS_TOLERANCE = 1e-9


def held(success_rate, threshold: float):
    """The ground truth's success rule: ``success_rate >= threshold`` (within
    :data:`SUCCESS_TOLERANCE`), elementwise: a numpy bool for a number, a bool array for an
    array of rates (NaN, a rate without valid trials, is never held)."""
    return np.asarray(success_rate, dtype=float) >= threshold - SUCCESS_TOLERANCE


def label_settled(successes: int, failures: int, remaining: int, threshold: float) -> bool:
    """Whether the label of a grasp with ``successes`` and ``failures`` valid trials so far can
    no longer change, whatever its ``remaining`` trials give (success, failure or unstable /
    invalid, which leave the rate's denominator): the sequential decision's stopping rule.
    Not settled while no trial is valid (every remaining one may be invalid: no label)."""
    if successes + failures == 0:
        return remaining == 0
    lowest = successes / (successes + failures + remaining)  # the rest all fail
    # the rest all hold (all invalid gives successes / (successes + failures), never more)
    highest = (successes + remaining) / (successes + failures + remaining)
    return bool(held(lowest, threshold)) or not bool(held(highest, threshold))
