"""The surrogate registry (graspsim.surrogates) is the one place a surrogate is defined: the
record schema's columns and units, learn's documented surrogates and the physical comparison's
AUROC columns are all derived from it."""

from __future__ import annotations

from graspsim.data.record import COLUMNS, UNITS
from graspsim.learn.surrogates import SURROGATES, surrogate
from graspsim.physical.job import SURROGATES as PHYSICAL
from graspsim.schema import ENERGY_COLUMNS, METRIC_NAMES
from graspsim.scoring.score import GraspScore
from graspsim.surrogates import BY_COLUMN, REGISTRY, SCORED


def test_every_surrogate_is_a_record_column_with_the_registrys_unit():
    for s in REGISTRY:
        assert s.column in COLUMNS and UNITS[s.column] == s.unit, s.column
    # the energies are the registry's scored surrogates that are not metrics, in its order
    assert tuple(s.column for s in SCORED if s.column not in METRIC_NAMES) == ENERGY_COLUMNS


def test_learn_and_the_physical_comparison_read_the_registry():
    assert list(SURROGATES) == [s.column for s in REGISTRY]
    for s in REGISTRY:
        learned = surrogate(s.column)
        assert (learned.threshold, learned.higher_is_success, learned.meaning) == (
            s.threshold, s.higher_is_success, s.meaning)
    assert PHYSICAL == {s.column: s.higher_is_success for s in SCORED}
    assert "nominal_held" not in PHYSICAL  # the shake fills it: a replay has no nominal trial


def test_a_scored_surrogate_reads_its_value_from_the_score():
    import dataclasses

    score = GraspScore(**{f.name: None for f in dataclasses.fields(GraspScore)})
    score = dataclasses.replace(score, energies={"contact": 12.5}, metrics={"epsilon": 0.1})
    assert BY_COLUMN["energy_contact"].value(score) == 12.5
    assert BY_COLUMN["epsilon"].value(score) == 0.1
    assert BY_COLUMN["nominal_held"].value(score) is None
