"""Checksums of a dataset folder: recorded by the writer, verified by every reader."""

from __future__ import annotations

import json

import pytest

from graspsim.cli import main
from graspsim.data import GenerateConfig, make_tasks, read_dataset, run_task
from graspsim.data.dataset import MANIFEST, REJECTED, DatasetStore
from graspsim.data.summary import summarize
from graspsim.data.verify import verify
from graspsim.integrity import DatasetIntegrityError, file_digest
from graspsim.learn.dataset import read_grasps


def _config() -> GenerateConfig:
    return GenerateConfig.from_dict({
        "dataset": {"name": "tiny", "objects": ["cd_case", "martini_glass"],
                    "grasps_per_object": 3, "trials": 1, "seed": 0},
        "sampler": {"max_attempts": 1},
    })


@pytest.fixture(scope="module")
def records():
    return [run_task(t) for t in make_tasks(_config())]


def _write(root, records):
    config = _config()
    with DatasetStore.open(root, config, config_source="tiny.toml") as store:
        for r in records:
            store.add(r)
        store.finish(summarize(store.records.values(), config.dataset.objects))
    return root


def _flip(path, offset=200, n=64):
    data = bytearray(path.read_bytes())
    for i in range(n):
        data[offset + i] ^= 0xFF
    path.write_bytes(bytes(data))


def test_the_manifest_records_each_shard(tmp_path, records):
    root = _write(tmp_path / "d", records)
    checksums = json.loads((root / MANIFEST).read_text())["checksums"]
    shards = sorted(p.name for p in root.glob("part-*.parquet"))
    assert sorted(checksums) == sorted(shards + [REJECTED])
    for name, entry in checksums.items():
        assert file_digest(root / name) == {k: entry[k] for k in ("sha256", "bytes")}
    assert sum(checksums[n]["rows"] for n in shards) == read_dataset(root).num_rows
    report = verify(root)
    assert report.ok and report.problems == [] and all(f["ok"] for f in report.files.values())


def test_every_reader_refuses_flipped_bytes_with_the_fix(tmp_path, records, capsys):
    root = _write(tmp_path / "d", records)
    shard = sorted(root.glob("part-*.parquet"))[0]
    _flip(shard)
    with pytest.raises(DatasetIntegrityError, match="corrupted") as info:
        read_dataset(root)
    assert "graspsim generate --config tiny.toml --out" in str(info.value)
    with pytest.raises(DatasetIntegrityError, match=shard.name):
        read_grasps(root)
    assert main(["export", str(root), "--csv", str(tmp_path / "x.csv")]) == 2
    assert "corrupted" in capsys.readouterr().err and not (tmp_path / "x.csv").exists()
    assert main(["evaluate", str(root), "--out", str(tmp_path / "ev")]) == 2
    assert main(["verify", str(root)]) == 1
    out = capsys.readouterr().out
    assert f"BAD {shard.name}" in out and "DAMAGED" in out
    # rerunning the job on the folder rebuilds the shards from the journal
    _write(root, [])
    assert verify(root).ok and read_dataset(root).num_rows >= 1


def test_a_truncated_or_unknown_shard_is_refused(tmp_path, records):
    root = _write(tmp_path / "d", records)
    rejected = root / REJECTED
    rejected.write_bytes(rejected.read_bytes()[:100])
    with pytest.raises(DatasetIntegrityError, match="truncated"):
        read_dataset(root, rejected=True)
    read_dataset(root)  # the labelled shards alone are intact
    stray = root / "part-009-teapot.parquet"
    stray.write_bytes(sorted(root.glob("part-0*.parquet"))[0].read_bytes())
    with pytest.raises(DatasetIntegrityError, match="not recorded"):
        read_dataset(root)
    report = verify(root)
    assert not report.ok and any("teapot" in p for p in report.problems)
    assert main(["verify", str(root), "--json"]) == 1


def test_a_folder_written_before_checksums_is_read_and_flagged(tmp_path, records):
    root = _write(tmp_path / "d", records)
    manifest = json.loads((root / MANIFEST).read_text())
    del manifest["checksums"]
    (root / MANIFEST).write_text(json.dumps(manifest))
    assert read_dataset(root).num_rows >= 1  # nothing to verify against: read as before
    report = verify(root)
    assert not report.ok and "records no checksums" in report.problems[0]
