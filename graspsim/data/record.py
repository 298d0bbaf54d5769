"""One record per grasp: its columns, their units, and how a record is built.

Every column is snake_case; its unit (``"m"``, ``"rad"``, ``"deg"``, ``"1"`` for
dimensionless, ``""`` for text and counts) and meaning are in the Arrow field's metadata
(``field.metadata[b"unit"]``, ``[b"description"]``). The grasp pose is in the object's frame
(graspsim.sim.grasp); the closed state is the nominal trial's state after closing and settling,
before the lift, which is also what the scores are computed from.

Statuses (column ``status``): ``ok`` (sampled, scored, at least one valid trial: labelled),
``unlabelled`` (no valid trial: every trial unstable or invalid; ``success_rate`` and ``label``
null), ``unsampled`` (no acceptable grasp within ``[sampler] max_attempts``; only the identity,
seed, attempts and reason columns are set), ``error`` (sampling, scoring or shaking raised;
``reason`` says which and why; the columns computed before are set) and ``untested`` (sampled
and scored, not shaken: a planned dataset, ``[plan] tests``, shakes only the grasps its test
planner picks; the shake columns are null).

Planned datasets (:mod:`graspsim.data.planned`) also set ``test_role`` (``explore`` or
``certify``: why the planner picked the grasp) and ``test_batch`` (the planner's batch, from 0)
on the grasps they shake; both are null in a dataset that shakes every grasp.

Epsilon and volume: the metric columns ``epsilon`` and ``wrench_volume`` are the thesis' metrics
10 and 11 (``max(eps, 0)`` and the 6-D GWS volume, both 0 without force closure);
``gws_epsilon`` is the raw Ferrari-Canny epsilon (-1 without force closure) and
``force_closure`` whether the real contacts give it. The GWS volume is not repeated (it *is*
``wrench_volume``).

Per-trial columns (``trial_*``) are lists with one element per trial, in trial order; a slip
that was not measured (an invalid or unstable trial, or the shake phase of a trial that failed
at the lift) is null.

Timing columns (:data:`TIMING_COLUMNS`, wall seconds) are the only ones that differ between two
runs of the same config.
"""

from __future__ import annotations

import math

import pyarrow as pa

from graspsim.assets.barrett import FINGERS
from graspsim.assets.hand_names import DEFAULT_HAND
from graspsim.schema import (
    ENERGY_COLUMNS,
    METRIC_NAMES,
    RECORD_STATUSES,
    TRIAL_STATUSES,
)
from graspsim.surrogates import BY_COLUMN, SCORED

#: The Arrow types of the columns.
FLOAT, INT, STRING, BOOL = pa.float64(), pa.int64(), pa.string(), pa.bool_()
FLOAT_LIST, STRING_LIST = pa.list_(FLOAT), pa.list_(STRING)

_METRIC_UNITS = {
    "equilateralness": "1", "grasp_volume": "cm^3", "finger_extension": "1",
    "finger_spread": "1", "finger_limit": "1", "parallel_symmetry": "1",
    "perpendicular_symmetry": "1", "volume_enclosed": "1", "skewness": "deg",
    # the surrogates among the metrics (epsilon, wrench_volume): their units are the registry's
    **{s.column: s.unit for s in SCORED if s.column in METRIC_NAMES},
}
#: The surrogate the shake fills (graspsim.surrogates).
_NOMINAL = BY_COLUMN["nominal_held"]
#: The surrogates that are not metrics (the energies), in the registry's order.
_SURROGATE_COLUMNS = tuple(s for s in SCORED if s.column not in METRIC_NAMES)

# name, type, unit, description; "flatten" for the CSV export: "join" (";"-joined) or "expand"
# (one column per element, name_0, name_1, ...)
_COLUMNS: list[tuple] = [
    ("grasp_id", STRING, "", "object name and zero-padded index, e.g. soda_can-0007"),
    ("object", STRING, "", "object name"),
    ("index", INT, "", "grasp index within the object, 0-based"),
    ("status", STRING, "", "ok, unlabelled, unsampled or error"),
    ("reason", STRING, "", "why the status is not ok (empty for ok)"),
    ("seed", INT, "", "the dataset seed"),
    ("object_key", INT, "", "stable 32-bit key of the object name (seeds)"),
    ("trial_seed", INT, "", "the grasp's shake seed; trial i uses default_rng([trial_seed, i])"),
    ("sample_attempts", INT, "", "candidates the sampler proposed for this grasp"),
    *[(f"position_{a}", FLOAT, "m", f"palm origin {a}, object frame") for a in "xyz"],
    *[(f"quaternion_{a}", FLOAT, "1", f"palm orientation quaternion {a}, object frame")
      for a in "wxyz"],
    ("spread", FLOAT, "rad", "spread of the pre-shape"),
    *[(f"preshape_{f}", FLOAT, "rad", f"pre-curl of {f} before closing") for f in FINGERS],
    ("closed_spread", FLOAT, "rad", "spread joint after closing"),
    *[(f"closed_proximal_{f}", FLOAT, "rad", f"{f} proximal joint after closing")
      for f in FINGERS],
    *[(f"closed_distal_{f}", FLOAT, "rad", f"{f} distal joint after closing")
      for f in FINGERS],
    ("object_shift", FLOAT, "m", "how far the object moved from rest while the hand closed"),
    ("n_contacts", INT, "", "real hand-object contacts of the closed state"),
    ("n_fingers", INT, "", "fingers touching the object"),
    ("fingers_touching", STRING_LIST, "", "fingers touching the object (f1, f2, f3)", "join"),
    ("contact_links", STRING_LIST, "", "hand links touching the object, sorted, distinct", "join"),
    ("table_links", STRING_LIST, "", "hand links touching the table (fingertips only)", "join"),
    ("contact_force", FLOAT, "N", "sum of the normal forces of the hand-object contacts"),
    ("contact_distances_mm", FLOAT_LIST, "mm", "distance of each of the 19 virtual contacts to the "
     "object surface", "expand"),
    *[(name, FLOAT, _METRIC_UNITS[name], f"thesis metric {name}") for name in METRIC_NAMES],
    *[(s.column, FLOAT, s.unit, s.description) for s in _SURROGATE_COLUMNS],
    ("gws_epsilon", FLOAT, "1", "raw L1 epsilon of the real contacts, -1 without force closure"),
    ("force_closure", BOOL, "", "the real contacts give force closure"),
    ("n_trials", INT, "", "shake trials run"),
    *[(f"n_{s}", INT, "", f"trials with status {s}") for s in TRIAL_STATUSES],
    ("success_rate", FLOAT, "1", "held trials / valid trials; null without a valid trial"),
    ("label", BOOL, "", "success_rate >= [shake] success_threshold; null without a valid trial"),
    ("trial_status", STRING_LIST, "", "per trial: success, failure, unstable or invalid", "expand"),
    ("trial_reason", STRING_LIST, "", "per trial: why it is not a success", "expand"),
    ("trial_failure_mode", STRING_LIST, "", "per trial: never_lifted, dropped_lift, "
     "dropped_shake or slipped (empty unless failure)", "expand"),
    ("trial_failure_phase", STRING_LIST, "", "per trial: the phase it failed in: lift, shake_x, "
     "shake_y, shake_z, twist or hold (empty unless failure)", "expand"),
    ("trial_failure_time", FLOAT_LIST, "s", "per trial: when it was lost or slipped past the "
     "limit for good (null unless dropped or slipped)", "expand"),
    *[(f"trial_slip_{phase}_{kind}", FLOAT_LIST, unit, f"per trial: object slip in the palm over "
       f"the {phase} phase{'s' if phase == 'total' else ''} ({kind})", "expand")
      for phase in ("close", "lift", "shake", "total")
      for kind, unit in (("translation", "m"), ("rotation", "deg"))],
    ("trial_height_gain", FLOAT_LIST, "m", "per trial: object height at the end above its rest "
     "height", "expand"),
    ("trial_deepest_penetration", FLOAT_LIST, "m", "per trial: deepest contact penetration",
     "expand"),
    ("trial_tracking_error", FLOAT_LIST, "m", "per trial: largest palm tracking error while "
     "shaking", "expand"),
    ("trial_max_object_speed", FLOAT_LIST, "m/s", "per trial: fastest object speed", "expand"),
    ("trial_simulated_seconds", FLOAT_LIST, "s", "per trial: simulated time (shorter when the "
     "trial failed at the lift)", "expand"),
    ("trial_contacts_end", pa.list_(STRING_LIST), "", "per trial: hand links touching the object "
     "at the end", "expand"),
    ("trial_warnings", STRING_LIST, "", "per trial: MuJoCo warnings as name=count;...", "expand"),
    *[(f"trial_offset_{a}", FLOAT_LIST, "m", f"per trial: palm position noise {a}", "expand")
      for a in "xyz"],
    ("trial_angle", FLOAT_LIST, "deg", "per trial: palm orientation noise angle", "expand"),
    ("trial_mass_factor", FLOAT_LIST, "1", "per trial: object mass factor", "expand"),
    ("trial_friction_factor", FLOAT_LIST, "1", "per trial: object friction factor", "expand"),
    ("trial_shake_phases", pa.list_(FLOAT_LIST), "rad", "per trial: phases of the shake segments",
     "expand"),
    ("nominal_status", STRING, "", "[shake] nominal_trial: status of the unperturbed trial "
     "(success, failure, unstable or invalid; null when not run); never part of the label"),
    (_NOMINAL.column, FLOAT, _NOMINAL.unit, _NOMINAL.description),
    ("test_role", STRING, "", "planned datasets: why the test planner shook this grasp, explore or "
     "certify (null when every grasp is shaken)"),
    ("test_batch", INT, "", "planned datasets: the test planner's batch, from 0 (null when every "
     "grasp is shaken)"),
    ("shake_backend", STRING, "", "what stepped the trials: mujoco (MuJoCo's C library) or warp "
     "(MuJoCo Warp; [shake] backend); null when not shaken"),
    ("sample_seconds", FLOAT, "s", "wall time sampling the grasp"),
    ("score_seconds", FLOAT, "s", "wall time scoring the grasp"),
    ("shake_seconds", FLOAT, "s", "wall time of the shake trials (and of the nominal trial with "
     "[shake] nominal_trial)"),
]

COLUMNS: tuple[str, ...] = tuple(c[0] for c in _COLUMNS)
UNITS: dict[str, str] = {c[0]: c[2] for c in _COLUMNS}
#: Wall-clock columns: the only ones that differ between runs of one config.
TIMING_COLUMNS = ("sample_seconds", "score_seconds", "shake_seconds")
#: List columns with one element per trial.
TRIAL_COLUMNS = tuple(c[0] for c in _COLUMNS if c[0].startswith("trial_") and c[0] != "trial_seed")
#: Columns set for every status.
IDENTITY_COLUMNS = ("grasp_id", "object", "index", "status", "reason", "seed", "object_key",
                    "trial_seed")
#: Columns that may be null (or hold nulls) in an "ok" record.
NULLABLE_WHEN_OK = ("trial_slip_close_translation", "trial_slip_close_rotation",
                    "trial_slip_lift_translation", "trial_slip_lift_rotation",
                    "trial_slip_shake_translation", "trial_slip_shake_rotation",
                    "trial_slip_total_translation", "trial_slip_total_rotation",
                    "trial_tracking_error", "trial_failure_time", "test_role", "test_batch",
                    "nominal_status", "nominal_held")
#: Columns of the shake trials (null in an "untested" record).
SHAKE_COLUMNS = ("n_trials", *(f"n_{s}" for s in TRIAL_STATUSES), "success_rate", "label",
                 *TRIAL_COLUMNS, "nominal_status", "nominal_held", "shake_backend")


def schema(metadata: dict[str, str] | None = None) -> pa.Schema:
    """The dataset's Arrow schema; ``metadata`` goes into the schema-level metadata."""
    fields = []
    for column in _COLUMNS:
        name, type_, unit, doc = column[:4]
        meta = {"unit": unit, "description": doc}
        if len(column) > 4:
            meta["flatten"] = column[4]
        fields.append(pa.field(name, type_, nullable=True, metadata=meta))
    return pa.schema(fields, metadata=metadata)


def flatten_mode(field: pa.Field) -> str:
    """"join", "expand" or "" (a scalar) for the CSV export."""
    return (field.metadata or {}).get(b"flatten", b"").decode()


# -- building records ----------------------------------------------------------------------------


def _num(value) -> float | None:
    """A finite float, or None."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _identity(task, status: str, reason: str = "") -> dict:
    return {"grasp_id": task.grasp_id, "object": task.object, "index": task.index,
            "status": status, "reason": reason, "seed": task.seed,
            "object_key": task.object_key, "trial_seed": task.trial_seed}


def _timings(timings: dict) -> dict:
    return {k: _num(v) for k, v in timings.items()}


def _sampled_fields(sampled, runner) -> dict:
    g, c = sampled.grasp, sampled.closed
    out = {"sample_attempts": int(sampled.attempts)}
    out.update({f"position_{a}": _num(v) for a, v in zip("xyz", g.position, strict=True)})
    out.update({f"quaternion_{a}": _num(v) for a, v in zip("wxyz", g.quaternion, strict=True)})
    out["spread"] = _num(g.spread)
    # a hand with fewer fingers (or no distal joints) leaves the other columns missing
    for i, f in enumerate(FINGERS):
        out[f"preshape_{f}"] = _num(g.preshape[i]) if i < len(g.preshape) else None
    out["closed_spread"] = _num(c.spread)
    for i, f in enumerate(FINGERS):
        out[f"closed_proximal_{f}"] = _num(c.proximal[i]) if i < len(c.proximal) else None
        out[f"closed_distal_{f}"] = _num(c.distal[i]) if i < len(c.distal) else None
    rest = runner.scene.object_pose
    out["object_shift"] = _num(sum((c.object_pose[k, 3] - rest[k, 3]) ** 2
                                   for k in range(3)) ** 0.5)
    out["n_contacts"] = len(c.contact_links)
    out["fingers_touching"] = list(sampled.fingers)
    out["n_fingers"] = len(sampled.fingers)
    out["contact_links"] = sorted(set(c.contact_links))
    out["table_links"] = list(c.table_links)
    out["contact_force"] = _num(sum(float(f) for f in c.contact_forces))
    return out


def _score_fields(scored) -> dict:
    out = {"contact_distances_mm": [_num(v) for v in scored.contact_distances_mm]}
    out.update({name: _num(scored.metrics[name]) for name in METRIC_NAMES})
    out.update({s.column: _num(s.value(scored)) for s in _SURROGATE_COLUMNS})
    out["gws_epsilon"] = _num(scored.gws_epsilon)
    out["force_closure"] = bool(scored.gws_epsilon > 0)
    return out


def _pair(slip, k: int) -> float | None:
    return None if slip is None else _num(slip[k])


def _shake_fields(result) -> dict:
    trials = result.trials
    counts = result.statuses
    out = {"n_trials": len(trials), **{f"n_{s}": int(counts[s]) for s in TRIAL_STATUSES},
           "success_rate": _num(result.success_rate),
           "label": None if result.label is None else bool(result.label),
           "trial_status": [t.status for t in trials],
           "trial_reason": [t.reason for t in trials],
           "trial_failure_mode": [t.failure_mode for t in trials],
           "trial_failure_phase": [t.failure_phase for t in trials],
           "trial_failure_time": [_num(t.failure_time) for t in trials]}
    for phase in ("close", "lift", "shake", "total"):
        slips = [getattr(t, f"slip_{phase}") for t in trials]
        out[f"trial_slip_{phase}_translation"] = [_pair(s, 0) for s in slips]
        out[f"trial_slip_{phase}_rotation"] = [_pair(s, 1) for s in slips]
    out["trial_height_gain"] = [_num(t.object_height_gain) for t in trials]
    out["trial_deepest_penetration"] = [_num(t.deepest_penetration) for t in trials]
    out["trial_tracking_error"] = [_num(t.tracking_error) for t in trials]
    out["trial_max_object_speed"] = [_num(t.max_object_speed) for t in trials]
    out["trial_simulated_seconds"] = [_num(t.simulated_seconds) for t in trials]
    out["trial_contacts_end"] = [list(t.contacts_end) for t in trials]
    out["trial_warnings"] = [";".join(f"{k}={v}" for k, v in sorted(t.warnings.items()))
                             for t in trials]
    perts = [t.perturbation or {} for t in trials]
    for k, a in enumerate("xyz"):
        out[f"trial_offset_{a}"] = [_num(p["offset"][k]) if "offset" in p else None
                                    for p in perts]
    out["trial_angle"] = [_num(p.get("angle_deg")) for p in perts]
    out["trial_mass_factor"] = [_num(p.get("mass_factor")) for p in perts]
    out["trial_friction_factor"] = [_num(p.get("friction_factor")) for p in perts]
    out["trial_shake_phases"] = [[_num(v) for v in (p.get("shake_phases") or [])]
                                 for p in perts]
    out["shake_backend"] = result.backend
    if result.nominal is not None:  # only with [shake] nominal_trial: other records keep keys
        out["nominal_status"] = result.nominal.status
        out["nominal_held"] = 1.0 if result.nominal.status == "success" else 0.0
    return out


def _scores_status(scores: dict, status: str, hand: str = DEFAULT_HAND) -> tuple[str, str]:
    """``status`` with no reason, or error when a metric of the hand or an energy is not finite
    (the learner's columns must be finite in every labelled row; a metric that does not apply
    to the hand, HandSpec.metrics, is missing by design)."""
    from graspsim.assets.hands import get_hand

    metrics = get_hand(hand).metrics
    missing = [name for name in (*metrics, *ENERGY_COLUMNS) if scores[name] is None]
    return ("error", f"scoring: non-finite values in {missing}") if missing else (status, "")


def _shake_status(result) -> tuple[str, str]:
    """ok, or unlabelled (with the reason) when no trial was valid."""
    if result.success_rate is not None:
        return "ok", ""
    counts = result.statuses
    return "unlabelled", (f"no valid trial ({counts['unstable']} unstable, "
                          f"{counts['invalid']} invalid)")


def grasp_record(task, sampled, scored, result, runner, timings: dict) -> dict:
    """The record of a sampled, scored and shaken grasp: status ok, unlabelled, or error when a
    metric or energy is not finite (NaN or infinite values are stored as null)."""
    scores = _score_fields(scored)
    status, reason = _scores_status(scores, "ok", task.hand)
    if status == "ok":
        status, reason = _shake_status(result)
    return {**_identity(task, status, reason), **_sampled_fields(sampled, runner),
            **scores, **_shake_fields(result), **_timings(timings)}


def shaken_record(scored: dict, result, shake_seconds: float) -> dict:
    """What :func:`grasp_record` gives, from the grasp's "score" record (:func:`untested_record`)
    and its trials shaken apart (the Warp executor, :mod:`graspsim.data.warp_jobs`): status ok
    or unlabelled, or the scored record's error when a score was not finite."""
    status, reason = scored["status"], scored["reason"]
    if status == "untested":
        status, reason = _shake_status(result)
    return {**scored, "status": status, "reason": reason, **_shake_fields(result),
            "shake_seconds": _num(shake_seconds)}


def untested_record(task, sampled, scored, runner, timings: dict) -> dict:
    """The record of a sampled and scored grasp that is not shaken (yet): status untested, or
    error when a metric or energy is not finite (as :func:`grasp_record`)."""
    scores = _score_fields(scored)
    status, reason = _scores_status(scores, "untested", task.hand)
    return {**_identity(task, status, reason), **_sampled_fields(sampled, runner), **scores,
            **_timings(timings)}


def record_grasp(record: dict, hand: str = DEFAULT_HAND):
    """The :class:`graspsim.sim.Grasp` a record of a ``hand`` dataset (its config's
    ``[dataset] hand``) stores, restored bit for bit (:meth:`Grasp.restored`), so its trials
    can be run again exactly."""
    from graspsim.sim.grasp import Grasp

    # a hand with fewer fingers than the record's columns leaves the others null
    preshape = [v for f in FINGERS if (v := record[f"preshape_{f}"]) is not None]
    return Grasp.restored(record["object"], [record[f"position_{a}"] for a in "xyz"],
                          [record[f"quaternion_{a}"] for a in "wxyz"], record["spread"],
                          preshape, name=record["grasp_id"], hand=hand)


def tested_record(untested: dict, result, shake_seconds: float, role: str, batch: int) -> dict:
    """An untested record with the trials of its grasp: status ok, or unlabelled without a
    valid trial; ``role`` and ``batch`` say why the planner picked it."""
    status, reason = _shake_status(result)
    return {**untested, "status": status, "reason": reason, **_shake_fields(result),
            "shake_seconds": _num(shake_seconds), "test_role": role, "test_batch": int(batch)}


def untested_error(untested: dict, exc: BaseException, shake_seconds: float, role: str,
                   batch: int) -> dict:
    """An untested record whose trials raised ``exc`` (status error)."""
    return {**untested, "status": "error", "reason": f"shaking: {type(exc).__name__}: {exc}",
            "shake_seconds": _num(shake_seconds), "test_role": role, "test_batch": int(batch)}


def unsampled_record(task, reason: str, timings: dict) -> dict:
    """A grasp the sampler found no acceptable candidate for."""
    return {**_identity(task, "unsampled", reason),
            "sample_attempts": int(task.sampler.max_attempts), **_timings(timings)}


def error_record(task, stage: str, exc: BaseException, timings: dict, sampled=None,
                 runner=None, scored=None) -> dict:
    """A grasp whose ``stage`` raised ``exc``; the fields computed before are kept."""
    out = _identity(task, "error", f"{stage}: {type(exc).__name__}: {exc}")
    if sampled is not None:
        out.update(_sampled_fields(sampled, runner))
    if scored is not None:
        out.update(_score_fields(scored))
    out.update(_timings(timings))
    return out


# -- checking tables -----------------------------------------------------------------------------


def hand_null_columns(hand: str = DEFAULT_HAND) -> frozenset[str]:
    """Columns a labelled row of a ``hand`` dataset leaves null by design: the metrics that do
    not apply to the hand, the pre-shape and closed-joint columns of fingers or distal joints it
    does not have (none for the Barrett)."""
    from graspsim.assets.hands import get_hand

    spec = get_hand(hand)
    fingers = FINGERS[len(spec.fingers):]
    out = {m for m in METRIC_NAMES if m not in spec.metrics}
    out |= {f"{kind}_{f}" for f in fingers for kind in ("preshape", "closed_proximal")}
    if not {"proximal", "travel"} & set(spec.joint_limits):  # a user hand: no finger joints
        out |= {f"closed_proximal_{f}" for f in FINGERS}
    if "distal" not in spec.joint_limits:
        out |= {f"closed_distal_{f}" for f in FINGERS}
    return frozenset(out)


def check_table(table: pa.Table, hand: str = DEFAULT_HAND) -> list[str]:
    """Problems with a dataset table: wrong columns or types, incomplete "ok" records, per-trial
    lists of the wrong length. [] when everything is complete and within the schema."""
    problems = []
    by_hand = hand_null_columns(hand)
    expected = schema()
    if table.schema.names != expected.names:
        return [f"columns differ from the schema: {table.schema.names}"]
    for f in expected:
        if not table.schema.field(f.name).type.equals(f.type):
            problems.append(f"{f.name}: type {table.schema.field(f.name).type}, not {f.type}")
    for row in table.to_pylist():
        gid = row["grasp_id"]
        if row["status"] not in RECORD_STATUSES:
            problems.append(f"{gid}: unknown status {row['status']!r}")
        for name in IDENTITY_COLUMNS:
            if row[name] is None:
                problems.append(f"{gid}: {name} is null")
        if row["status"] == "untested":
            problems += [f"{gid}: untested, but {name} is set" for name in SHAKE_COLUMNS
                         if row[name] is not None]
            if row["test_role"] is not None:
                problems.append(f"{gid}: untested, but test_role is {row['test_role']!r}")
        if (row["nominal_status"] is None) != (row["nominal_held"] is None) or (
                row["nominal_status"] is not None
                and row["nominal_held"] != float(row["nominal_status"] == "success")):
            problems.append(f"{gid}: nominal_held {row['nominal_held']!r} does not match "
                            f"nominal_status {row['nominal_status']!r} (1 exactly when success)")
        if row["test_role"] not in (None, "explore", "certify") or (
                (row["test_role"] is None) != (row["test_batch"] is None)) or (
                row["test_batch"] is not None and row["test_batch"] < 0):
            problems.append(f"{gid}: test_role {row['test_role']!r} with test_batch "
                            f"{row['test_batch']!r}: expected explore or certify with a batch "
                            ">= 0, or both null")
        if row["status"] not in ("ok", "unlabelled"):
            continue
        for name in COLUMNS:
            if name in NULLABLE_WHEN_OK or name in by_hand or (row["status"] == "unlabelled"
                                            and name in ("success_rate", "label")):
                continue
            value = row[name]
            if value is None or (isinstance(value, list) and any(v is None for v in value)):
                problems.append(f"{gid}: {name} is null or holds nulls")
        n = row["n_trials"]
        for name in TRIAL_COLUMNS:
            if row[name] is not None and len(row[name]) != n:
                problems.append(f"{gid}: {name} has {len(row[name])} values, not {n}")
        if row["n_trials"] != sum(row[f"n_{s}"] for s in TRIAL_STATUSES):
            problems.append(f"{gid}: trial counts do not add up")
    return problems
