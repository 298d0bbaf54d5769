"""The outputs pinned by tests/test_pinned_behaviour.py: dataset rows and learning records.

Shared by the test and by make_pinned.py (which writes rows.json and learning.json), so both
compute exactly the same things. Values go through JSON (floats as repr, NaN as null).
"""

from __future__ import annotations

import json
import math

#: Wall-clock timings: the only columns that differ from run to run.
TIMING_COLUMNS = ("sample_seconds", "score_seconds", "shake_seconds")


def _plain(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):
        return _plain(value.item())
    return value


def dataset_rows(config_path, out) -> list[dict]:
    """Every row and column (but the wall timings) of the dataset ``config_path`` describes,
    generated on one worker into ``out``, with its rejected rows."""
    import pyarrow.parquet as pq

    from graspsim.data import generate, load_config

    generate(load_config(config_path), out, workers=1, progress=False)
    rows = pq.read_table(out).to_pylist()
    return [_plain({k: v for k, v in row.items() if k not in TIMING_COLUMNS}) for row in rows]


def learning_records() -> dict:
    """The experiment's summary and sweep records, the thesis tables, the trust records and the
    test planner's replay on a seeded synthetic table."""
    from graspsim.learn import ExperimentConfig, make_surrogate_grasps, run_experiment
    from graspsim.learn.active_replay import replay_records
    from graspsim.learn.trust import trust_records

    try:
        from graspsim.report.tables import thesis_tables
    except ImportError:  # before the house move the tables lived in graspsim.learn
        from graspsim.learn import thesis_tables  # type: ignore[attr-defined]

    grasps = make_surrogate_grasps(150, seed=4)
    config = ExperimentConfig(n_splits=3, seed=1, bin_sizes=(10, 30),
                              energy_thresholds=(25.0, 30.0), n_jobs=1,
                              table_bin_size=30, table_energy_threshold=30.0)
    result = run_experiment(grasps, config)
    trust = trust_records(grasps, surrogate="energy", threshold=30.0, targets=(0.8, 0.9),
                          n_splits=4, seed=2, classifiers=("global_lr", "local_lr"))
    replay = replay_records(make_surrogate_grasps(300, seed=4), surrogate="energy",
                            threshold=30.0, budgets=(120,), batch_size=40, target=0.7,
                            repeats=2, seed=5)
    return json.loads(json.dumps(_plain({
        "summary": result.summary(),
        "tpr_summary": result.tpr_summary(),
        "tables": [t.to_json() for t in thesis_tables(result)],
        "trust": trust,
        "replay": replay,
    })))
