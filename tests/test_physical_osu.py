"""The OSU physical replication's rates beside a dataset's: reading, typing, intervals, ranks."""

from __future__ import annotations

import pyarrow as pa
import pytest

from graspsim.physical.osu import (
    comparison,
    comparison_markdown,
    dataset_grasps,
    read_osu,
    spearman,
    wilson,
)


def test_the_shipped_grasp_list_gives_the_replication_s_published_rates():
    rows = read_osu()
    assert len(rows) == 63  # the 9 untyped controls are left out
    by_object = {}
    for r in rows:
        by_object.setdefault(r["object"], []).append(r["rate"] >= 0.8)
    assert {o: len(v) for o, v in by_object.items()} == dict.fromkeys(by_object, 7)
    assert sum(by_object["soap_dispenser"]) == 1 and sum(by_object["coil"]) == 2
    assert sum(sum(v) for v in by_object.values()) == 32  # 51% of 63
    assert sum(r["power"] for r in rows) == 23 and sum(r["palm"] for r in rows) == 30


def test_a_grasp_s_type_comes_from_the_links_it_touches():
    table = pa.table({"object": ["coil"] * 3,
                      "contact_links": [["palm", "f1_distal"], ["f1_distal", "f3_distal"],
                                        ["f2_proximal", "f3_distal"]],
                      "success_rate": [1.0, 0.7, 0.8]})
    typed = dataset_grasps(table)
    assert [(g["palm"], g["power"]) for g in typed] == [(True, True), (False, False),
                                                         (False, True)]
    result = comparison(table)
    coil = next(r for r in result["per_object"] if r["object"] == "coil")
    assert coil["graspsim"]["n"] == 3 and coil["graspsim"]["held"] == 2  # 0.8 holds
    precision = next(r for r in result["per_type"] if r["type"] == "precision")
    assert precision["graspsim"]["n"] == 1 and precision["graspsim"]["rate"] == 0.0
    assert "| coil |" in "\n".join(comparison_markdown(result))


def test_intervals_and_ranks_by_hand():
    low, high = wilson(1, 7)
    assert low == pytest.approx(0.0257, abs=1e-3) and high == pytest.approx(0.513, abs=1e-3)
    assert wilson(0, 0) is None
    assert spearman([1, 2, 3], [10, 20, 30]) == pytest.approx(1.0)
    assert spearman([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0)
    assert spearman([1, 1, 2], [1, 2, 3]) == pytest.approx(0.866, abs=1e-3)  # ties averaged
    assert spearman([1, 1, 1], [1, 2, 3]) is None


def test_the_sensitivity_record_reads_as_a_table():
    from graspsim.physical.osu import sensitivity_markdown

    record = {"grasps_per_object": 10, "trials": 5, "seed": 1, "physical_base_rate": 0.508,
              "settings": [{"friction": 0.4, "pose_noise": 0.01, "base_rate": 0.5,
                            "spearman_vs_physical": None},
                           {"friction": 1.0, "pose_noise": 0.003, "base_rate": 0.8,
                            "spearman_vs_physical": 0.25}]}
    text = "\n".join(sensitivity_markdown(record))
    assert "| 0.4 | 10 | 50% | n/a |" in text and "| 1 | 3 | 80% | 0.25 |" in text
