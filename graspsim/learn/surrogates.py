"""The surrogate columns of a graspsim dataset: which way is success, and where the line is
(derived from the registry, :mod:`graspsim.surrogates`).

Each surrogate label is "success when the column is below (or above) its threshold". The
directions and thresholds are the scorers' own definitions, not fitted to the ground truth:

- ``energy_contact``: GraspIt!'s contact energy, lower is better; 30, the thesis' table setting
  (it reports 20, 30 and 40).
- ``energy_potential_quality``, ``energy_guided_potential_quality``: GraspIt!'s potential-quality
  energies are negative exactly at force closure (``-epsilon``) and positive otherwise; below 0.
- ``energy_autograsp_quality``: the negated autoGrasp quality (volume-weighted epsilon), 0 without
  force closure; below 0.
- ``epsilon``, ``wrench_volume``: the Ferrari-Canny epsilon and the grasp wrench space's volume,
  higher is better, 0 without force closure; above 0.

- ``nominal_held``: the unperturbed shake trial alone (``[shake] nominal_trial``, one trial's
  cost beside the ten labelled ones), 1 when it held, else 0; above 0.5.

So every analytic surrogate but the contact energy reads "force closure" in its own units; the
contact energy reads how close the fingers' virtual contacts are to the surface; the nominal
trial is a cheap *simulated* surrogate, the same protocol without its perturbations.
"""

from __future__ import annotations

from dataclasses import dataclass

from graspsim.errors import ConfigError
from graspsim.schema import METRIC_NAMES
from graspsim.surrogates import REGISTRY


@dataclass(frozen=True)
class Surrogate:
    """A surrogate column: success is ``column < threshold`` (or ``>`` when higher_is_success)."""

    column: str
    threshold: float
    higher_is_success: bool
    meaning: str


#: The documented surrogates, derived from the registry (:mod:`graspsim.surrogates`).
SURROGATES = {s.column: Surrogate(s.column, s.threshold, s.higher_is_success, s.meaning)
              for s in REGISTRY}


def surrogate(column: str, threshold: float | None = None,
              higher_is_success: bool | None = None) -> Surrogate:
    """The documented surrogate ``column``, its threshold or direction overridden where given;
    a column without a documented definition needs both (ConfigError naming the fix)."""
    known = SURROGATES.get(column)
    if known is None:
        if threshold is None:
            raise ConfigError(f"surrogate {column!r} has no documented threshold (documented: "
                              f"{', '.join(SURROGATES)}): pass --threshold (and "
                              "--higher-is-success if higher values are better)")
        return Surrogate(column, float(threshold), bool(higher_is_success), "given")
    return Surrogate(
        column, known.threshold if threshold is None else float(threshold),
        known.higher_is_success if higher_is_success is None else bool(higher_is_success),
        known.meaning if threshold is None and higher_is_success is None else "given")


def default_features(given, surrogate_column: str) -> tuple[str, ...]:
    """``given`` feature columns, or (None) the eleven metrics less one used as the surrogate
    (epsilon, wrench volume)."""
    if given is not None:
        return tuple(given)
    return tuple(name for name in METRIC_NAMES if name != surrogate_column)
