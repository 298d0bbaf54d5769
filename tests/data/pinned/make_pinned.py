"""Write (or check) the pinned outputs that tests/test_pinned_behaviour.py compares against.

    make pin       # = MUJOCO_GL=egl .venv/bin/python tests/data/pinned/make_pinned.py
    .venv/bin/python tests/data/pinned/make_pinned.py --check   # what moved; writes nothing

Write them only to pin a deliberate change of the dataset rows, the experiment records or the
environment (a new lock); say in the commit which outputs moved, and why. ``--check`` (what
``make lock`` runs after refreshing the lock) computes every pinned output in this environment
and prints, per file, what moved and the environment's differences from the pins'.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import pinned_outputs as po  # noqa: E402


def compute() -> dict[str, object]:
    """Every pinned file's content, computed in this environment."""
    from graspsim.environment import environment

    with tempfile.TemporaryDirectory() as tmp:
        rows = {name: po.dataset_rows(po.config_path(name), Path(tmp) / name)
                for name in po.CONFIGS}
    names = po.pinned_objects()
    return {
        "rows.json": rows,
        "learning.json": po.learning_records(),
        "physics.json": {"objects": po.object_physics(names),
                         "closed_states": po.closed_states(names),
                         "static": po.static_physics(names)},
        "environment.json": environment(),
    }


def _count_moved(before, after) -> int:
    if isinstance(before, dict) and isinstance(after, dict):
        return sum(_count_moved(before.get(k), after.get(k)) for k in set(before) | set(after))
    if isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
        return sum(_count_moved(a, b) for a, b in zip(before, after, strict=True))
    return int(before != after or type(before) is not type(after))


def check(outputs: dict) -> int:
    """Print what moved against the pins; 0 when nothing did, 1 otherwise."""
    from graspsim.environment import bitwise_differences

    pinned_env = json.loads((HERE / "environment.json").read_text())
    env = bitwise_differences(pinned_env, outputs["environment.json"])
    print("environment: " + ("the pins'" if not env else "differs from the pins': "
                             + "; ".join(env)))
    moved = 0
    for name, value in outputs.items():
        if name == "environment.json":
            continue
        before = json.loads((HERE / name).read_text())
        after = json.loads(json.dumps(value))
        parts = []
        for key in sorted(set(before) | set(after)) if isinstance(before, dict) else [None]:
            b = before.get(key) if key is not None else before
            a = after.get(key) if key is not None else after
            n = _count_moved(b, a)
            if n:
                parts.append(f"{key}: {n} value{'s' if n > 1 else ''} moved")
        moved += bool(parts)
        print(f"{name}: " + ("unchanged" if not parts else "; ".join(parts)))
    if moved or env:
        print("tests/test_pinned_behaviour.py compares bit for bit only in the pins' environment"
              " and runs its equivalence checks everywhere; re-pin with 'make pin' once the "
              "moves are understood, and say in the commit which outputs moved and why")
    return 1 if moved else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="print what moved; write nothing")
    args = parser.parse_args(argv)
    outputs = compute()
    if args.check:
        check(outputs)
        return 0
    for name, value in outputs.items():
        (HERE / name).write_text(json.dumps(value, indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
