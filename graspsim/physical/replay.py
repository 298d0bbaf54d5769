"""Replaying a physical grasp trial in MuJoCo: its object alone on the table at its recorded pose,
the gripper at its recorded pose, N perturbed trials.

The recorded hand pose places the Panda Hand's tcp (``panda_tcp`` of GRASPA's
``panda_gripper_8_contacts.xml``: 105 mm along the hand's z from its root, 46.6 mm beyond the
finger roots at 58.4 mm; x along the pads' width, y the closing axis, z the approach). graspsim's
``parallel_jaw`` places its palm frame at the palm face between the finger roots with the same
axes (``models/parallel_jaw/README.md``), so the palm pose is the tcp pose moved back
:data:`TCP_DEPTH` along its own z.

The object is built from its mesh by the user-mesh path (CoACD, cached under
``$GRASPSIM_OBJECTS_DIR``) and placed at its recorded pose, then moved along the world z so that
its lowest vertex touches the table (the recorded poses are printed to a tenth of a millimetre
and 1e-4 in rotation: an object may float or sink by a millimetre or two; the shift is
reported) and horizontally over the table's centre; the hand moves with it.
Everything else is graspsim's trial (:class:`graspsim.sim.TrialRunner`): the approach from
``backoff`` behind the pose, close, lift, and the protocol's shake; a start pose in collision
makes a trial invalid with the reason, never a failure.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError
from graspsim.physical.frames import FINGER_BASE_Z, PANDA_HAND, TCP_OFFSET  # their one home
from graspsim.rotations import mat_to_quat, quat_to_mat

#: The Panda Hand's tcp beyond graspsim's palm face (the finger roots) along the approach axis,
#: m (105 - 58.4 mm).
TCP_DEPTH = TCP_OFFSET - FINGER_BASE_Z


class ReplayError(GraspsimError):
    """A physical trial that cannot be replayed (its object does not build, a bad pose)."""


def pose_matrix(pos, quat) -> np.ndarray:
    """(4, 4) from a position (3,) and a quaternion w x y z (4,)."""
    out = np.eye(4)
    out[:3, :3] = quat_to_mat(np.asarray(quat, dtype=float))
    out[:3, 3] = np.asarray(pos, dtype=float)
    return out


def palm_from_tcp(tcp_world: np.ndarray) -> np.ndarray:
    """The parallel-jaw palm pose (4, 4) of a Panda tcp pose (4, 4), both in the world."""
    back = np.eye(4)
    back[2, 3] = -TCP_DEPTH
    return np.asarray(tcp_world, dtype=float) @ back


#: A mesh that is not watertight (and that trimesh cannot repair) is replayed as its convex hull
#: when the hull fits it: 90% of the mesh's vertices within this share of its smallest extent
#: of the hull's surface (GRASPA's chips can: 3.7 mm of 83 mm, 4.5%; a banana's hull is 15%
#: off and would be refused).
HULL_FIT = 0.05


def hull_fit(mesh) -> dict:
    """How closely a mesh's convex hull fits it: the 90th percentile and the largest distance
    (m) of its vertices (at most 5,000, evenly taken) from the hull's surface, and the share
    of its smallest extent that the percentile is."""
    import trimesh

    hull = mesh.convex_hull
    vertices = np.asarray(mesh.vertices)[::max(1, len(mesh.vertices) // 5000)]
    gap = np.abs(trimesh.proximity.signed_distance(hull, vertices))
    p90 = float(np.percentile(gap, 90))
    return {"p90": p90, "max": float(gap.max()), "share": p90 / float(min(mesh.extents))}


def build_object(name: str, mesh: str | Path, mass: float):
    """The user object of a trial's mesh (built once, then the cache): an ObjectModel. A mesh
    that is not watertight is built from its convex hull when the hull fits it (:data:`HULL_FIT`;
    the model's ``notes`` say so), else ReplayError with both reasons."""
    from graspsim.assets.objects import build_user_mesh

    try:
        model, _ = build_user_mesh(mesh, mass=mass, name=name, grids=False)
    except GraspsimError as exc:
        if "not watertight" not in str(exc):
            raise ReplayError(f"object {name!r} ({mesh}) does not build: {exc}") from exc
        hull = _hull_mesh(name, mesh)
        if hull is None:
            raise ReplayError(f"object {name!r} ({mesh}) does not build: {exc}; its convex "
                              f"hull does not fit it within {HULL_FIT:.0%} of its smallest "
                              "extent either") from exc
        model, _ = build_user_mesh(hull, mass=mass, name=name, grids=False)
    return model


def _hull_mesh(name: str, mesh: str | Path) -> Path | None:
    """The convex hull of ``mesh`` written under the user objects folder (None if it does not
    fit, :data:`HULL_FIT`); its fit goes beside it as JSON."""
    import json

    import trimesh

    from graspsim.paths import user_objects_dir, writable_dir

    source = trimesh.load_mesh(str(mesh))
    fit = hull_fit(source)
    if fit["share"] > HULL_FIT:
        return None
    folder = writable_dir(user_objects_dir() / "_hulls", "GRASPSIM_OBJECTS_DIR")
    path = folder / f"{name}.stl"
    tmp = path.with_suffix(".tmp.stl")
    source.convex_hull.export(tmp)
    tmp.replace(path)
    (folder / f"{name}.json").write_text(json.dumps({"source": str(mesh), **fit}) + "\n")
    return path


def hull_note(name: str) -> dict | None:
    """The hull fit of an object built from its convex hull by :func:`build_object`, or None."""
    import json

    from graspsim.paths import user_objects_dir

    path = user_objects_dir() / "_hulls" / f"{name}.json"
    return json.loads(path.read_text()) if path.is_file() else None


@functools.lru_cache(maxsize=16)
def _mesh_vertices(path: str, stamp: int) -> np.ndarray:
    """The vertices (n, 3) of a built object's mesh, read once per file version (``stamp``)."""
    import trimesh

    return np.asarray(trimesh.load_mesh(path, process=False).vertices)


def table_shift(model, object_world: np.ndarray) -> float:
    """The world-z move (m) that puts the object's lowest vertex on the table top (z = 0)."""
    path = Path(model.folder) / f"{model.name}.obj"
    vertices = _mesh_vertices(str(path), path.stat().st_mtime_ns)
    points = vertices @ object_world[:3, :3].T + object_world[:3, 3]
    return float(-points[:, 2].min())


@dataclasses.dataclass(frozen=True)
class PlacedObject:
    """An object model placed at a recorded pose: ``model`` (its resting pose replaced by the
    placement), ``world`` (4, 4) the pose used (in the scene), ``shift`` the z move applied (m),
    ``centring`` the horizontal move (2,) m that brought the object over the table's centre,
    ``settled`` how it came to rest there (:class:`graspsim.physical.resting.Settled`; None
    when not settled): ``world`` is its pose at rest."""

    model: object
    world: np.ndarray
    shift: float
    centring: tuple[float, float] = (0.0, 0.0)
    settled: object = None

    @property
    def move(self) -> np.ndarray:
        """(3,) the whole move from the recorded pose to the scene's, m: the hand's too."""
        return np.array([*self.centring, self.shift])


def place(model, object_pos, object_quat, settle: bool = True) -> PlacedObject:
    """The object resting on the table at its recorded pose, moved along z to touch it and
    horizontally to stand over the table's centre (the scene's table is 1 m square, a board's
    frame may put an object half a metre from its origin: GRASPA's layout 1 has the banana at
    x = -0.51 m, off the table's edge, where it fell through the floor), then with ``settle``
    come to rest there (:func:`graspsim.physical.resting.settle`; the hand does not move
    with that)."""
    from graspsim.physical.resting import settle as come_to_rest

    world = pose_matrix(object_pos, object_quat)
    shift = table_shift(model, world)
    centring = (-float(world[0, 3]), -float(world[1, 3]))
    world[:3, 3] += [*centring, shift]
    settled = come_to_rest(model, world) if settle else None
    if settled is not None:
        world = settled.world.copy()
    placed = dataclasses.replace(model, resting_pos=world[:3, 3].copy(),
                                 resting_quat=mat_to_quat(world[:3, :3]), riser=None)
    return PlacedObject(placed, world, shift, centring, settled)


#: The parallel-jaw gripper's drive (``models/parallel_jaw``: a position servo on the pads' gap
#: whose force limit is the squeeze of each pad).
GRIPPER_ACTUATOR = "gripper"


#: MuJoCo's own default soft contact (solref, solimp), the prior for compliant pads.
SOFT_CONTACT = ((0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0))


#: The Panda's Cartesian impedance at libfranka's defaults, (N/m along each axis, Nm/rad about
#: each): ``setCartesianImpedance({{3000, 3000, 3000, 300, 300, 300}})`` in libfranka's
#: ``setDefaultBehavior`` (examples_common.cpp), which the Panda's own motion controllers run
#: under unless a program sets another.
PANDA_IMPEDANCE = (3000.0, 300.0)
WRIST_SLIDES = ("wrist_x", "wrist_y", "wrist_z")


def compliant_wrist(model, prefix: str = f"{PANDA_HAND}/", stiffness: float =
                    PANDA_IMPEDANCE[0]) -> float:
    """Give the hand's wrist slide servos ``stiffness`` (N/m; the Panda's, 3000) instead of
    graspsim's stiff 20,000, critically damped for the mass they move (the hand's subtree, whose
    weight its gravity compensation cancels, as the Panda's controller cancels its configured
    hand): kv = 2 sqrt(kp m). The hinges are left at the model's 300 Nm/rad, which is already the
    Panda's rotational impedance. Returns the damping (N s/m). The wrist's velocity lead reads
    the gains when the hand is bound, so trials track with them."""
    palm = model.body(prefix + "palm").id
    mass = float(model.body_subtreemass[palm])
    damping = 2.0 * float(np.sqrt(stiffness * mass))
    for name in WRIST_SLIDES:
        actuator = model.actuator(prefix + name).id
        model.actuator_gainprm[actuator, 0] = stiffness
        model.actuator_biasprm[actuator, 1] = -stiffness
        model.actuator_biasprm[actuator, 2] = -damping
    return damping


def replay_scene(placed: PlacedObject, settings=None, grip_force: float | None = None,
                 soft_contact: bool = False, wrist_impedance: bool = False):
    """A compiled shake scene of the placed object and the parallel-jaw gripper; ``grip_force``
    (N per pad) replaces the gripper's force limit (its data-sheet 70 N continuous) where the
    physical trials squeezed with another force; ``soft_contact`` gives the object's contacts
    (which take its parameters: its geoms carry the contact priority) MuJoCo's default soft
    contact (:data:`SOFT_CONTACT`, a 20 ms time constant) instead of graspsim's stiff 4 ms, a
    stand-in for compliant fingertips (the Franka Hand's are not on record); ``wrist_impedance``
    gives the wrist the Panda's Cartesian impedance (:func:`compliant_wrist`) instead of a stiff
    servo."""
    from graspsim.assets.hands import get_hand
    from graspsim.sim.scene import SceneSettings, ShakeScene, compile_scene, compose

    settings = settings or SceneSettings()
    hand = get_hand(PANDA_HAND)
    model = compile_scene(compose(placed.model, settings, hand))
    if grip_force is not None:
        if not (np.isfinite(grip_force) and grip_force > 0):
            raise ReplayError(f"grip_force must be a positive number of newtons, got "
                              f"{grip_force!r}")
        actuator = model.actuator(f"{PANDA_HAND}/{GRIPPER_ACTUATOR}").id
        model.actuator_forcerange[actuator] = (-grip_force, grip_force)
    if wrist_impedance:
        compliant_wrist(model)
    scene = ShakeScene(model, placed.model, settings, hand)
    if soft_contact:
        model.geom_solref[scene.object_geoms] = SOFT_CONTACT[0]
        model.geom_solimp[scene.object_geoms] = SOFT_CONTACT[1]
    return scene


def replay_grasp(placed: PlacedObject, hand_pos, hand_quat, name: str = "",
                 hand_frame: str = "tcp"):
    """The recorded tcp (or hand root) pose as a parallel-jaw :class:`graspsim.sim.Grasp` in the
    object's frame, fully open (the Panda opens to 80 mm before it closes)."""
    from graspsim.sim.grasp import Grasp

    tcp = pose_matrix(hand_pos, hand_quat)
    if hand_frame == "root":  # the hand root's pose: its tcp is 105 mm along its z
        tcp = tcp @ pose_matrix((0.0, 0.0, TCP_OFFSET), (1.0, 0.0, 0.0, 0.0))
    elif hand_frame != "tcp":
        raise ReplayError(f"hand_frame {hand_frame!r}: a Panda pose places its tcp or root")
    tcp[:3, 3] += placed.move  # the hand moves with the object it was planned on (not its settle)
    palm = np.linalg.inv(placed.world) @ palm_from_tcp(tcp)
    return Grasp(object=placed.model.name, position=palm[:3, 3],
                 quaternion=mat_to_quat(palm[:3, :3]), spread=0.0, preshape=(0.0, 0.0),
                 name=name, hand=PANDA_HAND)


def replayed_grasp(placed: PlacedObject, row: dict, pad_bound: float = 0.0):
    """``(grasp, pad_case, pad_move)``: the row's recorded hand pose as a grasp of the placed
    object (:func:`replay_grasp`), moved where a pad is over the object
    (:func:`graspsim.physical.clearance.clear_pads`, within ``pad_bound`` m)."""
    from graspsim.physical.clearance import clear_pads

    grasp = replay_grasp(placed, row["hand_pos"], row["hand_quat"], name=row["trial_id"],
                         hand_frame=row.get("hand_frame", "tcp"))
    return clear_pads(grasp, placed.model, pad_bound)


#: Failure modes of a trial in which the object never left the table with the hand (the
#: physical ``grasped`` = 0: GRASPA's "the object was lifted").
NOT_LIFTED = ("never_lifted", "dropped_lift")


def replay_runner(scene, config, grasp, protocol=None, board_stop: bool = False,
                  palm_stop: bool = False):
    """The trial runner of a replay: graspsim's shake (``protocol`` None) or ``protocol``'s,
    with ``board_stop`` the hand stopping where it meets the board and ``palm_stop`` where its
    palm meets the object (:class:`graspsim.physical.board.BoardStop`, fitted to ``grasp``'s
    pre-shape)."""
    from graspsim.physical.board import BoardStop, hand_corners, object_points
    from graspsim.physical.impossible import hand_boxes
    from graspsim.sim.rollout import TrialRunner

    runner = TrialRunner(scene, config) if protocol is None else protocol.runner(scene, config)
    if board_stop or palm_stop:
        palm = ([b for b in hand_boxes(scene, grasp) if b["palm"]], object_points(scene)) \
            if palm_stop else None
        runner.reach = BoardStop(hand_corners(scene, grasp) if board_stop else None,
                                 most=runner.config.backoff, palm=palm)
    return runner


@dataclasses.dataclass(frozen=True)
class Staged:
    """A row made ready to replay, as the replay and the gallery both make it: the object
    ``placed`` at rest, the compiled ``scene``, the ``grasp`` (the recorded pose offset by the
    setup and moved where a pad was over the object: ``pad_case``, ``pad_move``), the trial
    ``runner`` (the protocol's, the hand stopping on the board where the setup says) and the
    shake ``config`` with the setup's per-trial noise."""

    placed: PlacedObject
    scene: object
    grasp: object
    pad_case: str
    pad_move: float
    runner: object
    config: object


def stage(row: dict, config, setup=None, protocol=None, model=None) -> Staged:
    """The steps before a row's trials (:class:`Staged`): ``setup`` a
    :class:`graspsim.physical.setup.ReplaySetup` (None: the recorded poses as they are, the
    gripper's own force), ``protocol`` as for :func:`replay`."""
    from graspsim.physical.setup import PLAIN

    setup = setup or PLAIN
    config = setup.shake_config(config)
    row = setup.offset(row)
    model = model or build_object(row["object"], row["mesh"], row["mass"])
    placed = place(model, row["object_pos"], row["object_quat"])
    scene = replay_scene(placed, config.scene, setup.grip_force, setup.soft_contact,
                         setup.wrist_impedance)
    grasp, pad_case, pad_move = replayed_grasp(placed, row, setup.pad_move_bound)
    runner = replay_runner(scene, config, grasp, protocol, setup.board_stop, setup.palm_stop)
    return Staged(placed, scene, grasp, pad_case, pad_move, runner, config)


def replay(row: dict, config, trials: int, seed: int, model=None, scored: bool = True,
           protocol=None, setup=None, check_poses: bool = True) -> dict:
    """Replay one trial row (the physical table's columns) under ``config`` (a ShakeConfig):
    graspsim's shake, or with ``protocol`` (a
    :class:`graspsim.physical.stability.StabilityProtocol`, or anything whose
    ``runner(scene, config)`` gives a runner with a ``stability(outcome)`` score) GRASPA's
    stability trajectory, whose result also holds ``sim_stability``, the mean over valid trials
    of the share of rotated waypoints at which the object was still held (None without a valid
    trial). ``setup``: the :class:`graspsim.physical.setup.ReplaySetup` (None: the recorded
    pose, the gripper's own force): its pose offset, grip force (:func:`replay_scene`), pad
    bound (a pad over the object moves the hand along its closing axis where a move of at most
    this much clears it, :func:`graspsim.physical.clearance.clear_pads`), board stop (each
    trial's hand stops where it meets the board, :mod:`graspsim.physical.board`) and per-trial
    noise, all applied by :func:`stage`. ``check_poses``: count the trials whose hand is where
    no arm can have been (:func:`graspsim.physical.impossible.impossible_poses`: its keys join
    the result).

    Returns ``{"trial_id", "sim_success_rate", "sim_label", "sim_grasped_rate",
    "sim_grasped", "sim_statuses", "sim_failure_modes", "sim_reasons", "table_shift",
    "pad_case", "pad_move", "board_case", "board_stop", "approach_object_force",
    "approach_board_force", "settle_move", "settle_turn", "settle_at_rest", "score"}``:
    the success rate and label of the whole protocol, the share of valid trials whose object was
    lifted with the hand (it failed, if at all, after the lift) and its label at the same
    threshold, the trials' statuses, the failed trials' failure modes
    (:data:`graspsim.sim.outcome.FAILURE_MODES`), the invalid and unstable trials' reasons, the
    z move of the object, the pad case and move (m; :mod:`graspsim.physical.clearance`), how far
    (m) the unperturbed hand backs off from the board and its case
    (:data:`graspsim.physical.board.BOARD_CASES`; None without ``board_stop``), the
    largest force (N) its approach puts on the object and on the board
    (:func:`graspsim.physical.board.approach_contact`; None unless ``scored``), how far
    (m) and how much (deg) the object moved coming to rest and whether it did
    (:mod:`graspsim.physical.resting`), and with ``scored`` the nominal closed grasp's energies
    and metrics (None when the hand does not close on it).
    A row whose object does not build raises ReplayError."""
    from graspsim.physical.board import approach_contact
    from graspsim.physical.impossible import impossible_poses
    from graspsim.schema import held
    from graspsim.scoring import score as score_grasp

    staged = stage(row, config, setup, protocol, model)
    placed, scene, grasp, runner = staged.placed, staged.scene, staged.grasp, staged.runner
    pad_case, pad_move = staged.pad_case, staged.pad_move
    board_case, backed = (None, None) if runner.reach is None else \
        runner.reach.case(scene.palm_pose(grasp.pose))
    pushed = approach_contact(runner, grasp) if scored else None
    result = runner.shake(grasp, trials, seed, with_closed=scored)
    softened = 0
    if setup is not None and 0.0 < setup.soft_prior and not setup.soft_contact:
        from graspsim.physical.priors import run_trials, soft_trials, with_trials

        soft = [i for i, s in enumerate(soft_trials(len(result.trials), setup.soft_prior, seed))
                if s]
        pads = stage(row, config, dataclasses.replace(setup, soft_contact=True), protocol,
                     model).runner
        result = with_trials(result, dict(zip(soft, run_trials(pads, grasp, soft, seed),
                                              strict=True)))
        softened = len(soft)
    reflexed = 0
    if setup is not None and setup.reflex > 0.0:
        from graspsim.physical.reflex import pressing_trials, reflexes, with_reflexes

        stopped = reflexes(pressing_trials(runner, grasp, len(result.trials), seed),
                           setup.reflex, seed)
        result, reflexed = with_reflexes(result, stopped), sum(stopped)
    poses = impossible_poses(runner, grasp, len(result.trials), seed) if check_poses else {}
    valid = [o for o in result.trials if o.valid]
    lifted = [o.status == "success" or o.failure_mode not in NOT_LIFTED for o in valid]
    grasped_rate = sum(lifted) / len(lifted) if lifted else None
    score = None
    if scored and result.closed is not None:
        try:
            score = score_grasp(result.closed).to_dict()
        except GraspsimError:
            score = None
    return {"trial_id": row["trial_id"], "sim_success_rate": result.success_rate,
            "sim_label": result.label, "sim_grasped_rate": grasped_rate,
            "sim_grasped": None if grasped_rate is None else
            bool(held(grasped_rate, runner.config.success_threshold)),
            "sim_statuses": [o.status for o in result.trials],
            "sim_failure_modes": [o.failure_mode for o in result.trials if o.failure_mode],
            "sim_reasons": sorted({o.reason for o in result.trials
                                   if o.status in ("invalid", "unstable")}),
            "table_shift": placed.shift, "pad_case": pad_case, "pad_move": pad_move,
            "board_case": board_case, "board_stop": backed,
            "approach_object_force": None if pushed is None else pushed["object"],
            "approach_board_force": None if pushed is None else pushed["board"],
            **_settle_record(placed.settled),
            "score": score, "reflex_trials": reflexed, "soft_trials": softened, **poses,
            **({} if protocol is None else {"sim_stability": _mean_stability(runner, valid)})}


def _settle_record(settled) -> dict:
    if settled is None:
        return {"settle_move": None, "settle_turn": None, "settle_at_rest": None}
    return {"settle_move": float(np.linalg.norm(settled.move)), "settle_turn": settled.turn,
            "settle_at_rest": settled.at_rest}


def _mean_stability(runner, valid) -> float | None:
    scores = [runner.stability(o) for o in valid]
    return sum(scores) / len(scores) if scores else None
