"""``graspsim physical import graspa|csv`` and ``graspsim physical compare``: physical grasp trials
into graspsim's physical-trial table, and replayed against the simulation.

``graspsim physical import graspa --benchmark DIR --results DIR --out FILE.parquet`` reads the
GRASPA benchmark's layouts and meshes (--benchmark: the GRASPA-benchmark folder holding data/)
and every planner's Panda grasps (--results: GRASPA-test's experiment data, e.g.
results/experiment_data/panda; only its <robot>-<planner>/grasps_data trees). ``graspsim
physical import csv FILE.csv --out FILE.parquet`` reads a plain CSV, one row per trial (its
columns: graspsim.physical.graspa). Both write the table (graspsim.physical.table; the file is
replaced whole, never half-written), then print a summary: rows, counts per object and per
setup (planner), the physical_success share, and the frame-convention check (how often the
object lies between the open fingers under each reading of the hand pose; skip it with
--no-frame-check). Exit status 0, 1 when the frame check finds the poses follow another
convention than the one the table claims (the table is written all the same), 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from graspsim.cli.common import add_command, add_json


def register(subparsers) -> None:
    """Add ``graspsim physical`` and its ``import graspa`` and ``import csv`` actions."""
    parser = subparsers.add_parser(
        "physical", help="physical grasp trials: import GRASPA's results or a CSV as a table")
    sub = parser.add_subparsers(dest="physical_command", metavar="ACTION", required=True)
    importer = sub.add_parser("import", help="read physical trials into a Parquet table")
    kinds = importer.add_subparsers(dest="import_kind", metavar="SOURCE", required=True)
    graspa = add_command(kinds, "graspa", cmd_import_graspa, __doc__,
                         help="GRASPA 1.0's Panda grasps on YCB objects")
    graspa.add_argument("--benchmark", type=Path, required=True, metavar="DIR",
                        help="the GRASPA-benchmark folder (holding data/scenes, data/objects)")
    graspa.add_argument("--results", type=Path, required=True, metavar="DIR",
                        help="GRASPA-test's experiment data (<robot>-<planner>/grasps_data/...)")
    graspa.add_argument("--masses", type=Path, default=None, metavar="FILE.csv",
                        help="masses (object,mass_kg) of objects outside the YCB set")
    _common(graspa)
    table = add_command(kinds, "csv", cmd_import_csv, __doc__,
                        help="a plain CSV, one row per physical trial")
    table.add_argument("csv", type=Path, metavar="FILE.csv", help="the trials' CSV")
    _common(table)
    compare = add_command(sub, "compare", cmd_compare, COMPARE_DOC,
                          help="replay a physical-trial table in MuJoCo and compare the labels")
    compare.add_argument("table", type=Path, metavar="TABLE", help="a physical-trial table")
    compare.add_argument("--out", type=Path, required=True, metavar="DIR",
                         help="folder for compare.parquet, compare.json and report.md")
    compare.add_argument("--trials", type=int, default=10, help="perturbed trials per replay")
    compare.add_argument("--workers", type=int, default=None, help="worker processes")
    compare.add_argument("--seed", type=int, default=0, help="trial seed (and seed + 1)")
    compare.add_argument("--protocol", choices=("graspa", "shake"), default=None,
                         help="graspa: GRASPA's stability trajectory (graspsim's shake beside "
                         "it); shake: graspsim's shake only (default: the setup's: shake for "
                         "graspa-panda, graspa otherwise)")
    compare.add_argument("--setup", choices=("auto", "graspa-panda", "graspa-panda-fitted", "none"),
                         default="auto",
                         help="replay settings of a physical setup (graspsim.physical.setup): "
                         "auto = graspa-panda for GRASPA trials (20 N, the approach stopped at "
                         "contact, graspsim's shake judged still held, labelled at a rate of 0.5), "
                         "none otherwise; "
                         "graspa-panda-fitted "
                         "is the earlier one, fitted by agreement (rejected: its offset puts "
                         "fingers into the board)")
    compare.add_argument("--pose-offset", type=float, nargs=3, default=None,
                         metavar=("X", "Y", "Z"),
                         help="metres added to every recorded hand position (world frame), "
                         "instead of the setup's")
    compare.add_argument("--grip-force", type=float, default=None, metavar="N",
                         help="each pad's squeeze, newtons, instead of the setup's (none: the "
                         "gripper's 70 N)")
    compare.add_argument("--pad-move-bound", type=float, default=None, metavar="M",
                         help="a pad over the object moves the hand along its closing axis "
                         "where a move of at most M metres clears both pads "
                         "(graspsim.physical.clearance), instead of the setup's (graspa-panda "
                         "0.0152, none 0: every pose as recorded)")
    compare.add_argument("--board-stop", action=argparse.BooleanOptionalAction, default=None,
                         help="each trial's hand stops where it meets the board "
                         "(graspsim.physical.board), instead of the setup's (on for graspa-panda)")
    compare.add_argument("--palm-stop", action=argparse.BooleanOptionalAction, default=None,
                         help="each trial's hand stops where its palm meets the object "
                         "(graspsim.physical.board), instead of the setup's")
    compare.add_argument("--reflex", type=float, default=None, metavar="P",
                         help="probability that the arm's collision reflex ran at Franka's "
                         "default 20 N, stopping a trial whose approach presses into the board "
                         "(graspsim.physical.reflex), instead of the setup's")
    compare.add_argument("--soft-contact", action=argparse.BooleanOptionalAction, default=None,
                         help="the object's contacts at MuJoCo's default soft contact (20 ms), a "
                         "stand-in for compliant fingertips, instead of the setup's")
    compare.add_argument("--soft-prior", type=float, default=None, metavar="P",
                         help="probability that a trial's pads are compliant (MuJoCo's default "
                         "soft contact; graspsim.physical.priors), instead of the setup's")
    compare.add_argument("--wrist-impedance", action=argparse.BooleanOptionalAction,
                         default=None,
                         help="the wrist at the Panda's Cartesian impedance (3000 N/m, 300 "
                         "Nm/rad: libfranka's defaults) instead of a stiff servo, instead of "
                         "the setup's")
    compare.add_argument("--still-held", action=argparse.BooleanOptionalAction, default=None,
                         help="judge a trial as GRASPA judged its own: a success when the object "
                         "is lifted and still in the hand at the end, however far it slid in it "
                         "(the slip limits opened), instead of the setup's")
    compare.add_argument("--label-threshold", type=float, default=None, metavar="RATE",
                         help="simulated success rate labelled a success, instead of the "
                         "setup's (graspsim's 0.8 where the setup sets none)")
    compare.add_argument("--pose-noise", type=float, default=None, metavar="M",
                         help="per-trial hand position noise, m per axis (default: the setup's, "
                         "else [shake]'s)")
    compare.add_argument("--angle-noise", type=float, default=None, metavar="DEG",
                         help="per-trial hand rotation noise, deg (default: the setup's, else "
                         "[shake]'s)")
    compare.add_argument("--cv", choices=("auto", "objects", "layouts", "none"),
                         default="auto",
                         help="out-of-sample figures of the replayed setting "
                         "(graspsim.physical.crossval): leave each object out, or each layout; "
                         "auto = objects where the table has two or more, layouts beside them "
                         "where it has two or more")
    add_json(compare, "print compare.json's figures as one JSON object")


COMPARE_DOC = """``graspsim physical compare TABLE --out DIR``: replay physical trials in MuJoCo.

Each trial's object is built from its mesh (the user-mesh path, CoACD, cached), placed alone on
the table at its recorded pose, the gripper put at the recorded hand pose, and its perturbed
trials run twice (seeds S and S+1: the simulation's own noise) under --protocol: graspa (the
default) closes, retreats, lifts and turns the object through GRASPA's four stability waypoints
(graspsim.physical.stability), with graspsim's own shake run once beside it; shake runs
graspsim's grasp-and-shake only. DIR gets
compare.parquet (every trial's physical outcomes beside its simulated success rate, label,
energies and metrics), compare.json and report.md (agreement against physical_success and, under
"grasped", against grasped; per object, per setup, the proper scores and reliability, surrogate
AUROCs, what could not be replayed and why; --cv: leave-one-object-out figures beside the
in-sample ones). Exit status 0, 2 on bad input.
"""


def cmd_compare(args: argparse.Namespace) -> int:
    """Replay the table and print the headline agreement (or the JSON)."""
    import json
    import sys

    from graspsim.errors import GraspsimError
    from graspsim.physical.job import run_compare
    from graspsim.report.physical_gallery import disagreement_gallery

    if args.trials < 1:
        raise GraspsimError(f"--trials must be at least 1, got {args.trials}")

    def progress(done: int, total: int) -> None:
        if not args.json:
            print(f"compare: {done}/{total} grasps replayed", file=sys.stderr, flush=True)

    overrides = {"pose_offset": args.pose_offset, "grip_force": args.grip_force,
                 "pad_move_bound": args.pad_move_bound, "board_stop": args.board_stop,
                 "palm_stop": args.palm_stop, "label_threshold": args.label_threshold,
                 "reflex": args.reflex, "soft_contact": args.soft_contact,
                 "wrist_impedance": args.wrist_impedance, "soft_prior": args.soft_prior,
                 "still_held": args.still_held,
                 "pose_noise": args.pose_noise, "angle_noise": args.angle_noise}
    summary = run_compare(args.table, args.out, trials=args.trials, workers=args.workers,
                          seed=args.seed, progress=progress, protocol=args.protocol,
                          setup=args.setup, overrides=overrides, cv=args.cv,
                          draw_gallery=disagreement_gallery)
    if args.json:
        from graspsim.jsonfile import json_ready

        print(json.dumps(json_ready(summary)))
        return 0
    print(f"{args.out}: {summary['n_replayed']} of {summary['n_grasps']} grasps replayed; "
          f"against physical_success accuracy {summary['accuracy']}, balanced "
          f"{summary['balanced_accuracy']}, AUROC {summary['auroc']} (majority baseline "
          f"{summary['majority_baseline']}); seed agreement "
          f"{summary['seed_agreement']['agreement']} (report: {args.out / 'report.md'})")
    for key, figures in summary["cross_validation"].items():
        if isinstance(figures, dict) and "pooled" in figures:
            pooled = figures["pooled"]
            print(f"  leaving each of {figures['n_folds']} {key} out: majority baseline "
                  f"{pooled['majority_baseline']}, Brier {pooled['brier']} against the "
                  f"training base rate's {pooled['brier_base_rate']}")
    return 0


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, metavar="FILE.parquet",
                        help="the physical-trial table to write")
    parser.add_argument("--no-frame-check", action="store_true",
                        help="skip the frame-convention check (it loads every mesh)")
    add_json(parser, "print {out, import, frames} as JSON")


def cmd_import_graspa(args: argparse.Namespace) -> int:
    """Read GRASPA's results, write the table, print the summary."""
    from graspsim.physical import read_graspa

    rows, report = read_graspa(args.benchmark, args.results, masses=args.masses)
    return _finish(args, rows, report)


def cmd_import_csv(args: argparse.Namespace) -> int:
    """Read the trial CSV, write the table, print the summary."""
    from graspsim.physical import read_csv_trials

    rows, report = read_csv_trials(args.csv)
    return _finish(args, rows, report)


def _finish(args: argparse.Namespace, rows: list[dict], report: dict) -> int:
    from graspsim.jsonfile import json_ready
    from graspsim.physical import convention_report, write_trials

    write_trials(rows, args.out)
    frames = None if args.no_frame_check else convention_report(rows)
    differs = frames is not None and frames["chosen"] is not None and not frames["agrees"]
    if args.json:
        import json

        print(json.dumps(json_ready({"out": str(args.out), "import": report, "frames": frames})))
        return 1 if differs else 0
    print(f"{args.out}: {report['rows']} physical trials")
    for title, key in (("per object", "per_object"), ("per setup", "per_setup"),
                       ("per layout", "per_layout")):
        print(f"  {title}: " + ", ".join(f"{k} {v}" for k, v in report[key].items()))
    share = report["physical_success_share"]
    print(f"  physical_success: {report['physical_successes']} of {report['rows']}"
          + (f" ({share:.1%})" if share is not None else ""))
    for key, what in (("empty_files", "grasp files without grasps"),
                      ("duplicates_skipped", "duplicate grasps skipped")):
        if report.get(key):
            print(f"  {what}: {len(report[key])}")
    if "rotation_corrections" in report:
        c = report["rotation_corrections"]
        print(f"  rotation corrections (largest entry): layouts {c['layout_max']:.2g}, grasps "
              f"{c['grasp_max']:.2g}")
    if frames is not None:
        _print_frames(frames)
    return 1 if differs else 0


def _print_frames(frames: dict) -> None:
    board = frames["board"]
    if board is not None:
        print(f"  board: z up with the surface at z = 0: {board['z_up']} (objects' lowest points "
              f"{board['min_z_range'][0] * 1000:.1f} to {board['min_z_range'][1] * 1000:.1f} mm)")
    print(f"  frame conventions ({frames['checked']} Panda trials, {frames['grasped']} grasped): "
          "the object between the open fingers (grasped / all trials), clear = between with "
          "no pad inside the object (grasped); over all trials: a pad below the board, a pad "
          "inside the object, the hand below the board")

    def pct(v):
        return "-" if v is None else f"{v:.1%}"

    for name, c in frames["conventions"].items():
        mark = "*" if name == frames["chosen"] else " "
        print(f"  {mark} {name:<14} {pct(c['between_grasped']):>6} / {pct(c['between_all']):>6}"
              f"  clear {pct(c['clear_grasped']):>6}  pad-board {pct(c['pad_in_board']):>6}"
              f"  pad-object {pct(c['pad_in_object']):>6}"
              f"  hand-board {pct(c['hand_in_board']):>6}")
    verdict = "agrees with" if frames["agrees"] else "DIFFERS from"
    print(f"  chosen: {frames['chosen']} ({frames['rule']}); {verdict} the table's hand_frame "
          f"{', '.join(frames['claimed'])}")
