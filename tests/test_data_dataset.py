"""The dataset directory: journal durability, torn lines, refusals, shards and rejected records.

Records come from the real worker function (run in this process) on a config whose sampler may
try a single candidate per grasp, so most grasps are "unsampled" within milliseconds.
"""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

from graspsim.data import (
    GenerateConfig,
    check_table,
    make_tasks,
    read_dataset,
    read_manifest,
    run_task,
)
from graspsim.data.dataset import JOURNAL, JOURNAL_DIR, MANIFEST, DatasetDirError, DatasetStore
from graspsim.data.summary import summarize
from graspsim.learn.dataset import read_grasps


def _config(seed: int = 0) -> GenerateConfig:
    return GenerateConfig.from_dict({
        "dataset": {"name": "tiny", "objects": ["cd_case", "martini_glass"], "grasps_per_object": 3,
                    "trials": 1, "seed": seed},
        "sampler": {"max_attempts": 1},
    })


@pytest.fixture(scope="module")
def records():
    """Every task's record of the tiny config (martini_glass-0002 ok, the rest unsampled)."""
    return [run_task(t) for t in make_tasks(_config())]


def test_records_complete_the_dataset_and_rejected_ones_are_kept_apart(tmp_path, records):
    config = _config()
    with DatasetStore.open(tmp_path, config, config_source="test") as store:
        assert len(store.pending()) == 6
        for r in reversed(records):  # any arrival order
            store.add(r)
        store.finish(summarize(store.records.values(), config.dataset.objects))
    statuses = {r["grasp_id"]: r["status"] for r in records}
    ok = [g for g, s in statuses.items() if s == "ok"]
    assert ok and "unsampled" in statuses.values()
    labelled = read_dataset(tmp_path)
    assert labelled.column("grasp_id").to_pylist() == ok
    everything = read_dataset(tmp_path, rejected=True)
    assert everything.column("grasp_id").to_pylist() == [t.grasp_id for t in make_tasks(config)]
    assert check_table(everything) == []
    # the learner reads the shards, not the manifest, journal or rejected file
    assert read_grasps(tmp_path).n_rows == len(ok)
    assert pq.read_table(tmp_path).num_rows == len(ok)
    manifest = read_manifest(tmp_path)
    assert manifest["complete"] and manifest["config_hash"] == config.hash
    assert manifest["counts"]["unsampled"] == list(statuses.values()).count("unsampled")
    assert manifest["summary"]["total"]["unsampled"] == manifest["counts"]["unsampled"]
    assert set(manifest["versions"]) >= {"mujoco", "numpy", "pyarrow", "dask"}
    assert manifest["seeds"]["object_keys"]["cd_case"] == make_tasks(config)[0].object_key


def test_a_torn_last_line_is_cut_off_and_the_rest_resumes(tmp_path, records):
    config = _config()
    with DatasetStore.open(tmp_path, config) as store:
        store.add(records[0])
        store.add(records[3])
    journal = tmp_path / JOURNAL_DIR / JOURNAL
    good = journal.read_bytes()
    with open(journal, "ab") as fh:  # what a kill -9 in the middle of a write leaves
        fh.write(json.dumps(records[1]).encode()[:40])
    with DatasetStore.open(tmp_path, config) as store:
        assert set(store.records) == {records[0]["grasp_id"], records[3]["grasp_id"]}
        kept = {records[0]["grasp_id"], records[3]["grasp_id"]}
        assert [t.grasp_id for t in store.pending()] == [
            r["grasp_id"] for r in records if r["grasp_id"] not in kept]
        assert journal.read_bytes() == good
        store.add(records[1])
    assert len(journal.read_bytes().splitlines()) == 3


def test_a_corrupt_line_inside_the_journal_is_refused(tmp_path, records):
    with DatasetStore.open(tmp_path, _config()) as store:
        store.add(records[0])
    journal = tmp_path / JOURNAL_DIR / JOURNAL
    journal.write_bytes(b"not json\n" + journal.read_bytes())
    with pytest.raises(DatasetDirError, match="corrupt"):
        DatasetStore.open(tmp_path, _config())


def test_another_config_is_refused_unless_overwrite(tmp_path, records):
    with DatasetStore.open(tmp_path, _config()) as store:
        store.add(records[0])
        store.finish()
    with pytest.raises(DatasetDirError, match="another config.*--overwrite"):
        DatasetStore.open(tmp_path, _config(seed=1))
    assert read_manifest(tmp_path)["config_hash"] == _config().hash  # untouched
    with DatasetStore.open(tmp_path, _config(seed=1), overwrite=True) as store:
        assert store.records == {}
    assert read_manifest(tmp_path)["config_hash"] == _config(seed=1).hash
    assert not list(tmp_path.glob("part-*.parquet"))


def test_a_folder_that_is_not_a_dataset_or_is_being_written_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatasetDirError, match="not empty"):
        DatasetStore.open(tmp_path, _config(), overwrite=True)
    assert (tmp_path / "notes.txt").exists() and not (tmp_path / MANIFEST).exists()
    out = tmp_path / "out"
    with DatasetStore.open(out, _config()):
        with pytest.raises(DatasetDirError, match="another graspsim generate"):
            DatasetStore.open(out, _config())


def test_checkpoints_leave_a_readable_partial_dataset_and_the_same_final_one(tmp_path, records):
    config = _config()
    ok = [r["grasp_id"] for r in records if r["status"] == "ok"]
    with DatasetStore.open(tmp_path / "a", config) as store:
        for r in records:
            store.add(r)
            assert store.maybe_compact(0.0)  # a checkpoint after every record
            done = read_dataset(tmp_path / "a", rejected=True).column("grasp_id").to_pylist()
            assert done == [x["grasp_id"] for x in records[:len(done)]]
            assert len(done) == len(store.records)
        store.finish()
    with DatasetStore.open(tmp_path / "b", config) as store:
        for r in records:
            store.add(r)
        store.finish()
    a, b = (read_dataset(tmp_path / x, rejected=True) for x in "ab")
    assert a.equals(b) and read_dataset(tmp_path / "a").column("grasp_id").to_pylist() == ok
