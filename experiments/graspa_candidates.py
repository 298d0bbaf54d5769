"""Choose the GRASPA replay's settings by what predicts objects the choice has not seen.

Each candidate is a physical account of the Panda's setup whose every value comes from physics,
a data sheet or the benchmark's own code, never from these trials' outcomes; its
``complexity`` counts the corrections it makes to the recorded poses and the gripper's data
sheet (0: the recorded poses and the Franka Hand's 70 N as they are):

- ``recorded``: the recorded tcp poses, the Franka Hand's data-sheet 70 N continuous force,
  graspsim's per-trial noise (3 mm / 2 deg). Complexity 0.
- ``recorded_stop``: the recorded poses and 70 N with the approach stopped at contact (below):
  the uncalibrated replay of issue 37 (graspsim's shake, no offset, the gripper's own force, a
  hand below the board or with its palm in the object retreated along its approach).
  Complexity 1.
- ``commanded``: the grasp server's own grasp force, 20 N (``grasp(width, velocity=0.5,
  force=20)`` in GRASPA-test's Panda grasp server). Complexity 1.
- ``commanded_stop``: and the approach stopped where the real arm stops: where the hand meets
  the board and where its palm meets the object (:mod:`graspsim.physical.board`: the
  benchmark's planner checked the approach against the table, and Franka's collision reflex
  stops the arm at 20 N at the hand, which a rigid board or object reaches within a millimetre
  of contact). Complexity 2.
- ``commanded_stop_camera``: and the per-trial pose noise widened to the spread of the setup's
  camera-robot error (7.6 mm / 2.3 deg, :func:`graspsim.physical.setup.camera_error`): what was
  not recorded (the error on the day of each recording) sampled per trial instead of a fitted
  mean. Complexity 3.
- ``commanded_stop_pads``: ``commanded_stop`` and a pad over the object moved to where the
  fingers passed beside it, within twice that spread (15.2 mm,
  :mod:`graspsim.physical.clearance`). Complexity 3.
- ``commanded_stop_reflex``, ``commanded_stop_pads_reflex``: and Franka's collision reflex as a
  prior: whether the arm ran with its default 20 N thresholds is not recorded, so with even odds
  per trial a commanded approach that presses the hand more than 2 mm into the board is stopped
  there by the reflex and never lifts (:mod:`graspsim.physical.reflex`). Complexity 3 and 4.
- ``commanded_stop_soft``: ``commanded_stop`` with the object's contacts (the pads' among them)
  at MuJoCo's default soft contact, 20 ms, instead of graspsim's stiff 4 ms: the Franka Hand's
  fingertips are not on record, and compliant pads hold differently (complexity 3).
- ``commanded_stop_compliant``: ``commanded_stop`` with the wrist at the Panda's Cartesian
  impedance, libfranka's defaults (3000 N/m, 300 Nm/rad; critically damped for the hand's 0.76
  kg: :func:`graspsim.physical.replay.compliant_wrist`) instead of graspsim's 20,000 N/m servo:
  the Panda's arm is not a rigid servo, so fingers that close on an object off-centre move the
  hand as well as the object (complexity 3).
- ``commanded_stop_priors``: ``commanded_stop`` with every unknown of the setup sampled per
  trial at once: the camera-robot error's spread as the pose noise (the day's error is not
  recorded), Franka's collision reflex at even odds, and compliant pads at even odds
  (:mod:`graspsim.physical.priors`: the stock fingertips are not on record); the rate is then a
  probability over what is not known (complexity 5).
- ``fitted``: the setup graspsim shipped before (the camera error's mean as an offset,
  20 N, pads moved): its settings were chosen by agreement on these same trials. Complexity 3.

Every candidate is also scored with the label at a simulated rate >= 0.5 (``@0.5``) beside
graspsim's >= 0.8 of its trials: with the unknowns sampled per trial, the rate is the
probability that one execution holds, and one physical execution (what GRASPA records) is
predicted by that probability at one half; the thesis' 8 of 10 is the label of a robust grasp.

**Physical consistency first.** A candidate whose unperturbed hand lies more than 2 mm into the
board or has its palm more than 2 mm into the object (:mod:`graspsim.physical.impossible`) on
more of the grasps the robot lifted than the most consistent candidate is rejected whatever it
scores: those fingers cannot have been there. (The rule first written, more than 1% of the
lifted grasps, rejected every candidate: 6 of GRASPA's recorded poses, 3 of them lifted, put
the palm inside the chips can, the cracker box or the mustard bottle even 6 cm back along the
approach, where no stop along it can clear them; every candidate keeps those.)

**Each under every protocol** (``--protocol``, one run each; :data:`PROTOCOLS`): GRASPA's
stability trajectory (``graspa``, the names as they are), graspsim's grasp-and-shake judged by
graspsim's label (``shake``, ``NAME/shake``: an object that slid 3 cm or turned 45 deg in the
hand failed) and the same shake judged as GRASPA judged its trials (``held``, ``NAME/held``:
lifted and still in the hand at the end, the slip limits opened as the stability trajectory
always has them; GRASPA's camera never measured a slide in the hand). No protocol is fitted to
the outcomes, so it adds nothing to a candidate's complexity; setting and protocol are chosen
jointly, every protocol's rows that ``--rows`` holds among the candidates.

**Then the choice,** by :func:`graspsim.physical.crossval.select`: leave one object out (nine
folds; each fold's choice ranked by the mean balanced accuracy over the other objects, the
simplest within one standard error winning), and leave one layout out beside it.

    .venv/bin/python experiments/graspa_candidates.py runs/graspa.parquet --trials 4 \\
        --protocol held --rows graspa.rows.json shake.rows.json \\
        --out experiments/physical/graspa_candidates.json

One JSON object: the candidates, their consistency counts and rejections, the selections (leave
one object out and one layout out, by balanced accuracy and by the Brier score), every
candidate's in-sample, per-object and leave-one-out figures (``figures``), and each one's
per-grasp rows (``rows``, which ``--rows`` takes back to choose again without replaying).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # graspa_calibration, beside it

#: The corrections, in the order a candidate adds them.
CANDIDATES = {
    "recorded": {"complexity": 0, "pose_offset": [0.0, 0.0, 0.0], "grip_force": None,
                 "pose_noise": 0.003, "angle_noise": 2.0, "pad_move_bound": 0.0,
                 "board_stop": False, "palm_stop": False, "reflex": 0.0,
                 "soft_contact": False, "wrist_impedance": False},
}
CANDIDATES["recorded_stop"] = {**CANDIDATES["recorded"], "complexity": 1, "board_stop": True,
                               "palm_stop": True}
CANDIDATES["commanded"] = {**CANDIDATES["recorded"], "complexity": 1, "grip_force": 20.0}
CANDIDATES["commanded_stop"] = {**CANDIDATES["commanded"], "complexity": 2, "board_stop": True,
                                "palm_stop": True}
CANDIDATES["commanded_stop_camera"] = {**CANDIDATES["commanded_stop"], "complexity": 3,
                                       "pose_noise": 0.0076, "angle_noise": 2.3}
CANDIDATES["commanded_stop_pads"] = {**CANDIDATES["commanded_stop"], "complexity": 3,
                                     "pad_move_bound": 0.0152}
CANDIDATES["commanded_stop_reflex"] = {**CANDIDATES["commanded_stop"], "complexity": 3,
                                       "reflex": 0.5}
CANDIDATES["commanded_stop_pads_reflex"] = {**CANDIDATES["commanded_stop_pads"], "complexity": 4,
                                            "reflex": 0.5}
CANDIDATES["commanded_stop_soft"] = {**CANDIDATES["commanded_stop"], "complexity": 3,
                                     "soft_contact": True}
CANDIDATES["commanded_stop_compliant"] = {**CANDIDATES["commanded_stop"], "complexity": 3,
                                          "wrist_impedance": True}
CANDIDATES["commanded_stop_priors"] = {**CANDIDATES["commanded_stop"], "complexity": 5,
                                       "pose_noise": 0.0076, "angle_noise": 2.3, "reflex": 0.5,
                                       "soft_prior": 0.5}
CANDIDATES["fitted"] = {**CANDIDATES["commanded"], "complexity": 3,
                             "pose_offset": [0.000478, -0.011035, -0.010944],
                             "pad_move_bound": 0.0152}
#: The protocols a candidate is replayed under, and the suffix of its name in the record:
#: GRASPA's stability trajectory (no suffix: the first record's names), graspsim's
#: grasp-and-shake judged by graspsim's label, and the shake judged as GRASPA judged its trials.
PROTOCOLS = {"graspa": "", "shake": "/shake", "held": "/held"}
#: Labels scored: graspsim's (>= 0.8 of the trials) and a single execution's (>= 0.5).
LABELS = {"": None, "@0.5": 0.5}
#: Share of the robot's lifted grasps whose unperturbed hand may be impossible.
IMPOSSIBLE_SHARE = 0.01
KEEP = ("trial_id", "layout", "object", "planner", "physical_success", "grasped")
FROM_REPLAY = ("sim_success_rate", "sim_label", "impossible_nominal", "impossible_trials",
               "board_depth", "palm_depth", "pad_case", "board_case")


def split_name(key: str) -> tuple[str, str]:
    """(candidate, protocol) of a record's name: ``"commanded_stop/held"`` is
    ``("commanded_stop", "held")``, a name without a suffix GRASPA's stability trajectory."""
    base, slash, suffix = key.partition("/")
    protocol = {s: p for p, s in PROTOCOLS.items()}.get(slash + suffix)
    if base not in CANDIDATES or protocol is None:
        raise KeyError(f"{key!r} is no candidate under a known protocol")
    return base, protocol


def _one(row: dict, trials: int, seed: int, candidate: dict, protocol: str = "graspa") -> dict:
    from graspsim.assets.objects import load
    from graspsim.errors import GraspsimError
    from graspsim.physical.replay import replay
    from graspsim.physical.stability import StabilityProtocol
    from graspsim.sim import ShakeConfig

    try:
        out = replay(row, ShakeConfig(), trials, seed, model=load(row["object"]), scored=False,
                     protocol=StabilityProtocol() if protocol == "graspa" else None,
                     setup=setup_of(candidate, protocol == "held"), check_poses=True)
    except GraspsimError:
        return {"trial_id": row["trial_id"]}
    return {"trial_id": row["trial_id"], **{k: out.get(k) for k in FROM_REPLAY}}


def setup_of(candidate: dict, held: bool = False):
    """The candidate as a :class:`graspsim.physical.setup.ReplaySetup` (``held``: judged
    still held, as GRASPA judged its trials)."""
    from graspsim.physical.setup import ReplaySetup

    return ReplaySetup("candidate", candidate["pose_offset"], candidate["grip_force"],
                       candidate["pad_move_bound"], candidate["board_stop"],
                       candidate["pose_noise"], candidate["angle_noise"],
                       candidate["palm_stop"], reflex=candidate["reflex"],
                       soft_contact=candidate["soft_contact"],
                       wrist_impedance=candidate.get("wrist_impedance", False),
                       soft_prior=candidate.get("soft_prior", 0.0),
                       still_held=held)


def replay_all(rows: list[dict], trials: int, seed: int, workers: int,
               names=None, protocol: str = "graspa") -> dict[str, list]:
    """Every row under every candidate: ``{name: flat rows}`` (a row not replayed keeps no
    ``sim_label``)."""
    from graspa_calibration import buildable

    from graspsim.data.jobs import init_worker

    todo = buildable(rows)
    out = {}
    with cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                initializer=init_worker, initargs=(os.getpid(),)) as pool:
        for name in names or CANDIDATES:
            candidate = CANDIDATES[name]
            start = time.perf_counter()
            got = {o["trial_id"]: o for o in pool.map(
                _one, todo, [trials] * len(todo), [seed] * len(todo), [candidate] * len(todo),
                [protocol] * len(todo))}
            out[name] = [{**{k: r.get(k) for k in KEEP}, "layout": str(r["layout"]),
                          **got.get(r["trial_id"], {})} for r in rows]
            print(f"{name}: {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    return out


def relabelled(rows: list[dict], threshold: float | None) -> list[dict]:
    """``rows`` with ``sim_label`` at ``threshold`` of the simulated rate (None: as replayed)."""
    if threshold is None:
        return rows
    return [{**r, "sim_label": None if r.get("sim_success_rate") is None
             else bool(r["sim_success_rate"] >= threshold)} for r in rows]


def consistency(rows: list[dict]) -> dict:
    """How many grasps' unperturbed hands are impossible, of all and of those the robot lifted,
    and their trials that are (of every trial checked)."""
    checked = [r for r in rows if r.get("impossible_nominal") is not None]
    lifted = [r for r in checked if r.get("grasped")]
    return {"grasps": len(checked), "impossible": sum(bool(r["impossible_nominal"])
                                                      for r in checked),
            "lifted": len(lifted), "impossible_lifted": sum(bool(r["impossible_nominal"])
                                                            for r in lifted),
            "impossible_trials": sum(r.get("impossible_trials") or 0 for r in checked)}


def rejection(rows: list[dict], fewest: int | None = None) -> str | None:
    """Why a candidate is rejected, or None: its unperturbed hand impossible on more of the
    grasps the robot lifted than ``fewest`` (the most consistent candidate's count; None: than
    :data:`IMPOSSIBLE_SHARE` of them)."""
    lifted = [r for r in rows if r.get("grasped") and r.get("impossible_nominal") is not None]
    bad = [r for r in lifted if r["impossible_nominal"]]
    allowed = IMPOSSIBLE_SHARE * len(lifted) if fewest is None else fewest
    if lifted and len(bad) > allowed:
        deepest = max(max(r["board_depth"] or 0.0, r["palm_depth"] or 0.0) for r in bad)
        return (f"{len(bad)} of the {len(lifted)} grasps the robot lifted put the unperturbed "
                f"hand more than 2 mm into the board or the palm into the object (deepest "
                f"{1000 * deepest:.1f} mm)")
    return None


def _rounded(row: dict) -> dict:
    """A row for the record: floats to 6 decimals (0.001 mm, a millionth of a rate)."""
    return {k: round(v, 6) if isinstance(v, float) else v for k, v in row.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", type=Path)
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--rows", type=Path, nargs="*", default=(),
                        help="per-grasp rows of earlier runs (ROWS.json: {name: rows}) to reuse; "
                        "only the candidates they lack are replayed")
    parser.add_argument("--rows-out", type=Path, default=None,
                        help="where this run's replayed rows are written first (default: "
                        "OUT with .rows.json)")
    parser.add_argument("--protocol", choices=("graspa", "shake", "held"), default="graspa",
                        help="replay GRASPA's stability trajectory (graspa), graspsim's "
                        "grasp-and-shake (shake), or the shake judged as GRASPA judged its "
                        "trials, still held at the end (held)")
    parser.add_argument("--only", nargs="*", default=None, metavar="NAME",
                        help="replay only these candidates (the rest must come from --rows)")
    args = parser.parse_args(argv)

    from graspsim.physical.crossval import select
    from graspsim.physical.table import read_trials

    start = time.perf_counter()
    flat = {}
    for path in args.rows:
        flat.update(json.loads(path.read_text()))
    suffix = PROTOCOLS[args.protocol]
    todo = [n for n in (args.only or CANDIDATES) if n + suffix not in flat]
    if todo:
        rows_out = args.rows_out or args.out.with_suffix(".rows.json")
        rows_out.parent.mkdir(parents=True, exist_ok=True)
        fresh = {n + suffix: rows for n, rows in replay_all(
            read_trials(args.table).to_pylist(), args.trials, args.seed, args.workers, todo,
            args.protocol).items()}
        rows_out.write_text(json.dumps(fresh, separators=(",", ":")) + "\n")  # first: kept
        flat.update(fresh)
    missing = sorted(n + suffix for n in CANDIDATES if n + suffix not in flat)
    if missing:
        print(f"replayed {todo}; candidates still without rows: {missing}", file=sys.stderr)
        return 0
    # every protocol's candidates the rows hold, chosen among jointly
    flat = {k: flat[k] for p in PROTOCOLS for n in CANDIDATES if (k := n + PROTOCOLS[p]) in flat}
    seconds = time.perf_counter() - start
    candidates = {}
    fewest = min(consistency(rows)["impossible_lifted"] for rows in flat.values())
    for name, rows in flat.items():
        why = rejection(rows, fewest)
        base, protocol = split_name(name)
        for suffix, threshold in LABELS.items():
            candidates[name + suffix] = {"rows": relabelled(rows, threshold), "rejected": why,
                                         "complexity": CANDIDATES[base]["complexity"],
                                         "protocol": protocol}
    from graspsim.errors import GraspsimError

    chosen = {}
    for by in ("object", "layout"):
        for criterion in ("balanced_accuracy", "brier"):
            try:
                chosen[f"{by}_{criterion}"] = select(candidates, by=by, criterion=criterion,
                                                     trials=args.trials)
            except GraspsimError as exc:
                chosen[f"{by}_{criterion}"] = {"error": str(exc)}
    # and within each protocol alone: the choice of setting once the protocol is fixed
    for protocol in dict.fromkeys(c["protocol"] for c in candidates.values()):
        alone = {n: c for n, c in candidates.items() if c["protocol"] == protocol}
        for by in ("object", "layout"):
            chosen[f"{protocol}_{by}_balanced_accuracy"] = select(
                alone, by=by, criterion="balanced_accuracy", trials=args.trials)
    figures = next((sel.pop("candidates") for sel in chosen.values() if "candidates" in sel),
                   None)
    for sel in chosen.values():
        sel.pop("candidates", None)
    record = {"candidates": CANDIDATES, "labels": LABELS, "trials": args.trials,
              "protocols": {n: split_name(n)[1] for n in flat},
              "seed": args.seed, "impossible_share": IMPOSSIBLE_SHARE,
              "consistency": {n: consistency(rows) for n, rows in flat.items()},
              "rejected": {n: c["rejected"] for n, c in candidates.items() if c["rejected"]},
              "selection": chosen, "figures": figures, "replay_seconds": round(seconds, 1),
              "rows": {n: [_rounded(r) for r in rows] for n, rows in flat.items()}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=None, separators=(",", ":")) + "\n")
    print(json.dumps({"consistency": record["consistency"]}))
    for key, sel in chosen.items():
        if "error" in sel:
            print(json.dumps({"selection": key, **sel}))
            continue
        pooled = sel["pooled"]
        print(json.dumps({"selection": key, "chosen": sel["chosen_counts"],
                          **{k: None if pooled.get(k) is None else round(pooled[k], 3)
                             for k in ("accuracy", "balanced_accuracy", "auroc",
                                       "majority_baseline", "brier", "brier_base_rate")}}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
