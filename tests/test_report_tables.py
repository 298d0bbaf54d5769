"""Table 4.1, Table A.1 and the TPR sweep: thesis layout, numbers from the summary, safe writing."""

import csv
import io
import json

import numpy as np
import pytest
from sklearn.metrics import roc_curve

from graspsim.learn import (
    ExperimentConfig,
    make_surrogate_grasps,
    run_experiment,
    tpr_at_fpr,
)
from graspsim.report.tables import (
    OutputDirError,
    precision_recall_table,
    predicted_points_table,
    tpr_at_fpr_table,
    write_report,
)

CONFIG = ExperimentConfig(n_splits=4, bin_sizes=(30,), energy_thresholds=(30.0,), n_jobs=1)


@pytest.fixture(scope="module")
def result():
    return run_experiment(make_surrogate_grasps(300, 3, seed=8), CONFIG)


def test_table_4_1_has_the_thesis_layout_and_the_summary_numbers(result):
    table = predicted_points_table(result)
    assert table.header == ("Precision threshold", "Global GP", "Global LR", "Local LR")
    assert [row[0] for row in table.markdown_rows] == [
        "No filtering", "0.5", "0.6", "0.7", "0.8", "0.9"
    ]
    assert table.settings == {"bin_size": 30, "energy_threshold": 30.0}
    assert "binSize=30, energy=30" in table.caption
    records = {(r["cutoff"], r["classifier"]): r for r in result.summary()}
    for row, md in zip(table.rows, table.markdown_rows, strict=True):
        for j, name in enumerate(("global_gp", "global_lr", "local_lr"), start=1):
            value = records[(row["precision_threshold"], name)]["predicted_mean"]
            assert row[f"{name}_predicted_mean"] == value
            assert md[j] == f"{value:.2f}"
    assert table.markdown_rows[0][1] == "100.00"  # all 100 test points when unfiltered


def test_table_a_1_cells_are_precision_slash_recall(result):
    table = precision_recall_table(result)
    assert [row[0] for row in table.markdown_rows][1:] == [f"Conf=0.{k}" for k in range(5, 10)]
    records = {(r["cutoff"], r["classifier"]): r for r in result.summary()}
    r = records[(0.8, "global_lr")]
    assert table.markdown_rows[4][2] == f"{r['precision_mean']:.4f} / {r['recall_mean']:.4f}"


def test_markdown_csv_and_json_forms(result):
    for table in (predicted_points_table(result), precision_recall_table(result),
                  tpr_at_fpr_table(result)):
        lines = table.to_markdown().splitlines()
        assert lines[0].count("|") == len(table.header) + 1
        rows = list(csv.DictReader(io.StringIO(table.to_csv())))
        assert len(rows) == 6 and rows[0]["precision_threshold"] == "none"
        assert float(rows[1]["precision_threshold"]) == 0.5
        parsed = json.loads(json.dumps(table.to_json(), allow_nan=False))
        assert parsed["rows"][0]["precision_threshold"] is None


def test_tpr_at_fpr_agrees_with_sklearns_roc_curve():
    rng = np.random.default_rng(0)
    truth = rng.uniform(size=200) < 0.4
    score = np.round(np.clip(truth * 0.3 + rng.uniform(size=200), 0, 1), 2)  # with ties
    levels = [0.0, 0.05, 0.1, 0.2, 0.5, 1.0]
    fpr, tpr, _ = roc_curve(truth, score)
    expected = [tpr[fpr <= level + 1e-12].max() for level in levels]
    np.testing.assert_allclose(tpr_at_fpr(truth, score, levels), expected)
    assert np.isnan(tpr_at_fpr(np.ones(5, bool), np.arange(5.0), [0.1])).all()


def test_write_report_writes_every_file(result, tmp_path):
    out = tmp_path / "report"
    paths = write_report(result, out)
    names = {p.name for p in paths}
    for stem in ("table_4_1", "table_a_1", "tpr_at_fpr"):
        assert {f"{stem}.md", f"{stem}.csv", f"{stem}.json"} <= names
    assert {"results.json", "results.csv", "run.json", "report.md"} <= names
    records = json.loads((out / "results.json").read_text())["results"]
    assert len(records) == len(result.summary())
    run = json.loads((out / "run.json").read_text())
    assert run["n_rows"] == 300 and run["config"]["n_splits"] == 4
    assert "scikit-learn" in run["versions"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".report.")]  # no staging left
    # Writing again replaces the files and keeps what else is in the folder.
    (out / "notes.txt").write_text("mine")
    write_report(result, out)
    assert (out / "notes.txt").read_text() == "mine"


def test_write_report_refuses_a_file_as_folder(result, tmp_path):
    target = tmp_path / "taken"
    target.write_text("x")
    with pytest.raises(OutputDirError, match="is a file"):
        write_report(result, target)
    assert target.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
