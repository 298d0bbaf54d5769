"""The same config gives the same dataset rows and the same experiment records.

The pinned outputs in ``tests/data/pinned`` were written by ``make_pinned.py`` on the code
before the house move (issue 16, commit 93c05f7); a refactor must reproduce them exactly: every
column of every row but the wall-clock timings, every learning record, float for float (JSON
keeps a float's exact repr). A deliberate change of the rows or records re-runs make_pinned.py
and says in its commit which ones moved and why.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

PINNED = Path(__file__).parent / "data" / "pinned"
sys.path.insert(0, str(PINNED))

from pinned_outputs import dataset_rows, learning_records  # noqa: E402


def _differences(before, after, path="", out=None):
    """Paths (``[row].column`` style) where two JSON values differ, at most 20."""
    out = [] if out is None else out
    if len(out) >= 20:
        return out
    if isinstance(before, dict) and isinstance(after, dict):
        for key in sorted(set(before) | set(after)):
            if key not in before or key not in after:
                out.append(f"{path}.{key}: only {'after' if key in after else 'before'}")
            else:
                _differences(before[key], after[key], f"{path}.{key}", out)
    elif isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
        for i, (a, b) in enumerate(zip(before, after, strict=True)):
            _differences(a, b, f"{path}[{i}]", out)
    elif before != after or type(before) is not type(after):
        out.append(f"{path}: before {before!r}, after {after!r}")
    return out


def _pinned(name: str):
    return json.loads((PINNED / name).read_text())


@pytest.mark.parametrize("config", ["pinned", "pinned_jaw"])
def test_dataset_rows_are_pinned(config, tmp_path):
    before = _pinned("rows.json")[config]
    after = json.loads(json.dumps(dataset_rows(PINNED / f"{config}.toml", tmp_path / config)))
    assert len(after) == len(before) > 0
    assert {row["status"] for row in after} == {"ok"}
    assert _differences(before, after) == []


def test_learning_records_are_pinned():
    before = _pinned("learning.json")
    after = learning_records()
    assert len(after["summary"]) == len(before["summary"]) > 0
    assert _differences(before, after) == []


def test_the_comparison_sees_a_changed_cell():
    rows = _pinned("rows.json")["pinned"]
    moved = json.loads(json.dumps(rows))
    moved[1]["energy_contact"] = moved[1]["energy_contact"] + 1e-12
    assert _differences(rows, moved) == [
        f"[1].energy_contact: before {rows[1]['energy_contact']!r}, "
        f"after {moved[1]['energy_contact']!r}"]
