"""Reading labelled tables (Parquet file, Parquet folder, CSV) and experiment configs."""

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest

from graspsim.errors import ConfigError, GraspsimError
from graspsim.learn import (
    DatasetError,
    ExperimentConfig,
    config_from_mapping,
    grasps_from_columns,
    load_config,
    make_surrogate_grasps,
    read_grasps,
)
from graspsim.paths import EXPERIMENTS_DIR
from graspsim.schema import METRIC_NAMES, SURROGATE_COLUMN, TRUTH_COLUMN


@pytest.fixture(scope="module")
def table():
    grasps = make_surrogate_grasps(60, 11, seed=4)
    columns = grasps.columns()
    columns["object"] = np.array(["soda_can"] * 60)  # an extra, non-numeric column
    return pa.table(columns), grasps


def test_parquet_file_parquet_folder_and_csv_read_the_same(tmp_path, table):
    arrow, grasps = table
    pq.write_table(arrow, tmp_path / "grasps.parquet")
    shards = tmp_path / "dataset"
    (shards / "object=soda_can").mkdir(parents=True)
    pq.write_table(arrow.slice(0, 25), shards / "part-000.parquet")
    pq.write_table(arrow.slice(25), shards / "object=soda_can" / "part-001.parquet")
    (shards / "manifest.json").write_text("{}")  # not a shard: ignored
    pa_csv.write_csv(arrow, tmp_path / "grasps.csv")
    for path in (tmp_path / "grasps.parquet", shards, tmp_path / "grasps.csv"):
        read = read_grasps(path)
        assert read.feature_names == METRIC_NAMES
        assert read.n_rows == 60 and read.features.shape == (60, 11)
        # Shards are read in sorted path order, which need not be the original row order.
        order, expected = np.argsort(read.energy), np.argsort(grasps.energy)
        np.testing.assert_allclose(read.features[order], grasps.features[expected])
        np.testing.assert_allclose(read.energy[order], grasps.energy[expected])
        np.testing.assert_allclose(read.success_rate[order], grasps.success_rate[expected])


def test_named_columns(table):
    arrow, grasps = table
    renamed = arrow.rename_columns(
        ["e" if n == SURROGATE_COLUMN else "ok" if n == TRUTH_COLUMN else n
         for n in arrow.column_names]
    )
    read = grasps_from_columns(renamed, features=["skewness", "epsilon"], surrogate="e", truth="ok")
    assert read.feature_names == ("skewness", "epsilon")
    skewness = grasps.features[:, METRIC_NAMES.index("skewness")]
    np.testing.assert_allclose(read.features[:, 0], skewness)
    np.testing.assert_allclose(read.energy, grasps.energy)
    assert (read.surrogate_column, read.truth_column) == ("e", "ok")
    with pytest.raises(DatasetError, match="named twice"):
        grasps_from_columns(renamed, features=["e"], surrogate="e", truth="ok")


def test_missing_columns_are_named(table, tmp_path):
    arrow, _ = table
    with pytest.raises(DatasetError, match=r"missing column\(s\) \['grip'\].*--features"):
        grasps_from_columns(arrow, features=["grip", "epsilon"])
    with pytest.raises(DatasetError, match=r"missing column\(s\) \['hold'\]"):
        grasps_from_columns(arrow, truth="hold")
    pq.write_table(arrow.drop_columns(["epsilon"]), tmp_path / "g.parquet")
    with pytest.raises(DatasetError, match=r"missing column\(s\) \['epsilon'\]"):
        read_grasps(tmp_path / "g.parquet")
    assert issubclass(DatasetError, GraspsimError)


def test_non_numeric_and_non_finite_columns(table):
    arrow, _ = table
    with pytest.raises(DatasetError, match="column 'object' is not numeric"):
        grasps_from_columns(arrow, features=["object"])
    columns = {name: arrow.column(name).to_numpy() for name in METRIC_NAMES}
    columns[SURROGATE_COLUMN] = arrow.column(SURROGATE_COLUMN).to_numpy()
    truth = arrow.column(TRUTH_COLUMN).to_numpy().copy()
    truth[[3, 7]] = np.nan
    columns[TRUTH_COLUMN] = truth
    with pytest.raises(DatasetError, match=r"2 row\(s\) have NaN.*'success_rate'.*drop_nonfinite"):
        grasps_from_columns(columns)
    kept = grasps_from_columns(columns, drop_nonfinite=True)
    assert kept.n_rows == 58 and kept.n_dropped == 2


def test_bad_paths(tmp_path):
    with pytest.raises(DatasetError, match="does not exist"):
        read_grasps(tmp_path / "nope.parquet")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="no \\*.parquet"):
        read_grasps(tmp_path / "empty")
    (tmp_path / "g.xlsx").write_text("x")
    with pytest.raises(DatasetError, match="unknown format"):
        read_grasps(tmp_path / "g.xlsx")


def test_shipped_config_is_the_thesis_default():
    shipped = load_config(EXPERIMENTS_DIR / "evaluate.toml")
    assert shipped == ExperimentConfig()
    assert shipped.n_splits == 100
    assert shipped.bin_sizes == (10, 20, 30, 40)
    assert shipped.energy_thresholds == (20.0, 30.0, 40.0)
    assert shipped.precision_cutoffs == (None, 0.5, 0.6, 0.7, 0.8, 0.9)
    assert (shipped.table_bin_size, shipped.table_energy_threshold) == (30, 30.0)


def test_config_table_or_top_level_keys(tmp_path):
    (tmp_path / "a.toml").write_text("[evaluate]\nn_splits = 7\n[generate]\nanything = 1\n")
    assert load_config(tmp_path / "a.toml").n_splits == 7
    (tmp_path / "b.toml").write_text('n_splits = 5\nprecision_cutoffs = ["none", 0.8]\n')
    config = load_config(tmp_path / "b.toml")
    assert config.n_splits == 5 and config.precision_cutoffs == (None, 0.8)


@pytest.mark.parametrize(
    "settings, key",
    [
        ({"n_split": 5}, "n_split"),
        ({"bin_sizes": [1, 30]}, "bin_sizes"),
        ({"bin_sizes": [30.5]}, "bin_sizes"),
        ({"energy_thresholds": "30"}, "energy_thresholds"),
        ({"precision_cutoffs": [0.5, 1.5]}, "precision_cutoffs"),
        ({"classifiers": ["local_gp"]}, "classifiers"),
        ({"undefined_precision": "zero"}, "undefined_precision"),
        ({"n_jobs": 0}, "n_jobs"),
        ({"n_splits": True}, "n_splits"),
        ({"table_bin_size": 50}, "table_bin_size"),
        ({"drop_nonfinite": "yes"}, "drop_nonfinite"),
        ({"fpr_levels": []}, "fpr_levels"),
    ],
)
def test_bad_config_names_the_key(settings, key):
    with pytest.raises(ConfigError, match=key):
        config_from_mapping(settings)


def test_table_setting_defaults_to_the_grid_value_nearest_the_thesis():
    config = ExperimentConfig(bin_sizes=(10, 20), energy_thresholds=(35.0, 50.0))
    assert (config.table_bin_size, config.table_energy_threshold) == (20, 35.0)
    # replace() keeps a table setting the new grid still holds and re-picks one it lost.
    assert ExperimentConfig().replace(bin_sizes=(10, 30)).table_bin_size == 30
    assert ExperimentConfig().replace(bin_sizes=(40, 50)).table_bin_size == 40
    with pytest.raises(ConfigError, match="table_bin_size"):
        ExperimentConfig().replace(bin_sizes=(40,), table_bin_size=30)


def test_malformed_toml(tmp_path):
    (tmp_path / "bad.toml").write_text("n_splits = = 3\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(tmp_path / "bad.toml")
    with pytest.raises(ConfigError, match="cannot read config"):
        load_config(tmp_path / "missing.toml")
