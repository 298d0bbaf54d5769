"""The outputs pinned by tests/test_pinned_behaviour.py, and how each is computed.

Shared by the test and by make_pinned.py (which writes the pins), so both compute exactly the
same things. Values go through JSON (floats as repr, NaN as null).

- ``rows.json``: every row and column (but the wall timings) of the datasets ``pinned.toml``,
  ``pinned_jaw.toml`` and ``pinned_stats.toml`` describe (:func:`dataset_rows`);
- ``learning.json``: the experiment's records on a seeded synthetic table
  (:func:`learning_records`; no MuJoCo);
- ``physics.json``: what does not go through chaotic dynamics: the pinned objects' derived
  physics (:func:`object_physics`), closed states of the reference grasps with their scores
  (:func:`closed_states`, re-scored by :func:`rescored`), and quasi-static contact measurements
  (:func:`static_physics`);
- ``environment.json``: the environment all of them were made in
  (:func:`graspsim.environment.environment`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The pinned datasets (one TOML file each beside this module).
CONFIGS = ("pinned", "pinned_jaw", "pinned_stats")
#: Wall-clock timings: the only columns that differ from run to run.
TIMING_COLUMNS = ("sample_seconds", "score_seconds", "shake_seconds")
#: Squeezing force (N) of the pinch measured at each pinned object's friction.
OBJECT_PINCH_FORCE = 15.0


def plain(value):
    """``value`` as JSON gives it back (NaN and infinities as None, numpy scalars as Python's)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):
        return plain(value.tolist())
    return value


def _json(value):
    return json.loads(json.dumps(plain(value)))


def config_path(name: str) -> Path:
    """The TOML file of pinned dataset ``name``."""
    return HERE / f"{name}.toml"


def dataset_rows(path, out) -> list[dict]:
    """Every row and column (but the wall timings) of the dataset ``path`` describes,
    generated on one worker into ``out``, with its rejected rows."""
    import pyarrow.parquet as pq

    from graspsim.data import generate, load_config

    generate(load_config(path), out, workers=1, progress=False)
    rows = pq.read_table(out).to_pylist()
    return [_json({k: v for k, v in row.items() if k not in TIMING_COLUMNS}) for row in rows]


def learning_records() -> dict:
    """The experiment's summary and sweep records, the thesis tables, the trust records and the
    test planner's replay on a seeded synthetic table."""
    from graspsim.learn import ExperimentConfig, make_surrogate_grasps, run_experiment
    from graspsim.learn.active_replay import replay_records
    from graspsim.learn.trust import trust_records
    from graspsim.report.tables import thesis_tables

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
    return _json({
        "summary": result.summary(),
        "tpr_summary": result.tpr_summary(),
        "tables": [t.to_json() for t in thesis_tables(result)],
        "trust": trust,
        "replay": replay,
    })


def pinned_objects() -> list[str]:
    """The objects of the pinned datasets, in order of first appearance."""
    from graspsim.tomlfile import read_toml

    names: list[str] = []
    for config in CONFIGS:
        for name in read_toml(config_path(config))["dataset"]["objects"]:
            if name not in names:
                names.append(name)
    return names


def object_physics(names) -> dict:
    """Each object's derived physics as ``graspsim.objects.load`` gives them (mass, inertia,
    friction, resting pose, decomposition fidelity, ...) and whether ``model.xml`` is what
    the builder writes from them."""
    from graspsim.assets import object_mjcf
    from graspsim.assets.catalog import CATALOG
    from graspsim.objects import load

    out = {}
    for name in names:
        obj = load(name)
        summary = obj.summary()
        for key in ("mjcf", "scene", "builtin"):
            summary.pop(key)
        mesh_file = f"{name}.obj"
        model = object_mjcf.model_xml(name, mesh_file, list(obj.part_files), obj.mass, obj.com,
                                      obj.inertia, obj.friction, CATALOG[name].rgba)
        out[name] = _json({**summary, "inertia": obj.inertia, "principal_axes":
                           obj.principal_axes, "model_xml_as_built":
                           model == obj.mjcf.read_text()})
    return out


def closed_states(names) -> list[dict]:
    """The closed state of every reference grasp of ``names``, for both built-in hands, with
    its score: the input and output of scoring a fixed state (:func:`rescored`)."""
    from graspsim.scoring import score
    from graspsim.sim import close_grasp, reference_grasps

    out = []
    for hand in ("barrett", "parallel_jaw"):
        for name in names:
            for grasp in reference_grasps(name, hand):
                closed = close_grasp(grasp)
                if closed is None or not len(closed.contact_links):
                    continue  # nothing to score: the grasp does not touch the object
                out.append(_json({"hand": hand, "object": name, "grasp": grasp.name,
                                  "closed": closed.to_dict(),
                                  "score": score(closed).to_dict()}))
    return out


def rescored(states: list[dict]) -> list[dict]:
    """The scores of pinned closed states, computed again here (no simulation)."""
    from graspsim.scoring import score
    from graspsim.sim import ClosedGrasp

    return [_json(score(ClosedGrasp.from_dict(s["closed"])).to_dict()) for s in states]


def static_physics(names) -> dict:
    """Quasi-static contact measurements: the 21 of ``graspsim validate`` (pinches, twist,
    the hand's creep, lag, fingertip force, closing time) and, per object, the heaviest box a
    15 N pinch holds at the object's friction (the pad-on-material coefficient)."""
    from graspsim.objects import load
    from graspsim.sim import ShakeConfig, rigs
    from graspsim.sim.validate import HELD_SLIP, validate

    config = ShakeConfig()
    report = validate(config)
    pad = rigs.Pad.barrett_distal()
    pinch = {}
    for name in names:
        mu = load(name).friction
        expected = 2.0 * mu * OBJECT_PINCH_FORCE / rigs.GRAVITY
        pinch[name] = rigs.largest_held(
            lambda m, mu=mu: rigs.pinch_slip(config.scene, mu, OBJECT_PINCH_FORCE, m, pad)
            < HELD_SLIP, expected)
    return _json({"validation": {c.name: c.measured for c in report.checks},
                  "object_pinch": pinch})


def reshaken(rows: list[dict], path) -> list[dict]:
    """The trials of the pinned rows' grasps (restored bit for bit from the rows), run again
    with each row's trial seed under the config's protocol: ``{grasp_id, trial_status}``."""
    from graspsim.data import load_config
    from graspsim.data.record import record_grasp
    from graspsim.sim import TrialRunner, shake_scene

    config = load_config(path)
    hand = config.dataset.hand
    runners, out = {}, []
    for row in rows:
        if row["status"] != "ok":
            continue
        if row["object"] not in runners:
            runners[row["object"]] = TrialRunner(
                shake_scene(row["object"], config.shake.scene, hand), config.shake)
        result = runners[row["object"]].shake(record_grasp(row, hand), row["n_trials"],
                                              row["trial_seed"], nthread=1, with_closed=False)
        out.append({"grasp_id": row["grasp_id"],
                    "trial_status": [t.status for t in result.trials]})
    return out
