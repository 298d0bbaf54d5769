"""Write the pinned outputs that tests/test_pinned_behaviour.py compares against.

    MUJOCO_GL=egl .venv/bin/python tests/data/pinned/make_pinned.py

Run it only to pin a deliberate change of the dataset rows or the experiment records (say in the
commit which columns or records moved, and why). It was first run on commit 93c05f7, before the
house move (issue 16), whose promise is that these outputs do not move.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from pinned_outputs import dataset_rows, learning_records  # noqa: E402


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rows = {name: dataset_rows(HERE / f"{name}.toml", Path(tmp) / name)
                for name in ("pinned", "pinned_jaw")}
    (HERE / "rows.json").write_text(json.dumps(rows, indent=1, sort_keys=True) + "\n")
    (HERE / "learning.json").write_text(
        json.dumps(learning_records(), indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
