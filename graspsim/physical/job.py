"""``graspsim physical compare``: replay every trial of a physical-trial table and compare.

Writes into ``DIR``: ``compare.parquet`` (one row per physical trial: its outcomes beside the
replay's success rate, label, lifted share, the closed grasp's energies and metrics, and why a
trial could not be replayed), ``compare.json`` (:func:`graspsim.physical.compare.agreement`
against ``physical_success`` at the top level and against ``grasped`` under ``"grasped"``, the
leave-one-object-out figures under ``"cross_validation"``, the hand poses no arm can have
reached under ``"impossible_poses"``, the seed agreement, the surrogates' AUROCs, the counts of
what could not be replayed) and ``report.md``. Each grasp is replayed twice, with trial seeds
``seed`` and ``seed + 1``: how often the two labels agree is the simulation's own noise floor
for the agreement figures.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import json
import math
import multiprocessing
import os
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from graspsim.errors import GraspsimError
from graspsim.jsonfile import json_ready
from graspsim.physical import compare as cmp
from graspsim.physical.report import report_markdown
from graspsim.schema import METRIC_NAMES, SUCCESS_THRESHOLD
from graspsim.sim.outcome import FAILURE_MODES
from graspsim.surrogates import SCORED

#: Surrogates whose AUROC against the physical outcome the report gives: column, and whether a
#: higher value means a better grasp.
SURROGATES = {s.column: s.higher_is_success for s in SCORED}


#: The recorded poses' cases the comparison counts (graspsim.physical.frames.hand_checks): a
#: pad corner below the board, a pad inside the object, the object between the open fingers.
#: The replay treats them all alike: the hand comes in from its backoff and the table and the
#: object stop the fingers where they stopped the real ones; a pad over the object is answered
#: apart (graspsim.physical.clearance), by the setup's bound.
POSE_CASES = ("pad_in_board", "pad_in_object", "between")


#: compare.parquet's columns of :func:`graspsim.physical.impossible.impossible_poses`.
IMPOSSIBLE_COLUMNS = ("impossible_trials", "impossible_nominal", "pose_checked_trials",
                      "hand_in_board_start", "hand_in_board_close", "palm_in_object_start",
                      "palm_in_object_close", "board_depth", "palm_depth")


#: The replay protocols: GRASPA's stability trajectory (graspsim.physical.stability), which
#: follows the physical one, and graspsim's own shake.
PROTOCOLS = ("graspa", "shake")


def offset_row(row: dict, pose_offset) -> dict:
    """``row`` with its hand moved by ``pose_offset`` (3,) m in the world (the board) frame."""
    from graspsim.physical.setup import ReplaySetup

    return ReplaySetup("offset", pose_offset).offset(row)


def _replay_row(row: dict, config_dict: dict, trials: int, seed: int, protocol: str = "graspa",
                setup=None) -> dict:
    """One row's two replays under ``protocol`` and, for "graspa", one with graspsim's shake
    beside them, all under ``setup`` (worker side)."""
    from graspsim.assets.objects import load
    from graspsim.physical.replay import replay
    from graspsim.physical.stability import StabilityProtocol
    from graspsim.sim import ShakeConfig

    config = ShakeConfig.from_dict(config_dict)
    model = load(row["object"])
    stability = StabilityProtocol() if protocol == "graspa" else None
    kwargs = {"model": model, "setup": setup}
    first = replay(row, config, trials, seed, protocol=stability, **kwargs)
    second = replay(row, config, trials, seed + 1, scored=False, protocol=stability,
                    check_poses=False, **kwargs)
    first["sim_label_seed2"] = second["sim_label"]
    if stability is not None:
        shaken = replay(row, config, trials, seed, scored=False, check_poses=False, **kwargs)
        first["shake_success_rate"] = shaken["sim_success_rate"]
        first["shake_label"] = shaken["sim_label"]
    return first


def _flat(row: dict, result: dict | None, why: str) -> dict:
    keep = ("trial_id", "source", "setup", "layout", "object", "grasped", "stability",
            "physical_success")
    out = {k: row[k] for k in keep}
    out["layout"] = str(out["layout"])
    result = result or {}
    for key in ("sim_success_rate", "sim_label", "sim_grasped_rate", "sim_grasped",
                "sim_label_seed2", "sim_stability", "shake_success_rate", "shake_label",
                "table_shift", "pad_case", "pad_move", "board_case", "board_stop",
                "approach_object_force", "approach_board_force", "settle_move", "settle_turn",
                "settle_at_rest", "reflex_trials", *IMPOSSIBLE_COLUMNS):
        out[key] = result.get(key)
    statuses = result.get("sim_statuses") or []
    modes = result.get("sim_failure_modes") or []
    for mode in FAILURE_MODES:  # how the replay's failed trials failed, per mode
        out[f"sim_{mode}"] = sum(m == mode for m in modes)
    out["sim_valid"] = sum(s in ("success", "failure") for s in statuses)
    out["sim_invalid"] = sum(s == "invalid" for s in statuses)
    out["sim_unstable"] = sum(s == "unstable" for s in statuses)
    if why or out["sim_label"] is not None:
        out["not_replayed"] = why or None
    elif out["sim_invalid"]:  # a reason per invalid trial: the start pose in collision, ...
        out["not_replayed"] = "invalid trials: " + "; ".join(result.get("sim_reasons", []))
    else:  # the contact solver diverged in every trial (graspsim.sim.outcome: unstable)
        out["not_replayed"] = "unstable trials: " + "; ".join(result.get("sim_reasons", []))
    score = result.get("score") or {}
    energies = score.get("energies") or {}
    for name in SURROGATES:
        if name.startswith("energy_"):
            out[name] = energies.get(name[len("energy_"):])
    out["epsilon"] = score.get("gws_epsilon")
    out["wrench_volume"] = score.get("volume")
    for name in METRIC_NAMES:  # the thesis' eleven metrics (None where the hand has none)
        out.setdefault(name, (score.get("metrics") or {}).get(name))
    return out


def run_compare(table_path: str | Path, out: str | Path, *, trials: int = 10,
                workers: int | None = None, seed: int = 0, config=None,
                progress=None, protocol: str | None = None, setup="auto",
                overrides: dict | None = None, cv: str = "auto", draw_gallery=None) -> dict:
    """Replay every row of the physical-trial table at ``table_path`` into ``out``; returns the
    summary (what ``compare.json`` holds). ``protocol``: one of :data:`PROTOCOLS` (None: the
    setup's); ``setup``: a
    :class:`graspsim.physical.setup.ReplaySetup`, or the name of one ("auto": GRASPA's Panda
    for a table of GRASPA trials, none otherwise), with ``overrides`` (its fields by name:
    ``pose_offset``, ``grip_force``, ``pad_move_bound``, ``board_stop``, ``pose_noise``,
    ``angle_noise``; None keeps the setup's) in place: the one setup every replay and the gallery
    use; ``cv``: the out-of-sample figures of :func:`cross_validation`; ``draw_gallery``: what
    draws the worst disagreements (None: no gallery), normally
    :func:`graspsim.report.physical_gallery.disagreement_gallery`, which ``graspsim physical
    compare`` passes (the drawing sits above this package, which never imports it)."""
    from graspsim.physical.replay import ReplayError, build_object, hull_note
    from graspsim.physical.setup import setup_for
    from graspsim.physical.table import read_trials
    from graspsim.sim import ShakeConfig

    if cv not in CV_CHOICES:
        raise GraspsimError(f"unknown cross-validation {cv!r}: choose one of "
                            f"{', '.join(CV_CHOICES)}")
    if protocol is not None and protocol not in PROTOCOLS:
        raise GraspsimError(f"unknown replay protocol {protocol!r}: choose one of "
                            f"{', '.join(PROTOCOLS)}")
    rows = read_trials(table_path).to_pylist()
    chosen = setup_for(rows, setup, **(overrides or {}))
    protocol = protocol or chosen.protocol
    config = chosen.shake_config(config or ShakeConfig())
    if not rows:
        raise GraspsimError(f"{table_path} holds no physical trials")
    out = Path(out)
    unbuilt: dict[str, str] = {}
    for name in sorted({r["object"] for r in rows}):
        first = next(r for r in rows if r["object"] == name)
        try:
            build_object(name, first["mesh"], first["mass"])
        except ReplayError as exc:
            unbuilt[name] = str(exc)
    hulls = {name: note for name in sorted({r["object"] for r in rows} - set(unbuilt))
             for note in [hull_note(name)] if note}
    results: dict[str, dict] = {}
    failed: dict[str, str] = {}
    todo = [r for r in rows if r["object"] not in unbuilt]
    workers = workers or os.cpu_count() or 1
    from graspsim.data.jobs import init_worker

    with cf.ProcessPoolExecutor(max_workers=workers,
                                mp_context=multiprocessing.get_context("spawn"),
                                initializer=init_worker, initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(_replay_row, r, config.to_dict(), trials, seed, protocol,
                               chosen): r["trial_id"]
                   for r in todo}
        for k, future in enumerate(cf.as_completed(futures), 1):
            trial_id = futures[future]
            try:
                results[trial_id] = future.result()
            except GraspsimError as exc:
                failed[trial_id] = f"cannot be replayed: {exc}"
            if progress:
                progress(k, len(futures))
    from graspsim.physical.frames import pose_cases

    cases = pose_cases(rows)
    flat = [{**_flat(r, results.get(r["trial_id"]),
                     unbuilt.get(r["object"], "") and "object does not build"
                     or failed.get(r["trial_id"], "")),
             **{k: cases[r["trial_id"]][k] for k in POSE_CASES}} for r in rows]
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".compare.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    # the replays first: should anything after them fail, they are kept in DIR/.compare.tmp
    pq.write_table(pa.Table.from_pylist(flat), tmp / "compare.parquet")
    summary = summarize(flat, trials, seed, unbuilt, cv)
    summary["settings"].update({**chosen.to_dict(), "protocol": protocol, "setup": chosen.name,
                                "pose_noise": config.pose_noise,
                                "angle_noise": config.angle_noise})
    summary["settings"].pop("name")
    summary["objects_from_hull"] = hulls
    gallery = {"figure": None, "trials": [], "failed": []} if draw_gallery is None else \
        draw_gallery(flat, rows, tmp / "gallery", config, protocol=protocol, setup=chosen)
    if gallery["figure"]:
        gallery["figure"] = [Path(p).name for p in gallery["figure"]]
    summary["gallery"] = gallery
    (tmp / "compare.json").write_text(json.dumps(json_ready(summary), indent=1) + "\n")
    (tmp / "report.md").write_text(report_markdown(summary))
    for path in sorted(tmp.iterdir()):
        os.replace(path, out / path.name)
    tmp.rmdir()
    return summary


#: How hard the replay's hand pushed before its pads closed: on nothing past the reflex force,
#: on the board, on the object (the larger of the two when both).
APPROACH_CASES = ("below_reflex", "on_board", "on_object")


def approach_case(row: dict) -> str | None:
    """A replayed row's :data:`APPROACH_CASES` entry (None when it was not measured)."""
    from graspsim.physical.board import REFLEX_FORCE

    on_object, on_board = row.get("approach_object_force"), row.get("approach_board_force")
    if on_object is None or on_board is None:
        return None
    if max(on_object, on_board) <= REFLEX_FORCE:
        return "below_reflex"
    return "on_object" if on_object >= on_board else "on_board"


def _case_figures(group: list[dict]) -> dict:
    """A case's grasps and its agreement figures against ``physical_success``."""
    return {"n_grasps": len(group), **{
        k: v for k, v in cmp.agreement(group, "physical_success").items()
        if k in ("n_replayed", "accuracy", "physical_rate", "simulated_rate")}}


#: ``--cv``: which groups the out-of-sample figures leave out. auto: each object where the
#: table has two or more, and each layout beside it where it has two or more.
CV_CHOICES = ("auto", "objects", "layouts", "none")


def cross_validation(flat: list[dict], cv: str = "auto", trials: int = 10) -> dict:
    """The replayed setting's leave-one-object-out and leave-one-layout-out figures against
    ``physical_success`` (:func:`graspsim.physical.crossval.fold_figures`), as ``cv`` asks
    (:data:`CV_CHOICES`): ``{"requested": cv, "objects": ..., "layouts": ...}`` with the
    groups left out; a group asked for by name with fewer than two members has its
    ``skipped`` reason."""
    from graspsim.physical.crossval import fold_figures

    out: dict = {"requested": cv}
    for key, by in (("objects", "object"), ("layouts", "layout")):
        enough = len({str(r[by]) for r in flat}) >= 2
        if cv == key or (cv == "auto" and enough):
            out[key] = fold_figures(flat, by, "physical_success", trials)
    return out


def summarize(flat: list[dict], trials: int, seed: int, unbuilt: dict[str, str],
              cv: str = "auto") -> dict:
    """compare.json's content from the flat rows (``cv``: :func:`cross_validation`)."""
    summary = cmp.agreement(flat, "physical_success", trials)
    summary["grasped"] = cmp.agreement(
        [{**r, "sim_label": r["sim_grasped"], "sim_success_rate": r["sim_grasped_rate"]}
         for r in flat], "grasped", trials)
    summary["seed_agreement"] = cmp.seed_agreement(
        flat, [{"trial_id": r["trial_id"], "sim_label": r["sim_label_seed2"]} for r in flat])
    done = [r for r in flat if r["sim_label"] is not None]
    if any(r.get("shake_label") is not None for r in flat):  # graspsim's shake, beside
        summary["shake"] = cmp.agreement(
            [{**r, "sim_label": r["shake_label"], "sim_success_rate": r["shake_success_rate"]}
             for r in flat], "physical_success", trials)
    summary["stability"] = cmp.stability_agreement(flat)
    summary["cross_validation"] = cross_validation(flat, cv, trials)
    from graspsim.physical.impossible import impossible_summary

    summary["impossible_poses"] = impossible_summary(flat)
    summary["per_layout"] = [{"layout": layout, **{
        k: v for k, v in cmp.agreement([r for r in flat if r["layout"] == layout],
                                       "physical_success", trials).items()
        if k not in ("per_object", "per_planner", "reliability")}}
        for layout in sorted({r["layout"] for r in flat})]
    summary["surrogate_auroc"] = {
        name: cmp.auroc([(1 if up else -1) * r[name] for r in done if r[name] is not None],
                        [r["physical_success"] for r in done if r[name] is not None])
        for name, up in SURROGATES.items()}
    summary["not_replayed"] = dict(collections.Counter(
        r["not_replayed"].split(":")[0] for r in flat if r["not_replayed"]))
    summary["objects_not_built"] = unbuilt
    summary["settings"] = {"trials": trials, "seeds": [seed, seed + 1]}
    summary["pose_cases"] = [{"case": case, "value": value, **_case_figures(group)}
                             for case in POSE_CASES for value in (True, False)
                             for group in [[r for r in flat if bool(r[case]) == value]] if group]
    summary["pad_cases"] = [  # graspsim.physical.clearance: a pad over the object
        {"case": case, **_case_figures([r for r in flat if r.get("pad_case") == case])}
        for case in sorted({r["pad_case"] for r in flat if r.get("pad_case")})]
    summary["approach_cases"] = [  # graspsim.physical.board: the hand pushing before it closes
        {"case": case, **_case_figures(group)} for case in APPROACH_CASES
        for group in [[r for r in flat if approach_case(r) == case]] if group]
    try:
        summary["trust"] = trust_section(flat)
    except GraspsimError as exc:  # the comparison stands without it; say why it is missing
        summary["trust"] = {"skipped": str(exc)}
    return summary


#: The trust section's settings: the thesis' question one level up (the simulated success rate
#: as the surrogate of the physical outcome), on the replayed grasps.
TRUST_TARGETS = (0.8, 0.9)
TRUST_SPLITS = 100
TRUST_BIN_SIZE = 10
TRUST_MIN_ROWS = 60
#: A feature enters the trust section when at least this share of the replayed grasps has it.
TRUST_FEATURE_SHARE = 0.8


def trust_section(flat: list[dict], n_splits: int = TRUST_SPLITS) -> dict:
    """Where a simulated label can stand in for a physical test (:func:`graspsim.learn.trust.
    trust_records` with ``sim_success_rate`` >= 0.8 as the surrogate label, ``physical_success``
    as the truth, the features every replayed grasp has: energies, epsilon, wrench volume and
    the metrics that apply to the hand); ``{"records": [...]}`` or ``{"skipped": why}``.
    The same as ``graspsim trust DIR/compare.parquet --truth physical_success --surrogate
    sim_success_rate --threshold 0.8 --higher-is-success --drop-nonfinite --features ...``."""

    from graspsim.learn.dataset import grasps_from_columns
    from graspsim.learn.trust import trust_records

    replayed = [r for r in flat if r["sim_label"] is not None]

    def finite(r: dict, c: str) -> bool:
        return r.get(c) is not None and math.isfinite(r[c])

    # the features most replayed grasps have (a grasp the hand does not close on has no
    # energies), then the grasps that have them all (the rest are counted, not used)
    candidates = [*(n for n in SURROGATES if n.startswith("energy_")), *METRIC_NAMES]
    features = [c for c in dict.fromkeys(candidates)
                if sum(finite(r, c) for r in replayed) >= TRUST_FEATURE_SHARE * len(replayed)]
    done = [r for r in replayed if all(finite(r, c) for c in features)]
    truths = {bool(r["physical_success"]) for r in done}
    if not features or len(done) < TRUST_MIN_ROWS or len(truths) < 2:
        return {"skipped": f"{len(done)} replayed grasps with {len(features)} features and "
                f"{len(truths)} physical outcome(s): the splits need at least {TRUST_MIN_ROWS}, "
                "a feature and both outcomes"}
    table = pa.Table.from_pylist([{**{c: r[c] for c in features},
                                   "sim_success_rate": r["sim_success_rate"],
                                   "physical_success": float(r["physical_success"])}
                                  for r in done])
    grasps = grasps_from_columns(table, features=features, surrogate="sim_success_rate",
                                 truth="physical_success", source="compare.parquet")
    records = trust_records(grasps, surrogate="sim_success_rate", threshold=SUCCESS_THRESHOLD,
                            higher_is_success=True, targets=TRUST_TARGETS,
                            n_splits=n_splits, bin_size=TRUST_BIN_SIZE)
    return {"features": features, "n_rows": len(done), "n_without_features":
            len(replayed) - len(done), "n_splits": n_splits, "bin_size": TRUST_BIN_SIZE,
            "records": records}
