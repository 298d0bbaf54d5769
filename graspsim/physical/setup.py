"""A physical setup's replay settings: where its executed hand poses were, how hard its gripper
squeezed, where its approach stopped, and what is not recorded about it, as one object
(:class:`ReplaySetup`) that travels whole from the command line to every replay and the gallery.

GRASPA-test's Panda (``GRASPA_PANDA``) is the one setup graspsim knows. Its settings come from
physics, the data sheet and the benchmark's own code, and were then chosen among physical
candidates by what predicts objects the choice has not seen (``experiments/graspa_candidates.py``:
leave one object out over GRASPA's shared layouts 0 and 1, the simplest within one standard
error; the record is ``experiments/physical/graspa_candidates.json``):

- ``grip_force``: 20 N per pad, the grasp force of the benchmark's Panda grasp server
  (``grasp(width, velocity=0.5, force=20)``), against the Franka Hand's data-sheet 70 N
  continuous force (the recorded poses with 70 N agree least of all candidates).
- ``board_stop`` and ``palm_stop``: the approach ends where the hand first meets the board or its
  palm meets the object, as a real Panda's does (the benchmark's planner checked the approach
  against the table, and Franka's collision reflex stops the arm at 20 N, which a rigid contact
  reaches within a millimetre or two), instead of the replay's stiff wrist driving the fingers
  up to 29 mm into the board and the palm into the object. This is the physical-consistency
  rule: without it the unperturbed hand is in the board or the object on 55 of the 248 grasps
  the robot lifted (with the earlier fitted camera offset, 90), with it on 3 (recorded poses
  whose palm is inside the object even where the approach starts, which no stop along it can
  clear).
- ``still_held``: a replayed trial is judged as GRASPA judged its trials, a success when the
  object is lifted and still in the hand at the end (``physical_success``: lifted and held at
  every stability waypoint; GRASPA never measured a slide in the hand), rather than by
  graspsim's own label, which also fails an object that slid 3 cm or turned 45 deg in the hand.
  A comparison must score the same event on both sides. Chosen with it, leaving one object out,
  the setting below wins all nine folds (the record's ``held_object_balanced_accuracy``).
- ``label_threshold``: 0.5. The replay's rate is the probability, over the per-trial
  perturbation, that one execution holds; GRASPA records one execution per grasp, which that
  probability predicts at one half. The thesis' 8 of 10 stays the label of a robust grasp in
  datasets, and the trust section's surrogate.
- No ``pose_offset``: the camera-robot error's mean (+0.5, -11.0, -10.9) mm, which the earlier
  setup added to every recorded hand, puts the unperturbed hand more than 2 mm into the board or
  its palm into the object on 131 grasps, 90 of them lifted by the robot: those fingers cannot
  have been there, so the setting is rejected whatever it scores. Its spread (7.6 mm / 2.3 deg) as
  per-trial noise instead, the pad rule (:mod:`graspsim.physical.clearance`, ``pad_move_bound``)
  the collision reflex as a prior (:mod:`graspsim.physical.reflex`, ``reflex``), compliant
  pads (``soft_contact``), the wrist at the Panda's Cartesian impedance (``wrist_impedance``)
  and every unknown sampled per trial at once (the camera spread, the reflex and compliant pads
  at even odds: ``soft_prior``, :mod:`graspsim.physical.priors`) were candidates too, each under
  GRASPA's stability trajectory, graspsim's shake and the shake judged still held; none
  predicted the left-out objects better by more than a standard error, so the simpler setting
  is shipped (judged still held, leaving one object out: accuracy 0.776, balanced 0.746, AUROC
  0.791, Brier 0.197 against the base rate's 0.229, 4 trials).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError

#: The slip limits of a "still held" judgement: none (a slide of 1 m or a turn of 180 deg in the
#: hand is no failure), as :func:`graspsim.physical.stability.stability_config` opens them.
HELD_LIMITS = {"max_slip": 1.0, "max_rotation": 180.0}


@dataclasses.dataclass(frozen=True)
class ReplaySetup:
    """A setup's replay settings, the one object that travels from the command line to every
    replay and to the gallery: ``pose_offset`` (3,) m added to every recorded hand position
    (world frame), ``grip_force`` N per pad (None: the gripper model's own 70 N),
    ``pad_move_bound`` m, the farthest the nearest move of the hand along its closing axis
    that puts the object between its open pads may be, where a pad is over the object (the move
    made may reach further: :mod:`graspsim.physical.clearance`; 0: every pose replayed as
    recorded), ``board_stop``: each trial's hand stops where it meets the board
    (:mod:`graspsim.physical.board`), ``pose_noise`` (m per axis) and ``angle_noise`` (deg):
    the per-trial perturbation of the hand, None for the shake config's own; ``palm_stop``:
    each trial's hand stops where its palm meets the object (the palm of
    :class:`graspsim.physical.board.BoardStop`); ``label_threshold``: the simulated rate at
    which a replay is labelled a success (None: the shake config's, the thesis' 0.8; 0.5 where
    the rate predicts one physical execution); ``reflex``: the probability that the arm's
    collision reflex was armed at Franka's default thresholds, so that a trial whose approach
    presses into the board never lifts (:mod:`graspsim.physical.reflex`; 0: never);
    ``soft_contact``: the object's contacts with MuJoCo's default soft contact, a stand-in for
    compliant fingertips (:func:`graspsim.physical.replay.replay_scene`); ``wrist_impedance``:
    the wrist at the Panda's Cartesian impedance (3000 N/m, 300 Nm/rad, libfranka's defaults:
    :func:`graspsim.physical.replay.compliant_wrist`) instead of a 20,000 N/m servo;
    ``soft_prior``: the probability that a trial's pads are compliant (that trial with
    ``soft_contact``; :mod:`graspsim.physical.priors`; 0: never, and ``soft_contact`` makes every
    trial's); ``still_held``: a trial is judged as the benchmark judged its own, a success when
    the object is lifted and still in the hand at the end however far it slid or turned in it
    (the shake config's slip limits opened, as GRASPA's stability trajectory always has them;
    False: graspsim's own label, which also fails an object that slid past ``max_slip``);
    ``protocol``: what ``graspsim physical compare`` replays by default, "graspa" (GRASPA's
    stability trajectory) or "shake" (graspsim's own grasp-and-shake)."""

    name: str
    pose_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grip_force: float | None = None
    pad_move_bound: float = 0.0
    board_stop: bool = False
    pose_noise: float | None = None
    angle_noise: float | None = None
    palm_stop: bool = False
    label_threshold: float | None = None
    reflex: float = 0.0
    soft_contact: bool = False
    protocol: str = "graspa"
    wrist_impedance: bool = False
    soft_prior: float = 0.0
    still_held: bool = False

    def __post_init__(self):
        offset = tuple(float(v) for v in self.pose_offset)
        if len(offset) != 3 or not all(np.isfinite(offset)):
            raise GraspsimError(f"pose_offset must be three finite numbers (m), got "
                                f"{self.pose_offset!r}")
        object.__setattr__(self, "pose_offset", offset)
        if self.grip_force is not None and not (np.isfinite(self.grip_force)
                                                and self.grip_force > 0):
            raise GraspsimError(f"grip_force must be a positive number of newtons, got "
                                f"{self.grip_force!r}")
        if not (np.isfinite(self.pad_move_bound) and self.pad_move_bound >= 0.0):
            raise GraspsimError(f"pad_move_bound must be a finite distance >= 0 m, got "
                                f"{self.pad_move_bound!r}")
        object.__setattr__(self, "pad_move_bound", float(self.pad_move_bound))
        object.__setattr__(self, "board_stop", bool(self.board_stop))
        object.__setattr__(self, "palm_stop", bool(self.palm_stop))
        object.__setattr__(self, "soft_contact", bool(self.soft_contact))
        object.__setattr__(self, "wrist_impedance", bool(self.wrist_impedance))
        object.__setattr__(self, "still_held", bool(self.still_held))
        if self.protocol not in ("graspa", "shake"):
            raise GraspsimError(f"protocol {self.protocol!r}: choose graspa or shake")
        for key in ("reflex", "soft_prior"):
            value = getattr(self, key)
            if not (np.isfinite(value) and 0.0 <= value <= 1.0):
                raise GraspsimError(f"{key} must be a probability in [0, 1], got {value!r}")
        if self.label_threshold is not None and not 0.0 < self.label_threshold <= 1.0:
            raise GraspsimError(f"label_threshold must be in (0, 1], got "
                                f"{self.label_threshold!r}")
        for key in ("pose_noise", "angle_noise"):
            value = getattr(self, key)
            if value is not None and not (np.isfinite(value) and value >= 0.0):
                raise GraspsimError(f"{key} must be a finite number >= 0, got {value!r}")

    def overridden(self, **changes) -> ReplaySetup:
        """This setup with each of ``changes`` that is not None put in its place (the command
        line's ``--pose-offset``, ``--grip-force``, ...); the name stays."""
        known = {f.name for f in dataclasses.fields(self)} - {"name"}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise GraspsimError(f"unknown replay setting(s) {unknown}: known are "
                                f"{sorted(known)}")
        changes = {k: v for k, v in changes.items() if v is not None}
        return dataclasses.replace(self, **changes) if changes else self

    def shake_config(self, config):
        """``config`` (a ShakeConfig) with this setup's per-trial noise and label threshold,
        where it sets them."""
        changes = {k: getattr(self, k) for k in ("pose_noise", "angle_noise")
                   if getattr(self, k) is not None}
        if self.label_threshold is not None:
            changes["success_threshold"] = self.label_threshold
        if self.still_held:
            changes.update(HELD_LIMITS)
        return dataclasses.replace(config, **changes) if changes else config

    def offset(self, row: dict) -> dict:
        """``row`` with its hand moved by :attr:`pose_offset` (world frame)."""
        if not any(self.pose_offset):
            return row
        return {**row, "hand_pos": [float(a) + b for a, b in zip(row["hand_pos"],
                                                                  self.pose_offset, strict=True)]}

    def to_dict(self) -> dict:
        """JSON-ready (compare.json's ``settings``)."""
        return {**dataclasses.asdict(self), "pose_offset": list(self.pose_offset)}


#: GRASPA-test's Franka Panda (module docstring).
GRASPA_PANDA = ReplaySetup("graspa-panda", grip_force=20.0, board_stop=True, palm_stop=True,
                           label_threshold=0.5, protocol="shake", still_held=True)
#: What graspsim shipped for GRASPA's Panda before, fitted by agreement, kept for the record
#: (rejected: module docstring).
GRASPA_PANDA_FITTED = ReplaySetup("graspa-panda-fitted", (0.000478, -0.011035, -0.010944), 20.0,
                               0.0152)
#: No correction: the recorded poses as they are, the gripper's own force (a lab's CSV trials).
PLAIN = ReplaySetup("none")
SETUPS = {s.name: s for s in (GRASPA_PANDA, GRASPA_PANDA_FITTED, PLAIN)}


def setup_for(rows: list[dict], name: str | ReplaySetup = "auto", **overrides) -> ReplaySetup:
    """The named setup (a ReplaySetup is taken as it is), or with "auto" GRASPA_PANDA when every
    row comes from GRASPA (its ``source`` is "graspa") and PLAIN otherwise; with ``overrides``
    (:meth:`ReplaySetup.overridden`) in place."""
    if isinstance(name, ReplaySetup):
        return name.overridden(**overrides)
    return _named(rows, name).overridden(**overrides)


def _named(rows: list[dict], name: str) -> ReplaySetup:
    if name == "auto":
        return GRASPA_PANDA if rows and all(r.get("source") == "graspa" for r in rows) \
            else PLAIN
    if name not in SETUPS:
        raise GraspsimError(f"unknown replay setup {name!r}: choose auto or one of "
                            f"{', '.join(SETUPS)}")
    return SETUPS[name]


def camera_error(results: str | Path) -> dict:
    """GRASPA-test's camera-robot error: camera-seen minus kinematic hand positions (board
    frame, m) over every camera-calibration output of the first Panda setup folder paired with
    the reaching test of the same pose set (an output whose orientations differ from a set's by
    over 10 deg belongs to another set; a copy of an output already paired is skipped).

    Returns ``{"pairs", "n", "mean" (3,), "sd" (3,), "mean_angle_deg"}``."""
    from graspsim.physical.graspa import read_poses

    setups = sorted((Path(results) / "experiment_data" / "panda").glob("panda-*"))
    if not setups:
        raise GraspsimError(f"{results}: no experiment_data/panda/panda-* folder (GRASPA-test's "
                            "results)")
    setup = setups[0]
    reached = {p.stem[-1]: read_poses(p) for p in sorted((setup / "reaching_test").glob("*.xml"))}
    diffs, angles, used, seen_before = [], [], [], set()
    for path in sorted((setup / "camera_calibration").glob("*.xml")):
        seen = read_poses(path)
        key = tuple(np.round(np.concatenate([m[:3, 3] for m in seen.values()]), 3))
        if not seen or key in seen_before:
            continue
        seen_before.add(key)
        for set_id, poses in reached.items():
            common = [k for k in seen if k in poses]
            if not common:
                continue
            cos = [(np.trace(seen[k][:3, :3].T @ poses[k][:3, :3]) - 1) / 2 for k in common]
            ang = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
            if ang.mean() < 10.0:
                diffs += [(seen[k][:3, 3] - poses[k][:3, 3]) / 1000.0 for k in common]
                angles += list(ang)
                used.append((path.name, f"reached_poses{set_id}.xml"))
                break
    if not diffs:
        raise GraspsimError(f"{setup}: no camera-calibration output pairs with a reaching test")
    d = np.array(diffs)
    return {"pairs": used, "n": len(d), "mean": d.mean(0).tolist(), "sd": d.std(0).tolist(),
            "mean_angle_deg": float(np.mean(angles))}
