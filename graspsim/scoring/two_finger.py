"""Scoring a parallel-jaw or user-hand grasp: the Barrett's energies, GWS and metrics, for pads.

``graspsim.score`` sends a ClosedGrasp of the ``parallel_jaw`` hand here. The closed
configuration (palm pose, each pad's travel from open) is put on the gripper's own compiled model
(``models/parallel_jaw/gripper.xml``, the wrist mount at the palm pose, MuJoCo's forward
kinematics), which gives:

- the virtual contacts (two on the palm face, four on each pad's inner face, normals toward
  the object) against the object's surface: ``contact``, ``potential_quality`` and
  ``guided_potential_quality``; ``autograsp_quality``, epsilon and volume from the real contacts,
  as for the Barrett (:func:`graspsim.scoring.energy.grasp_energies`);
- p1, p2: on each pad the real contact furthest along the approach axis (toward the pad's tip),
  else the pad's fingertip site; their midpoint is the grasp centre of the symmetry metrics;
- the hull of the housing's and pads' box corners (their bounding boxes, :func:`_hull_points`)
  for the volume enclosed.

Metrics that need three fingers or a spread joint (:data:`MISSING`: equilateralness, grasp
volume, finger spread) are NaN, which datasets record as missing (never 0). Finger extension is
the mean pad travel over the stroke (0 open, 1 closed); finger limit is Roa & Suarez's posture
form over the two slide joints.

A user hand (``graspsim hand add``, :mod:`graspsim.assets.user_hands`) is scored the same way on
its own model, posed with the closed grasp's joint positions: its virtual contacts, a p_i per
finger body, the hull of its collision geoms' bounding boxes; finger extension and finger limit
are missing too (graspsim knows no meaning of its joints).
"""

from __future__ import annotations

import threading

import mujoco
import numpy as np

from graspsim.schema import ENERGY_NAMES, METRIC_NAMES
from graspsim.scoring.energy import grasp_energies
from graspsim.scoring.metrics import (
    epsilon_metric,
    parallel_symmetry,
    perpendicular_symmetry,
    skewness,
    volume_enclosed,
    wrench_volume_metric,
)
from graspsim.scoring.quality import grasp_quality

#: Metrics a two-pad hand without spread does not have (recorded as missing).
MISSING = ("equilateralness", "grasp_volume", "finger_spread")


#: Per thread: the hands' own models posed for scoring (set_mount edits a model, so no model or
#: data is shared between threads, as the generator's workers share nothing).
_local = threading.local()


def _cached(key, build):
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    if key not in cache:
        cache[key] = build()
    return cache[key]


def _gripper():
    from graspsim.assets.parallel_jaw import ParallelJawHand

    def build():
        hand = ParallelJawHand.load()
        return hand, mujoco.MjData(hand.model)

    return _cached("parallel_jaw", build)


def posed(palm_pose: np.ndarray, travel) -> tuple:
    """The gripper at ``palm_pose`` (4, 4 world) with each pad ``travel`` (2,) m from open:
    (hand, data) after forward kinematics (the cached model; read it before the next call)."""
    from graspsim.assets.parallel_jaw import TRAVEL_LIMIT

    hand, data = _gripper()
    hand.set_mount(np.asarray(palm_pose, dtype=float))
    data.qpos[:] = 0.0
    data.qpos[hand.slide_qpos_ids] = TRAVEL_LIMIT[1] - np.asarray(travel, dtype=float)
    mujoco.mj_kinematics(hand.model, data)
    return hand, data


def pad_points(closed, tips: np.ndarray, approach: np.ndarray,
               fingers=("f1", "f2")) -> np.ndarray:
    """p_i (fingers, 3) world: on each finger's body the real contact furthest along
    ``approach``, else its fingertip ``tips[i]``."""
    points = np.asarray(closed.contact_points, dtype=float).reshape(-1, 3)
    links = np.asarray(closed.contact_links, dtype=object)
    out = np.array(tips, dtype=float)
    for i, finger in enumerate(fingers):
        mask = links == finger if len(links) else np.zeros(0, dtype=bool)
        if np.any(mask):
            out[i] = points[mask][int(np.argmax(points[mask] @ approach))]
    return out


def slide_limit(travel) -> float:
    """Finger limit of the two slide joints: ``1 - mean(((q - q_mid) / (q_max - q_mid))^2)``
    over each pad's travel clipped to its range (1 mid-stroke, 0 at a limit)."""
    from graspsim.assets.parallel_jaw import TRAVEL_LIMIT

    low, high = TRAVEL_LIMIT
    mid = 0.5 * (low + high)
    q = np.clip(np.asarray(travel, dtype=float), low, high)
    return float(1.0 - np.mean(((q - mid) / (high - mid)) ** 2))


def _hull_points(model: mujoco.MjModel, data: mujoco.MjData, geom_ids) -> np.ndarray:
    """Corners of each geom's bounding box (MuJoCo's geom_aabb, in the geom's frame), world."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                     dtype=float)
    out = []
    for g in geom_ids:
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        out.append((centre + signs * half) @ rot.T + data.geom_xpos[g])
    return np.concatenate(out)


def _user_hand(name: str):
    from graspsim.assets.hands import get_hand

    spec = get_hand(name)

    def build():
        model = mujoco.MjModel.from_xml_path(str(spec.mjcf))
        return spec, spec.hand_class(model, prefix=""), mujoco.MjData(model)

    # keyed by the files' times too: a hand removed and added again under its name is re-read
    stamp = tuple(spec.mjcf.parent.joinpath(f).stat().st_mtime_ns
                  for f in ("hand.xml", "spec.toml"))
    return _cached((name, stamp), build)


def score_parallel_jaw(closed, kinematics=None):
    """Energies, epsilon, volume and the applicable metrics of a parallel-jaw ClosedGrasp
    (a :class:`graspsim.scoring.score.GraspScore`; see the module docstring); ``kinematics``
    is the Barrett scorer's and unused here."""
    from graspsim.assets.parallel_jaw import TRAVEL_LIMIT

    travel = np.asarray(closed.proximal, dtype=float)
    hand, data = posed(np.asarray(closed.palm_pose, dtype=float), travel)
    stroke = TRAVEL_LIMIT[1] - TRAVEL_LIMIT[0]
    joints = {"finger_extension": float(np.mean(np.clip(travel, *TRAVEL_LIMIT)) / stroke),
              "finger_limit": slide_limit(travel)}
    return _score(closed, hand, data, _hull_points(hand.model, data, hand.geom_ids),
                  ("f1", "f2"), joints)


def score_user_hand(closed, kinematics=None):
    """The same for a user hand (``graspsim hand add``): its own model posed with the closed
    grasp's joint positions; no finger-joint metrics (finger extension and limit missing)."""
    from graspsim.scoring.batch import ScoringError

    spec, hand, data = _user_hand(closed.grasp.hand)
    if closed.joints is None:
        raise ScoringError(f"a {spec.name!r} closed grasp needs its joint positions (joints): "
                           "close it with graspsim.close_grasp or a shake trial")
    hand.set_mount(np.asarray(closed.palm_pose, dtype=float))
    data.qpos[:] = 0.0
    data.qpos[hand.joint_qpos_ids] = closed.joints
    mujoco.mj_kinematics(hand.model, data)
    hull = _hull_points(hand.model, data, hand.geom_ids)
    return _score(closed, hand, data, hull, spec.fingers, {})


def _score(closed, hand, data, hull: np.ndarray, fingers, joint_metrics: dict):
    from graspsim.assets.objects import load
    from graspsim.scoring.batch import _surface
    from graspsim.scoring.score import GraspScore, interior_points

    obj = load(closed.object)
    object_pose = np.asarray(closed.object_pose, dtype=float)
    rot, trans = object_pose[:3, :3], object_pose[:3, 3]
    inv = np.linalg.inv(object_pose)
    palm = np.asarray(closed.palm_pose, dtype=float)
    vc = hand.virtual_contacts(data)
    tips = hand.fingertips(data)
    surface, _ = _surface(obj)
    query = surface.query((vc.positions @ inv[:3, :3].T + inv[:3, 3])[None])
    com = rot @ obj.com + trans
    points = np.asarray(closed.contact_points, dtype=float).reshape(-1, 3)
    normals = np.asarray(closed.contact_normals, dtype=float).reshape(-1, 3)
    quality = grasp_quality(points, normals, obj.graspit_mu, com, obj.r_max)
    energies = grasp_energies(query.distance[0], query.direction[0],
                              (vc.normals @ inv[:3, :3].T)[None][0], vc.mu, points, normals,
                              obj.graspit_mu, com, obj.r_max, contact_quality=quality)
    approach = palm[:3, 2]
    p = pad_points(closed, tips, approach, fingers)
    # the symmetry metrics take three points and use only their centroid: give them the
    # fingers' centroid three times
    three = np.repeat(p.mean(axis=0)[None], 3, axis=0)
    axes = obj.principal_axes @ rot.T
    values = {
        **joint_metrics,
        "parallel_symmetry": float(parallel_symmetry(three, com, axes, obj.principal_extents)),
        "perpendicular_symmetry": float(perpendicular_symmetry(three, com, axes,
                                                               obj.principal_extents)),
        "volume_enclosed": float(np.clip(volume_enclosed(interior_points(obj) @ rot.T + trans,
                                                         hull), 0.0, 1.0)),
        "skewness": float(skewness(approach, axes[0])),
        "epsilon": float(epsilon_metric(quality.gws_epsilon)),
        "wrench_volume": float(wrench_volume_metric(quality.volume)),
    }
    metrics = {name: values.get(name, float("nan")) for name in METRIC_NAMES}
    return GraspScore(
        energies={name: float(energies[name]) for name in ENERGY_NAMES},
        gws_epsilon=float(quality.gws_epsilon), volume=float(quality.volume), metrics=metrics,
        contact_distances_mm=query.distance[0] * 1000.0, contacts_inside=query.inside[0],
        n_contacts=len(points), fingertip_points=p, closed=closed,
    )
