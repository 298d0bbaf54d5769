"""``graspsim verify DIR``: is a dataset folder what its manifest says it is?

Checks every file the manifest vouches for (SHA-256 and size, :mod:`graspsim.integrity`), that
each shard opens and holds the recorded number of rows, that no shard is unknown to the
manifest, that the journal's records parse and agree with the manifest's counts, and that the
objects and hand the dataset was made with are the ones here (the manifest's provenance,
:mod:`graspsim.data.provenance`: a rebuilt object or an edited hand is a problem).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as pa_ipc
import pyarrow.parquet as pq

from graspsim.data import provenance
from graspsim.data.dataset import JOURNAL, JOURNAL_DIR, REJECTED, UNTESTED, read_manifest
from graspsim.integrity import _fix, planned_tests, problems, recorded


@dataclasses.dataclass
class VerifyReport:
    """What :func:`verify` found: ``problems`` (the folder is damaged when there are any),
    ``notes``, and per file its ``ok``, ``rows`` and ``bytes``."""

    root: Path
    problems: list[str]
    notes: list[str]
    files: dict[str, dict]
    #: objects or hand that differ from those the dataset was made with (problems too)
    changed: list[str] = dataclasses.field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no problem was found."""
        return not self.problems

    def to_dict(self) -> dict:
        """The report as JSON-ready data, with the command that rebuilds a damaged folder (or,
        when only its objects or hand changed, what to do about them)."""
        damaged = len(self.problems) > len(self.changed)
        fix = _fix(self.root) if damaged else (CHANGED_FIX if self.changed else None)
        return {"dataset": str(self.root), "ok": self.ok, "problems": self.problems,
                "changed": self.changed, "notes": self.notes, "files": self.files, "fix": fix}


#: What to do when the objects or hand here are not the dataset's.
CHANGED_FIX = ("the folder is intact, but its labels belong to the objects and hand its manifest "
               "records: rebuild the changed object (or restore the hand) as it was, or "
               "generate the dataset again into a new --out")


def _rows(path: Path) -> int:
    if path.name in (REJECTED, UNTESTED):
        with pa_ipc.open_file(str(path)) as reader:
            return reader.read_all().num_rows
    return pq.read_metadata(path).num_rows


def verify(root: str | Path) -> VerifyReport:
    """Check a dataset folder (DatasetDirError if it holds no readable manifest)."""
    root = Path(root)
    manifest = read_manifest(root)
    found = problems(root)
    notes, files = [], {}
    checksums = recorded(root) or {}
    for name, expected in sorted(checksums.items()):
        path = root / name
        entry = {"bytes": expected.get("bytes"), "rows": expected.get("rows"), "ok": True}
        if any(p.startswith(f"{name} ") for p in found):
            entry["ok"] = False
        elif path.is_file():
            try:
                rows = _rows(path)
            except (pa.ArrowInvalid, OSError) as exc:
                found.append(f"{name} cannot be read ({exc})")
                entry["ok"] = False
            else:
                if expected.get("rows") is not None and rows != expected["rows"]:
                    found.append(f"{name} holds {rows} rows, {expected['rows']} recorded")
                    entry["ok"] = False
        files[name] = entry
    journal = root / JOURNAL_DIR / JOURNAL
    ids = set()
    if journal.is_file():
        lines = journal.read_bytes().split(b"\n")
        for k, line in enumerate(lines):
            if not line.strip():
                continue
            try:
                ids.add(json.loads(line)["grasp_id"])
            except (json.JSONDecodeError, KeyError, TypeError):
                if k == len(lines) - 1:
                    notes.append("the journal's last line is torn (a killed job); the next "
                                 "'graspsim generate' on the folder cuts it off")
                else:
                    found.append(f"{JOURNAL_DIR}/{JOURNAL} line {k + 1} is not a record")
    else:
        notes.append("no journal: the shards cannot be rebuilt if they are damaged")
    counts = manifest.get("counts") or {}
    if journal.is_file() and counts and sum(counts.values()) != len(ids):
        found.append(f"the journal holds {len(ids)} grasps, the manifest counts "
                     f"{sum(counts.values())}")
    if not manifest.get("complete"):
        tests = planned_tests(manifest)
        if tests and len(ids) == manifest.get("tasks"):
            notes.append(f"incomplete: every grasp is scored, the plan of {tests} tests has not "
                         "run to its end (rerun 'graspsim generate ... --plan-tests "
                         f"{tests}' to resume)")
        else:
            notes.append(f"incomplete: {len(ids)} of {manifest.get('tasks')} grasps done (rerun "
                         "'graspsim generate' to resume)")
    changed: list[str] = []
    recorded_provenance = manifest.get("provenance")
    if recorded_provenance is None:
        notes.append("the manifest records no object or hand digests (a dataset made before "
                     "graspsim recorded them): its objects and hand are not checked")
    else:
        here, unchecked = provenance.current(recorded_provenance)
        changed = provenance.changes(recorded_provenance, here)
        found += changed
        notes += unchecked
    return VerifyReport(root, found, notes, files, changed)
