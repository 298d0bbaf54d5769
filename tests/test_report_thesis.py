"""The thesis' typed numbers, the findings' rules on constructed results, side-by-side tables."""

import csv
import io
import json
import math

import numpy as np
import pytest

from graspsim.learn import ExperimentConfig, ExperimentResult
from graspsim.report.tables import comparison_4_1, comparison_a_1
from graspsim.report.thesis import (
    DOES_NOT_HOLD,
    HOLDS,
    THESIS_SECONDS_PER_SPLIT,
    THESIS_TABLE_4_1,
    THESIS_TABLE_A_1,
    UNDETERMINED,
    FindingNumbers,
    check_findings,
    findings_from_numbers,
    thesis_findings,
)

CLASSIFIERS = ("global_gp", "global_lr", "local_lr")
CUTOFFS = (None, 0.5, 0.9)


def test_thesis_tables_as_typed_from_the_thesis():
    assert list(THESIS_TABLE_4_1) == [None, 0.5, 0.6, 0.7, 0.8, 0.9]
    assert list(THESIS_TABLE_A_1) == [None, 0.5, 0.6, 0.7, 0.8, 0.9]
    assert THESIS_TABLE_4_1[None] == {c: 172.0 for c in CLASSIFIERS}
    assert THESIS_TABLE_4_1[0.5]["global_lr"] == 161.7
    assert THESIS_TABLE_4_1[0.9] == {"global_gp": 91.69, "global_lr": 72.84, "local_lr": 72.03}
    assert THESIS_TABLE_A_1[None]["global_lr"] == (0.8367, 0.6382)
    assert THESIS_TABLE_A_1[0.6]["global_gp"] == (0.8854, 0.5590)
    assert THESIS_TABLE_A_1[0.9]["local_lr"] == (0.8500, 0.2690)
    assert THESIS_SECONDS_PER_SPLIT == {"global_gp": 1.07, "global_lr": 0.171}


def test_every_finding_holds_on_the_thesis_numbers():
    findings = thesis_findings()
    assert [f.key for f in findings] == [
        "filtering_raises_precision", "predicted_falls", "gp_equals_lr_above_local",
        "lr_faster_than_gp",
    ]
    assert all(f.outcome == HOLDS for f in findings), [(f.key, f.evidence) for f in findings]
    gains = findings[0].numbers["classifiers"]
    assert gains["global_gp"]["gain"] == pytest.approx(0.8804 - 0.8348)
    assert gains["local_lr"]["gain"] == pytest.approx(0.8500 - 0.7892)
    assert "+4.6 pp" in findings[0].evidence
    assert findings[2].numbers["row_means"]["global_gp"] == pytest.approx(0.8670, abs=5e-5)
    assert findings[3].numbers["ratio"] == pytest.approx(1.07 / 0.171)


def _result(precision_tp_fp: dict, seconds: dict, n_splits: int = 4, n_test: int = 30):
    """An ExperimentResult whose every split has the given (TP, FP) per (cutoff, classifier);
    the remaining test points are split between FN and TN."""
    config = ExperimentConfig(n_splits=n_splits, bin_sizes=(30,), energy_thresholds=(30.0,),
                              precision_cutoffs=CUTOFFS, n_jobs=1)
    counts = np.zeros((n_splits, 1, 3, 1, len(CUTOFFS), 4), dtype=np.int64)
    for k, cutoff in enumerate(CUTOFFS):
        for c, name in enumerate(CLASSIFIERS):
            tp, fp, predicted = precision_tp_fp[cutoff][name]
            fn = (predicted - tp - fp) // 2
            counts[:, 0, c, 0, k] = (tp, fp, fn, predicted - tp - fp - fn)
    secs = np.zeros((n_splits, 1, 3))
    for c, name in enumerate(CLASSIFIERS):
        secs[:, 0, c] = seconds[name]
    return ExperimentResult(
        config=config, counts=counts,
        tpr_at_fpr=np.full((n_splits, 1, 3, 1, len(CUTOFFS), 3), np.nan),
        undefined_leaves=np.zeros((n_splits, 1, 3, 1), dtype=np.int64),
        n_leaves=np.full((n_splits, 1), 4), seconds=secs,
        convergence_warnings=np.zeros((n_splits, 1, 3), dtype=np.int64),
        n_rows=3 * n_test, n_dropped=0, source="constructed", feature_names=("a", "b"),
        surrogate_column="energy_contact", truth_column="success_rate", elapsed_seconds=0.0,
    )


FAST_LR = {"global_gp": 1.0, "global_lr": 0.1, "local_lr": 0.3}


def test_filtering_that_raises_precision_holds():
    cells = {
        None: {c: (16, 4, 30) for c in CLASSIFIERS},      # 0.80
        0.5: {c: (14, 2, 24) for c in CLASSIFIERS},       # 0.875
        0.9: {c: (9, 1, 12) for c in CLASSIFIERS},        # 0.90
    }
    findings = {f.key: f for f in check_findings(_result(cells, FAST_LR))}
    f = findings["filtering_raises_precision"]
    assert f.outcome == HOLDS
    assert f.numbers["cutoff"] == 0.9
    assert f.numbers["classifiers"]["global_lr"]["gain"] == pytest.approx(0.1)
    assert f.numbers["classifiers"]["global_lr"]["paired_gain_se"] == pytest.approx(0.0)
    assert "+10.0 pp" in f.evidence
    assert findings["predicted_falls"].outcome == HOLDS
    assert findings["lr_faster_than_gp"].outcome == HOLDS


def test_filtering_that_lowers_precision_does_not_hold():
    cells = {
        None: {c: (16, 4, 30) for c in CLASSIFIERS},      # 0.80
        0.5: {c: (14, 2, 24) for c in CLASSIFIERS},
        0.9: {"global_gp": (9, 1, 12), "global_lr": (6, 4, 12), "local_lr": (9, 1, 12)},
    }
    f = check_findings(_result(cells, FAST_LR))[0]
    assert f.outcome == DOES_NOT_HOLD
    assert f.numbers["classifiers"]["global_lr"]["gain"] == pytest.approx(-0.2)
    assert "2 of 3 classifiers gain" in f.evidence


def test_undefined_precision_is_undetermined_not_zero():
    cells = {
        None: {c: (16, 4, 30) for c in CLASSIFIERS},
        0.5: {c: (14, 2, 24) for c in CLASSIFIERS},
        0.9: {"global_gp": (0, 0, 5), "global_lr": (9, 1, 12), "local_lr": (9, 1, 12)},
    }
    findings = check_findings(_result(cells, FAST_LR))
    assert findings[0].outcome == UNDETERMINED
    assert "gain undefined" in findings[0].evidence
    json.dumps(findings[0].to_dict()["outcome"])


def test_number_predicted_that_rises_does_not_hold():
    numbers = FindingNumbers(
        precision={k: {c: 0.8 for c in CLASSIFIERS} for k in CUTOFFS},
        predicted={None: {c: 30 for c in CLASSIFIERS}, 0.5: {c: 20 for c in CLASSIFIERS},
                   0.9: {"global_gp": 25, "global_lr": 10, "local_lr": 10}},
        cutoffs=CUTOFFS)
    f = findings_from_numbers(numbers)[1]
    assert f.outcome == DOES_NOT_HOLD
    assert f.numbers["classifiers"]["global_gp"]["never_rises"] is False


def test_classifier_comparison_and_speed():
    def numbers(gp, lr, local, seconds):
        return FindingNumbers(
            precision={k: {"global_gp": gp, "global_lr": lr, "local_lr": local} for k in CUTOFFS},
            predicted={k: {c: 10 for c in CLASSIFIERS} for k in CUTOFFS},
            seconds=seconds, cutoffs=CUTOFFS)

    same = findings_from_numbers(numbers(0.85, 0.86, 0.80, FAST_LR))
    assert same[2].outcome == HOLDS
    apart = findings_from_numbers(numbers(0.90, 0.85, 0.80, FAST_LR))
    assert apart[2].outcome == DOES_NOT_HOLD and "beyond" in apart[2].evidence
    local_best = findings_from_numbers(numbers(0.85, 0.85, 0.90, FAST_LR))
    assert local_best[2].outcome == DOES_NOT_HOLD
    slow_lr = findings_from_numbers(numbers(0.85, 0.85, 0.8, {"global_gp": 0.1, "global_lr": 0.2}))
    assert slow_lr[3].outcome == DOES_NOT_HOLD
    no_timing = findings_from_numbers(numbers(0.85, 0.85, 0.8, {}))
    assert no_timing[3].outcome == UNDETERMINED


def test_side_by_side_tables_parse_and_carry_both_numbers():
    cells = {
        None: {c: (16, 4, 30) for c in CLASSIFIERS},
        0.5: {c: (14, 2, 24) for c in CLASSIFIERS},
        0.9: {"global_gp": (0, 0, 5), "global_lr": (9, 1, 12), "local_lr": (9, 1, 12)},
    }
    result = _result(cells, FAST_LR)
    t41 = comparison_4_1(result)
    rows = list(csv.DictReader(io.StringIO(t41.to_csv())))
    assert [r["precision_threshold"] for r in rows] == ["none", "0.5", "0.9"]
    assert float(rows[0]["global_gp_ours"]) == 30.0
    assert float(rows[0]["global_gp_thesis"]) == 172.0
    assert float(rows[2]["global_lr_thesis"]) == 72.84
    assert "30.00 (100%)" in t41.to_markdown()
    ta1 = comparison_a_1(result)
    data = json.loads(json.dumps(ta1.to_json()))
    assert data["rows"][0]["global_lr_precision_ours"] == pytest.approx(0.8)
    assert data["rows"][0]["global_lr_precision_thesis"] == 0.8367
    assert data["rows"][2]["global_gp_precision_ours"] is None  # undefined -> null, not 0
    assert data["rows"][2]["global_gp_precision_undefined_splits"] == 4
    assert "— / 0.0000" in ta1.to_markdown()  # precision undefined, recall 0 of 2
    assert math.isnan(ta1.rows[2]["global_gp_precision_ours"])
