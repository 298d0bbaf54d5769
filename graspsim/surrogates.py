"""The surrogate registry: every cheap label graspsim records beside the shake, in one place.

A surrogate is a column of a dataset record whose value a grasp gets without its ten shake
trials, and a rule that reads it as a label: success when the column is below its ``threshold``
(above, when ``higher_is_success``). Each entry names the column, its unit, its direction and
threshold (the scorer's own definition, never fitted to the ground truth), what it means, the
record column's description, and where its value comes from (``from_score``: the attribute of a
:class:`graspsim.scoring.GraspScore`, ``energies.contact`` or ``metrics.epsilon``; empty for a
column the shake fills, such as ``nominal_held``).

From it are derived: the record schema's columns and units of the surrogates
(:mod:`graspsim.data.record`), learn's documented surrogates
(:data:`graspsim.learn.surrogates.SURROGATES`: thresholds, directions) and the surrogates whose
AUROC ``graspsim physical compare`` reports. To add one: compute it in the scorer
(``GraspScore.energies`` or ``metrics``), add its entry here; ``tests/test_surrogates.py``
checks that the schema, learn and the physical comparison see it.
No imports: every stage may read it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SurrogateColumn:
    """One surrogate (module docstring)."""

    column: str
    unit: str
    higher_is_success: bool
    threshold: float
    meaning: str
    description: str
    from_score: str = ""

    def value(self, score):
        """The column's value in a GraspScore (``from_score``), or None for a shake column."""
        if not self.from_score:
            return None
        group, _, name = self.from_score.partition(".")
        return getattr(score, group)[name]


#: The registry, in the record's column order.
REGISTRY: tuple[SurrogateColumn, ...] = (
    SurrogateColumn("energy_contact", "mm", False, 30.0,
                    "virtual contacts near the surface (thesis: < 30)",
                    "GraspIt! energy contact, lower is better", "energies.contact"),
    SurrogateColumn("energy_potential_quality", "1", False, 0.0,
                    "force closure (negative: -epsilon)",
                    "GraspIt! energy potential_quality, lower is better",
                    "energies.potential_quality"),
    SurrogateColumn("energy_guided_potential_quality", "1", False, 0.0,
                    "force closure (negative: -epsilon)",
                    "GraspIt! energy guided_potential_quality, lower is better",
                    "energies.guided_potential_quality"),
    SurrogateColumn("energy_autograsp_quality", "1", False, 0.0,
                    "force closure (negated quality)",
                    "GraspIt! energy autograsp_quality, lower is better",
                    "energies.autograsp_quality"),
    SurrogateColumn("epsilon", "1", True, 0.0, "force closure (Ferrari-Canny epsilon > 0)",
                    "thesis metric epsilon", "metrics.epsilon"),
    SurrogateColumn("wrench_volume", "1", True, 0.0, "force closure (wrench-space volume > 0)",
                    "thesis metric wrench_volume", "metrics.wrench_volume"),
    SurrogateColumn("nominal_held", "1", True, 0.5,
                    "the unperturbed trial held (one simulated trial)",
                    "[shake] nominal_trial: 1 when the unperturbed trial held, else 0 (also when "
                    "it was unstable or invalid: see nominal_status); a cheap surrogate"),
)
BY_COLUMN = {s.column: s for s in REGISTRY}
#: The surrogates a scorer computes (the rest the shake fills).
SCORED: tuple[SurrogateColumn, ...] = tuple(s for s in REGISTRY if s.from_score)
