"""Benchmark: build the nine thesis objects cold (CoACD runs) and cached (the folder's key matches).

Builds into a temporary folder so the repository's objects are untouched. Prints one JSON line:
``cold_seconds``, ``cached_seconds``, their ``speedup``, and per-object cold times and part counts.

    .venv/bin/python experiments/benchmarks/objects.py
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from graspsim import objects


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        per_object = {}
        start = time.perf_counter()
        for name in objects.builtin_names():
            t = time.perf_counter()
            model, report = objects.build(name, root=root)
            assert not report["cached"]
            per_object[name] = {"seconds": round(time.perf_counter() - t, 3),
                                "parts": len(model.part_files)}
        cold = time.perf_counter() - start
        start = time.perf_counter()
        for name in objects.builtin_names():
            _, report = objects.build(name, root=root)
            assert report["cached"]
        cached = time.perf_counter() - start
    print(json.dumps({"benchmark": "objects", "cold_seconds": round(cold, 3),
                      "cached_seconds": round(cached, 4), "speedup": round(cold / cached, 1),
                      "per_object": per_object}))


if __name__ == "__main__":
    main()
