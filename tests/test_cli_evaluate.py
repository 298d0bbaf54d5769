"""``graspsim evaluate`` in-process: JSON records, files, and clear errors for bad input."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest

from graspsim.cli import main
from graspsim.learn import make_surrogate_grasps

FEATURES = "equilateralness,grasp_volume,finger_extension"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("evaluate")
    grasps = make_surrogate_grasps(240, 3, seed=9)
    table = grasps.to_arrow().rename_columns(["a", "b", "c", "energy", "held"])
    pa_csv.write_csv(table, root / "grasps.csv")
    shards = root / "shards"
    shards.mkdir()
    pq.write_table(grasps.to_arrow().slice(0, 120), shards / "part-000.parquet")
    pq.write_table(grasps.to_arrow().slice(120), shards / "part-001.parquet")
    config = root / "small.toml"
    config.write_text(
        "[evaluate]\nn_splits = 3\nbin_sizes = [20, 30]\nenergy_thresholds = [30]\n"
        'precision_cutoffs = ["none", 0.5, 0.8]\nn_jobs = 1\n'
    )
    return root


def test_json_records_for_a_csv_with_named_columns(data, tmp_path, capsys):
    out = tmp_path / "out"
    status = main([
        "evaluate", str(data / "grasps.csv"), "--config", str(data / "small.toml"),
        "--features", "a,b,c", "--surrogate", "energy", "--truth", "held",
        "--out", str(out), "--json",
    ])
    assert status == 0
    printed = json.loads(capsys.readouterr().out)
    records = printed["results"]
    assert len(records) == 3 * 2 * 3  # classifiers x bin sizes x cutoffs
    required = {"classifier", "bin_size", "energy_threshold", "cutoff", "precision_mean",
                "precision_std", "recall_mean", "recall_std", "predicted_mean",
                "undefined_splits"}
    assert all(required <= set(r) for r in records)
    assert {r["classifier"] for r in records} == {"global_gp", "global_lr", "local_lr"}
    assert {r["cutoff"] for r in records} == {None, 0.5, 0.8}
    unfiltered = [r for r in records if r["cutoff"] is None]
    assert all(r["predicted_mean"] == 80 for r in unfiltered)  # the test third of 240
    assert (out / "table_4_1.md").exists() and (out / "table_a_1.json").exists()
    assert json.loads((out / "results.json").read_text())["results"] == records


def test_parquet_folder_and_table_output(data, tmp_path, capsys):
    status = main([
        "evaluate", str(data / "shards"), "--config", str(data / "small.toml"),
        "--features", FEATURES, "--out", str(tmp_path / "out"),
    ])
    assert status == 0
    text = capsys.readouterr().out
    assert "| Precision threshold | Global GP | Global LR | Local LR |" in text
    assert "Conf=0.8" in text and "240 grasps" in text


def test_missing_column_exits_2_and_writes_nothing(data, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["evaluate", str(data / "grasps.csv"), "--out", str(out), "--json"])
    assert status == 2
    captured = capsys.readouterr()
    assert "missing column(s)" in captured.err and "--features" in captured.err
    assert json.loads(captured.out)["error"] == "DatasetError"
    assert not out.exists()


def test_bad_config_key_exits_2(data, tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text("[evaluate]\nsplits = 3\n")
    status = main([
        "evaluate", str(data / "shards"), "--config", str(config), "--features", FEATURES,
        "--out", str(tmp_path / "out"),
    ])
    assert status == 2
    assert "unknown key(s) ['splits']" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_too_few_rows_and_single_class_exit_2(data, tmp_path, capsys):
    grasps = make_surrogate_grasps(8, 3, seed=1)
    pa_csv.write_csv(grasps.to_arrow(), tmp_path / "few.csv")
    args = ["--config", str(data / "small.toml"), "--features", FEATURES,
            "--out", str(tmp_path / "out")]
    assert main(["evaluate", str(tmp_path / "few.csv"), *args]) == 2
    assert "at least 9" in capsys.readouterr().err
    columns = make_surrogate_grasps(60, 3, seed=1).columns()
    columns["success_rate"] = np.ones(60)  # every grasp held: the truth has one class
    pa_csv.write_csv(pa.table(columns), tmp_path / "one.csv")
    assert main(["evaluate", str(tmp_path / "one.csv"), *args]) == 2
    assert "single class" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_bad_features_argument_is_a_usage_error(data, tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", str(data / "grasps.csv"), "--features", "a,,b", "--out", str(tmp_path)])
    assert exit_info.value.code == 2
