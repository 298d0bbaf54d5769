"""The dataset directory: manifest, journal, Parquet shards; durable, resumable, deterministic.

Layout of ``DIR``::

    DIR/_manifest.json                 config, its hash, seeds, versions, counts, provenance
                                       (objects, hand, machine: data/provenance.py; atomic writes)
    DIR/part-000-soda_can.parquet      the labelled grasps (status ok) of object 0, by index
    DIR/part-001-water_bottle.parquet  ... one shard per object, in config order
    DIR/_rejected.arrow                unlabelled, unsampled and error records (Arrow IPC file,
                                       same schema); absent when there are none
    DIR/_untested.arrow                planned datasets ([plan] tests): the scored grasps the
                                       planner did not shake (status untested, same schema)
    DIR/.journal/records.jsonl         every finished record, one JSON line each, as it arrives
    DIR/.journal/lock                  held (flock) by the job writing DIR

The ``*.parquet`` files are exactly the learner's table (``graspsim evaluate DIR``,
``pyarrow.parquet.read_table(DIR)``): names starting with ``_`` or ``.`` are skipped by Arrow's
dataset discovery and are not ``*.parquet``.

Durability: the journal is the truth. Each finished record is appended as one line and flushed
to the operating system at once (a kill -9 of the job cannot lose it; it is fsynced at least once
a second against power loss). A line torn by a kill is detected (no final newline, or not JSON)
and cut off when the journal is opened again. Shards are rebuilt from the journal (each written
to a temporary name, then renamed over the old one) every ``checkpoint_seconds`` while the job
runs and when it ends, so DIR is a readable dataset of the grasps done so far at any time, and
its content and row order after the last grasp do not depend on how often the job was
interrupted: rows are sorted by the object's place in the config, then by index.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import fcntl
import json
import os
import shutil
import time
from collections.abc import Iterable
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as pa_ipc
import pyarrow.parquet as pq

import graspsim.data.provenance as provenance
from graspsim import environment
from graspsim.data.config import GenerateConfig
from graspsim.data.jobs import make_tasks, object_key
from graspsim.data.record import schema
from graspsim.errors import GraspsimError
from graspsim.integrity import check_files, file_digest, planned_tests
from graspsim.schema import REJECTED_STATUSES

MANIFEST = "_manifest.json"
REJECTED = "_rejected.arrow"
UNTESTED = "_untested.arrow"
JOURNAL_DIR = ".journal"
JOURNAL = "records.jsonl"
FORMAT = "graspsim-dataset"
FORMAT_VERSION = 1
#: Packages whose versions the manifest records (the dataset depends on them).
PACKAGES = ("mujoco", "dm-control", "numpy", "scipy", "trimesh", "coacd", "scikit-learn",
            "pyarrow", "dask", "distributed")


class DatasetDirError(GraspsimError):
    """An output directory that holds something else, or a dataset that cannot be read."""


def package_versions() -> dict[str, str | None]:
    """Installed versions of :data:`PACKAGES` (None when not installed)."""
    return environment.package_versions(PACKAGES)


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic_write(path: Path, write) -> None:
    """``write(tmp_path)``, fsync, rename over ``path``: readers see the old file or the new."""
    tmp = path.with_name(f".tmp-{path.name}.partial")
    write(tmp)
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def canonical(record: dict) -> dict:
    """The record as a JSON round trip gives it back (what the journal and the shards hold)."""
    return json.loads(json.dumps(record, allow_nan=False))


def shard_name(position: int, name: str, n_objects: int) -> str:
    """The file of object ``name``'s labelled grasps, numbered by its ``position`` in the
    config's objects (zero-padded to three digits or more)."""
    width = max(3, len(str(n_objects - 1)))
    return f"part-{position:0{width}d}-{name}.parquet"


class DatasetStore:
    """The output directory of one job (open with :meth:`open`; a context manager)."""

    def __init__(self, root: Path, config: GenerateConfig, config_source: str | None):
        self.root = root
        self.config = config
        self.config_source = config_source
        self.tasks = make_tasks(config)
        self.task_ids = {t.grasp_id for t in self.tasks}
        self.records: dict[str, dict] = {}
        self.warnings: list[str] = []
        self._changed: set[str] = set()
        self._journal = None
        self._lock = None
        self._last_sync = 0.0
        self._last_compact = time.monotonic()
        self.manifest: dict = {}

    # -- opening --------------------------------------------------------------------------------

    @classmethod
    def open(cls, root: str | Path, config: GenerateConfig, *, overwrite: bool = False,
             config_source: str | None = None) -> DatasetStore:
        """Create DIR, or resume the dataset of the same config in it.

        Raises DatasetDirError when DIR holds a dataset of another config (unless
        ``overwrite``: then that dataset's files are deleted first), when DIR is a non-empty
        folder that holds no graspsim dataset, or when another job is writing DIR.
        """
        store = cls(Path(root), config, config_source)
        try:
            store._open(overwrite)
        except BaseException:
            store.close()  # release the lock at once, not when the store is collected
            raise
        return store

    def _open(self, overwrite: bool) -> None:
        root = self.root
        if root.exists() and not root.is_dir():
            raise DatasetDirError(f"--out {root} is a file, not a folder")
        root.mkdir(parents=True, exist_ok=True)
        manifest_path = root / MANIFEST
        if not manifest_path.is_file():
            others = sorted(p.name for p in root.iterdir() if p.name != JOURNAL_DIR)
            if others:
                raise DatasetDirError(
                    f"--out {root} is not empty and holds no graspsim dataset ({others[:5]}"
                    f"{' ...' if len(others) > 5 else ''}); give an empty or new folder")
        (root / JOURNAL_DIR).mkdir(exist_ok=True)
        self._lock = open(root / JOURNAL_DIR / "lock", "a+")  # noqa: SIM115 - held open
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            self._lock = None
            raise DatasetDirError(f"another graspsim generate is writing {root}; wait for it "
                                  "or stop it first") from None
        old = None
        if manifest_path.is_file():
            try:
                old = json.loads(manifest_path.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                if not overwrite:
                    raise DatasetDirError(f"{manifest_path} is unreadable ({exc}); move the "
                                          "folder away or pass --overwrite") from None
        if old is not None and old.get("config_hash") != self.config.hash and not overwrite:
            name = old.get("config", {}).get("dataset", {}).get("name", "?")
            mine, theirs = self.config.to_dict(), dict(old.get("config") or {})
            if {k: v for k, v in mine.items() if k != "plan"} == \
                    {k: v for k, v in theirs.items() if k != "plan"}:
                tests = planned_tests(old)
                raise DatasetDirError(
                    f"--out {root} holds this config's dataset with other [plan] settings "
                    + (f"(--plan-tests {tests}, {theirs['plan']})" if tests else
                       "(every grasp shaken, no --plan-tests)")
                    + ": to resume it, pass the same --plan-tests and [plan] table; to plan "
                    "another budget, choose another --out (or --overwrite deletes it)")
            raise DatasetDirError(
                f"--out {root} holds the dataset of another config ({name!r}, hash "
                f"{str(old.get('config_hash'))[:12]}, from {old.get('config_source')}); "
                "this config's hash is " + self.config.hash[:12] + ": choose another --out, "
                "or pass --overwrite to delete that dataset")
        if overwrite:
            self._delete_dataset()
            old = None
        self._load_journal()
        self._check_provenance(old)
        if old is not None:
            versions = package_versions()
            changed = {k: (old.get("versions", {}).get(k), v) for k, v in versions.items()
                       if old.get("versions", {}).get(k) != v}
            from graspsim import __version__

            if old.get("graspsim_version") != __version__:
                changed["graspsim"] = (old.get("graspsim_version"), __version__)
            if changed and self.records:
                self.warnings.append(
                    "resuming a dataset begun with other package versions "
                    + ", ".join(f"{k} {a} -> {b}" for k, (a, b) in sorted(changed.items()))
                    + ": its grasps may differ from an uninterrupted run's")
            self.manifest = old
        else:
            self.manifest = self._new_manifest()
        self.manifest["complete"] = self.complete
        self._write_manifest()
        self._journal = open(root / JOURNAL_DIR / JOURNAL, "ab")  # noqa: SIM115

    def _check_provenance(self, old: dict | None) -> None:
        """Record this job's objects and hand (:mod:`graspsim.data.provenance`) and give every
        task their digests; refuse to resume a dataset begun with other object or hand files."""
        ds = self.config.dataset
        self.provenance = provenance.dataset_provenance(list(ds.objects), ds.hand)
        self.tasks = [dataclasses.replace(t, expected=provenance.job_digests(
            self.provenance, t.object)) for t in self.tasks]
        recorded = (old or {}).get("provenance")
        if old is None or not self.records:
            return
        if recorded is None:
            self.warnings.append("resuming a dataset whose manifest records no object or hand "
                                 "digests (made before graspsim recorded them): nothing checks "
                                 "that its objects are the ones it was begun with")
            return
        moved = provenance.changes(recorded, self.provenance)
        if moved:
            raise DatasetDirError(
                f"--out {self.root}: " + "; ".join(moved) + ": resuming would mix grasps of "
                "both in one dataset; rebuild the object (or restore the hand) as it was, or "
                "generate into another --out (or pass --overwrite to delete this dataset)")

    def _delete_dataset(self) -> None:
        """Delete this module's files (and only them) from the folder."""
        root = self.root
        for path in root.iterdir():
            ours = (path.name in (MANIFEST, REJECTED, UNTESTED) or (path.name.startswith("part-")
                    and path.suffix == ".parquet") or path.name.startswith(".tmp-"))
            if ours:
                path.unlink()
        journal = root / JOURNAL_DIR / JOURNAL
        if journal.exists():
            journal.unlink()

    def _new_manifest(self) -> dict:
        from graspsim import __version__

        ds = self.config.dataset
        return {
            "format": FORMAT, "format_version": FORMAT_VERSION,
            "name": ds.name,
            "config": self.config.to_dict(), "config_hash": self.config.hash,
            "config_source": self.config_source,
            "seeds": {
                "seed": ds.seed,
                "object_keys": {name: object_key(name) for name in ds.objects},
                "scheme": "grasp (object, index): default_rng([seed, object_key, index, 0]); "
                          "trial_seed = SeedSequence([seed, object_key, index, 1])"
                          ".generate_state(1)[0]; trial i: default_rng([trial_seed, i]); "
                          "object_key = first 4 bytes of sha256(object name), big-endian",
            },
            "graspsim_version": __version__, "versions": package_versions(),
            "provenance": self.provenance,
            "created": _now(), "tasks": len(self.tasks), "complete": False,
        }

    def _write_manifest(self) -> None:
        self.manifest["updated"] = _now()
        text = json.dumps(self.manifest, indent=2, sort_keys=False) + "\n"
        _atomic_write(self.root / MANIFEST, lambda p: p.write_text(text))

    def _load_journal(self) -> None:
        path = self.root / JOURNAL_DIR / JOURNAL
        if not path.exists():
            return
        data = path.read_bytes()
        lines = data.split(b"\n")
        good = len(data) - len(lines[-1])  # bytes up to the last newline
        tail = lines[-1]
        body = lines[:-1]
        records = []
        for number, line in enumerate(body, 1):
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                if number == len(body) and not tail:
                    good -= len(line) + 1  # a torn last line that happened to end in \n
                    break
                raise DatasetDirError(f"{path} line {number} is corrupt; delete the folder, or "
                                      "pass --overwrite to start again") from None
        if good != len(data):
            with open(path, "rb+") as fh:  # cut off the line a kill tore
                fh.truncate(good)
                os.fsync(fh.fileno())
        for record in records:
            gid = record.get("grasp_id")
            if gid not in self.task_ids:
                raise DatasetDirError(f"{path} holds grasp {gid!r}, which this config does not "
                                      "make; pass --overwrite to start again")
            if _supersedes(self.records.get(gid), record):
                self.records[gid] = record
                self._changed.add(record["object"])

    # -- writing --------------------------------------------------------------------------------

    def pending(self) -> list:
        """Tasks not done yet, in task order."""
        return [t for t in self.tasks if t.grasp_id not in self.records]

    def add(self, record: dict) -> dict:
        """Append a finished record to the journal (durable when this returns)."""
        record = canonical(record)
        gid = record["grasp_id"]
        if not _supersedes(self.records.get(gid), record):
            return self.records[gid]
        # in memory first: an interrupt between the two leaves the journal behind the shards,
        # never ahead (a grasp missing from the journal is redone, to the same record)
        self.records[gid] = record
        self._changed.add(record["object"])
        self._journal.write(json.dumps(record, allow_nan=False).encode() + b"\n")
        self._journal.flush()
        now = time.monotonic()
        if now - self._last_sync >= 1.0:
            os.fsync(self._journal.fileno())
            self._last_sync = now
        return record

    def maybe_compact(self, checkpoint_seconds: float) -> bool:
        """Rebuild the shards if ``checkpoint_seconds`` passed since the last rebuild."""
        if time.monotonic() - self._last_compact < checkpoint_seconds or not self._changed:
            return False
        self.compact()
        return True

    def compact(self) -> None:
        """Rebuild the shards of the objects with new records, and the rejected file."""
        if self._journal is not None:
            os.fsync(self._journal.fileno())
        objects = self.config.dataset.objects
        meta = {"graspsim.config": json.dumps(self.config.to_dict(), sort_keys=True),
                "graspsim.config_hash": self.config.hash}
        sch = schema(meta)
        order = {t.grasp_id: k for k, t in enumerate(self.tasks)}
        rows = sorted(self.records.values(), key=lambda r: order[r["grasp_id"]])
        checksums = self.manifest.setdefault("checksums", {})
        for position, name in enumerate(objects):
            if name not in self._changed:
                continue
            ok = [r for r in rows if r["object"] == name and r["status"] == "ok"]
            path = self.root / shard_name(position, name, len(objects))
            if ok:
                table = pa.Table.from_pylist(ok, schema=sch)
                _atomic_write(path, lambda p, t=table: pq.write_table(t, p))
                checksums[path.name] = {**file_digest(path), "rows": len(ok)}
        for name, kept in ((REJECTED, [r for r in rows if r["status"] in REJECTED_STATUSES]),
                           (UNTESTED, [r for r in rows if r["status"] == "untested"])):
            path = self.root / name
            if kept:
                table = pa.Table.from_pylist(kept, schema=sch)

                def write(p, t=table):
                    with pa_ipc.new_file(str(p), sch) as writer:
                        writer.write_table(t)

                _atomic_write(path, write)
                checksums[name] = {**file_digest(path), "rows": len(kept)}
            elif name == UNTESTED and path.is_file():
                path.unlink()  # every planned grasp of the last batch was shaken
        for name in [n for n in checksums if not (self.root / n).is_file()]:
            del checksums[name]
        # the shards first, then the manifest that vouches for them (atomic writes both)
        self._write_manifest()
        self._changed.clear()
        self._last_compact = time.monotonic()

    @property
    def complete(self) -> bool:
        """Every task has a record and, in a planned dataset, the plan has run to its end."""
        done = len(self.records) == len(self.tasks)
        if self.config.plan.enabled:
            done = done and bool((self.manifest.get("plan") or {}).get("done"))
        return done

    def finish(self, summary: dict | None = None, plan: dict | None = None) -> None:
        """Compact, and record in the manifest whether every task is done (and ``plan``, a
        planned dataset's summary, :mod:`graspsim.data.planned`)."""
        self.compact()
        if plan is not None:
            self.manifest["plan"] = plan
        self.manifest["complete"] = self.complete
        self.manifest["counts"] = _status_counts(self.records.values())
        self.manifest["shards"] = sorted(p.name for p in self.root.glob("part-*.parquet"))
        if summary is not None:
            self.manifest["summary"] = summary
        self._write_manifest()

    def close(self) -> None:
        """Flush the journal to disk and close it."""
        if self._journal is not None:
            self._journal.flush()
            os.fsync(self._journal.fileno())
            self._journal.close()
            self._journal = None
        if self._lock is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock.fileno(), fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    def __enter__(self) -> DatasetStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _supersedes(old: dict | None, new: dict) -> bool:
    """A grasp's first record stands, except that its shaken record replaces an untested one
    (a planned dataset journals both)."""
    return old is None or (old["status"] == "untested" and new["status"] != "untested")


def _status_counts(records: Iterable[dict]) -> dict[str, int]:
    """Records per status (ok and the rejected ones always named; untested when there are)."""
    counts = {"ok": 0, **dict.fromkeys(REJECTED_STATUSES, 0)}
    for r in records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return counts


# -- reading ------------------------------------------------------------------------------------


def read_manifest(root: str | Path) -> dict:
    """The manifest of a dataset directory (DatasetDirError if there is none)."""
    path = Path(root) / MANIFEST
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DatasetDirError(f"{root} is not a graspsim dataset (no {MANIFEST})") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise DatasetDirError(f"cannot read {path}: {exc}") from None


def read_dataset(root: str | Path, rejected: bool = False, untested: bool = False) -> pa.Table:
    """The dataset's table: the labelled grasps (the shards, in order); with ``rejected`` also
    the unlabelled, unsampled and error records, with ``untested`` the scored grasps a planned
    dataset did not shake; all sorted by object (config order) and index.
    Each file read is first checked against the manifest's checksum
    (:func:`graspsim.integrity.check_files`: DatasetIntegrityError, with the fix, if it differs).
    """
    root = Path(root)
    manifest = read_manifest(root)
    objects = manifest["config"]["dataset"]["objects"]
    sch = schema()
    shards = sorted(root.glob("part-*.parquet"))
    extra = [name for name, wanted in ((REJECTED, rejected), (UNTESTED, untested))
             if wanted and (root / name).is_file()]
    check_files(root, [p.name for p in shards] + extra)  # refuses a corrupted or unrecorded file
    # a dataset written before a column was added reads with that column null
    tables = [pq.read_table(p, schema=sch) for p in shards]
    for name in extra:
        with pa_ipc.open_file(str(root / name)) as reader:
            tables.append(_with_schema(reader.read_all(), sch))
    if not tables:
        return sch.empty_table()
    table = pa.concat_tables([t.replace_schema_metadata(None) for t in tables])
    position = {name: k for k, name in enumerate(objects)}
    obj = [position[o] for o in table.column("object").to_pylist()]
    table = table.append_column("_object_position", pa.array(obj, pa.int64()))
    table = table.sort_by([("_object_position", "ascending"), ("index", "ascending")])
    return table.drop_columns(["_object_position"])


def _with_schema(table: pa.Table, sch: pa.Schema) -> pa.Table:
    """``table`` with the columns of ``sch`` it lacks, null (an older dataset's Arrow file)."""
    for field in sch:
        if field.name not in table.column_names:
            table = table.append_column(field, pa.nulls(table.num_rows, field.type))
    return table.select(sch.names).cast(sch)


def remove(root: str | Path) -> None:
    """Delete a dataset directory entirely (tests, benchmarks)."""
    shutil.rmtree(root, ignore_errors=True)
