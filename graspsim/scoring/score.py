"""Score a grasp: close the hand as a shake trial does, then its energies, GWS and metrics.

``score(grasp_or_closed)`` is ``graspsim.score``. From a ``ClosedGrasp`` (the simulator's state
after closing, before the lift; world = table frame) it computes:

Energies (``graspsim.schema.ENERGY_NAMES``), in the object's frame:
    the closed configuration's 19 virtual contacts (numpy kinematics with the palm pose
    ``inv(object_pose) @ palm_pose``) against the object's surface (``SurfaceDistance``) give
    ``contact``, ``potential_quality`` and ``guided_potential_quality``; ``autograsp_quality``
    uses the same GWS as gws_epsilon and volume below. The single path for these three is
    ``graspsim.scoring.batch``, so they equal the batched energies of the same configuration.
gws_epsilon and volume (the raw Ferrari-Canny epsilon and the hull volume):
    the 6-D L1 grasp wrench space of the *real* MuJoCo contacts (points and the inward normals
    along which the hand pushes), mu = the object's ``graspit_mu`` (GraspIt!'s table, the
    Barrett's links against the object's material), torque scaled by the object's ``r_max``,
    about its centre of mass in the world. -1 and 0 without force closure (and without contacts).
The eleven metrics (``graspsim.schema.METRIC_NAMES``; formulas in ``graspsim.scoring.metrics``):
    - p1, p2, p3: the most distal real contact of each finger -- on its distal link the contact
      furthest along the link (projection on the joint-to-fingertip axis), else on its proximal
      link the one furthest along it, else the finger's fingertip site (knuckle contacts do not
      count as finger contacts);
    - p0 = the palm frame's origin (palm-face centre), approach = its +z;
    - centre of mass, principal axes (rows e1 e2 e3) and extents of the ObjectModel, taken to
      the world by ``object_pose``;
    - joint angles (spread, proximal, distal) of the closed state;
    - volume enclosed: the fraction of ``ENCLOSED_SAMPLES`` points (uniform in the object's
      mesh, seeded with ``ENCLOSED_SEED``, the same for every grasp of an object) inside the
      convex hull of the corners of the hand's 11 collision geoms (boxes: 8 corners; the palm
      cylinder: 16 points on each rim);
    - epsilon and wrench volume: gws_epsilon and volume as above, no force closure exporting
      as 0 (``epsilon = max(gws_epsilon, 0)``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import mujoco
import numpy as np

from graspsim.assets.hand import FINGERS
from graspsim.assets.kinematics import BODIES, HandKinematics
from graspsim.schema import ENERGY_NAMES, METRIC_NAMES
from graspsim.scoring.batch import ScoringError, virtual_contact_state
from graspsim.scoring.energy import grasp_energies
from graspsim.scoring.metrics import grasp_metrics, volume_enclosed
from graspsim.scoring.quality import grasp_quality

#: Points sampled in the object for the volume-enclosed metric, and their seed.
ENCLOSED_SAMPLES = 4096
ENCLOSED_SEED = 0
#: Points on each rim of a cylinder geom (the palm body) for the hand's hull.
CYLINDER_RIM_POINTS = 16
_BODY = {name: i for i, name in enumerate(BODIES)}


class GraspNotClosedError(ScoringError):
    """The simulator could not close the hand on the grasp (invalid start or unstable)."""


@dataclasses.dataclass(frozen=True)
class GraspScore:
    """Everything ``score`` computes for one grasp.

    energies : dict ENERGY_NAMES -> float (contact in mm; potential_quality -epsilon or +1;
        guided_potential_quality either; autograsp_quality <= 0).
    gws_epsilon : float, the raw 6-D L1 epsilon of the real contacts, -1 without force closure
        (the dataset column ``gws_epsilon``; the metric ``epsilon`` is ``max(gws_epsilon, 0)``).
    volume : float, 6-D volume of that GWS, 0 without force closure.
    metrics : dict METRIC_NAMES -> float, in that order.
    contact_distances_mm : (19,) float, mm, each virtual contact's distance to the surface.
    contacts_inside : (19,) bool, virtual contacts inside the object (pads pressing into it).
    n_contacts : int, real hand-object contacts of the closed state.
    fingertip_points : (3, 3) float, metres, world: p1, p2, p3 as used by the metrics.
    closed : the ClosedGrasp scored.
    """

    energies: dict
    gws_epsilon: float
    volume: float
    metrics: dict
    contact_distances_mm: np.ndarray
    contacts_inside: np.ndarray
    n_contacts: int
    fingertip_points: np.ndarray
    closed: object

    def to_dict(self) -> dict:
        """JSON-ready: energies, gws_epsilon, volume, metrics, and the diagnostics."""
        return {
            "object": self.closed.object,
            "grasp": self.closed.grasp.to_dict(),
            "energies": dict(self.energies),
            "gws_epsilon": self.gws_epsilon,
            "volume": self.volume,
            # a metric that does not apply to the hand (NaN) is missing: JSON null
            "metrics": {k: (None if v != v else v) for k, v in self.metrics.items()},
            "diagnostics": {
                "contact_distances_mm": self.contact_distances_mm.tolist(),
                "contacts_inside": self.contacts_inside.tolist(),
                "n_contacts": self.n_contacts,
                "contact_links": list(self.closed.contact_links),
                "fingertip_points": self.fingertip_points.tolist(),
                "spread": self.closed.spread,
                "proximal": self.closed.proximal.tolist(),
                "distal": self.closed.distal.tolist(),
            },
        }


@functools.lru_cache(maxsize=16)
def _interior_points(folder: str, n: int, seed: int) -> np.ndarray:
    """(n, 3) points uniform inside the object's mesh, object frame, metres (rejection)."""
    from graspsim.assets.geometry import inside_mesh
    from graspsim.assets.objects import read_object

    mesh = read_object(Path(folder)).mesh
    lo, hi = np.asarray(mesh.bounds, dtype=float)
    rng = np.random.default_rng(seed)
    found, total = [], 0
    for _ in range(200):
        cand = lo + rng.random((max(4 * n, 1024), 3)) * (hi - lo)
        keep = cand[inside_mesh(mesh.vertices, mesh.faces, cand)]
        found.append(keep)
        total += len(keep)
        if total >= n:
            break
    pts = np.concatenate(found)[:n]
    if len(pts) < n:
        raise ScoringError(f"could not sample the inside of {folder}: is its mesh watertight?")
    return pts


def interior_points(obj, n: int = ENCLOSED_SAMPLES, seed: int = ENCLOSED_SEED) -> np.ndarray:
    """Points uniform inside an ObjectModel's mesh: (n, 3) float, metres, object frame (cached)."""
    return _interior_points(str(obj.folder), n, seed)


def hand_hull_points(kin: HandKinematics, pose, spread, proximal, distal) -> np.ndarray:
    """Corner points of the hand's collision geoms in the frame of ``pose``.

    pose : (4, 4) float, metres, the palm frame. spread : rad. proximal, distal : (3,) rad.
    Returns (p, 3) float, metres: 8 corners per box, ``CYLINDER_RIM_POINTS`` per cylinder rim,
    6 axis points per sphere, 8 box corners around each capsule.
    """
    frames = kin.link_geom_frames(pose, spread, proximal, distal)[0]
    out = []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                     dtype=float)
    phi = 2.0 * np.pi * np.arange(CYLINDER_RIM_POINTS) / CYLINDER_RIM_POINTS
    for frame, gtype, size in zip(frames, kin.geom_type, kin.geom_size, strict=True):
        if gtype == mujoco.mjtGeom.mjGEOM_BOX:
            local = signs * size
        elif gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
            r, h = size[0], size[1]
            rim = np.c_[r * np.cos(phi), r * np.sin(phi), np.zeros_like(phi)]
            local = np.concatenate([rim + [0, 0, h], rim - [0, 0, h]])
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            local = signs * [size[0], size[0], size[1] + size[0]]
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            local = np.concatenate([np.eye(3), -np.eye(3)]) * size[0]
        else:
            raise ScoringError(f"hand geom type {gtype} has no hull points")
        out.append(local @ frame[:3, :3].T + frame[:3, 3])
    return np.concatenate(out)


def fingertip_points(closed, kin: HandKinematics) -> np.ndarray:
    """p1, p2, p3 of the metrics: (3, 3) float, metres, world (see the module docstring)."""
    frames = kin.link_frames(closed.palm_pose, closed.spread, closed.proximal, closed.distal)[0]
    tips = kin.fingertips(closed.palm_pose, closed.spread, closed.proximal, closed.distal)[0]
    points = np.asarray(closed.contact_points, dtype=float).reshape(-1, 3)
    links = np.asarray(closed.contact_links, dtype=object)
    out = tips.copy()
    for i, finger in enumerate(FINGERS):
        distal, proximal = frames[_BODY[f"{finger}_distal"]], frames[_BODY[f"{finger}_proximal"]]
        for link, start, end in ((f"{finger}_distal", distal[:3, 3], tips[i]),
                                 (f"{finger}_proximal", proximal[:3, 3], distal[:3, 3])):
            mask = links == link if len(links) else np.zeros(0, dtype=bool)
            if np.any(mask):
                axis = end - start
                along = (points[mask] - start) @ axis
                out[i] = points[mask][int(np.argmax(along))]
                break
    return out


def score_closed(closed, kinematics: HandKinematics | None = None) -> GraspScore:
    """Energies, epsilon, volume and the metrics of a ClosedGrasp, by its hand's scorer
    (:attr:`graspsim.assets.hands.HandSpec.scorer`: :func:`score_barrett` for the Barrett,
    :mod:`graspsim.scoring.two_finger` for the parallel-jaw gripper and user hands)."""
    from graspsim.assets.hands import get_hand

    spec = get_hand(closed.grasp.hand)
    scored = spec.plugin("scorer")(closed, kinematics)
    def number(v) -> bool:
        return v is not None and bool(np.isfinite(v))

    if any(number(v) and m not in spec.metrics for m, v in scored.metrics.items()):
        # a metric the hand's spec does not name is missing for it (NaN), never a number
        scored = dataclasses.replace(scored, metrics={
            m: (v if m in spec.metrics or not number(v) else math.nan)
            for m, v in scored.metrics.items()})
    return scored


def score_barrett(closed, kinematics: HandKinematics | None = None) -> GraspScore:
    """Energies, epsilon, volume and the eleven metrics of a Barrett ClosedGrasp (see module
    docstring); ``kinematics`` the hand's (default: the Barrett's)."""
    from graspsim.assets.objects import load

    obj = load(closed.object)
    kin = kinematics or HandKinematics.default()
    object_pose = np.asarray(closed.object_pose, dtype=float)
    rot, trans = object_pose[:3, :3], object_pose[:3, 3]
    palm_in_object = np.linalg.inv(object_pose) @ np.asarray(closed.palm_pose, dtype=float)
    state = virtual_contact_state(obj, palm_in_object, closed.spread, closed.proximal,
                                  closed.distal, kin)
    com = rot @ obj.com + trans
    points = np.asarray(closed.contact_points, dtype=float).reshape(-1, 3)
    normals = np.asarray(closed.contact_normals, dtype=float).reshape(-1, 3)
    quality = grasp_quality(points, normals, obj.graspit_mu, com, obj.r_max)
    energies = grasp_energies(state.distance[0], state.direction[0], state.normals[0],
                              state.mu, points, normals, obj.graspit_mu, com, obj.r_max,
                              contact_quality=quality)
    tips = fingertip_points(closed, kin)
    palm = np.asarray(closed.palm_pose, dtype=float)
    hand_points = hand_hull_points(kin, palm, closed.spread, closed.proximal, closed.distal)
    object_points = interior_points(obj) @ rot.T + trans
    metrics = grasp_metrics(
        tips, palm[:3, 3], palm[:3, 2], com, obj.principal_axes @ rot.T,
        obj.principal_extents, closed.spread, closed.proximal, closed.distal,
        gws_epsilon=quality.gws_epsilon, wrench_volume=quality.volume,
        enclosed_fraction=volume_enclosed(object_points, hand_points),
    )
    return GraspScore(
        energies={name: float(energies[name]) for name in ENERGY_NAMES},
        gws_epsilon=float(quality.gws_epsilon), volume=float(quality.volume),
        metrics={name: metrics[name] for name in METRIC_NAMES},
        contact_distances_mm=state.distance[0] * 1000.0, contacts_inside=state.inside[0],
        n_contacts=len(points), fingertip_points=tips, closed=closed,
    )


def score(grasp_or_closed, config=None) -> GraspScore:
    """Score a grasp: all four energies, epsilon, volume and the eleven metrics.

    grasp_or_closed : a ``graspsim.Grasp`` (closed first with ``graspsim.close_grasp(grasp,
        config)``, exactly as a shake trial closes it) or a ``ClosedGrasp``.
    config : ShakeConfig for closing a Grasp (default ``ShakeConfig()``).
    Returns a GraspScore. Raises GraspNotClosedError when the hand cannot be closed on the
    grasp, GraspError / UnknownObjectError for a grasp that cannot be run.
    """
    from graspsim.sim import ClosedGrasp, Grasp, close_grasp

    if isinstance(grasp_or_closed, ClosedGrasp):
        return score_closed(grasp_or_closed)
    if not isinstance(grasp_or_closed, Grasp):
        raise ScoringError(f"score() takes a Grasp or a ClosedGrasp, got "
                           f"{type(grasp_or_closed).__name__}")
    closed = close_grasp(grasp_or_closed, config)
    if closed is None:
        label = f" {grasp_or_closed.name!r}" if grasp_or_closed.name else ""
        raise GraspNotClosedError(
            f"grasp{label} of {grasp_or_closed.object} could not be closed: the hand starts in "
            "collision with the object or the table, or the closing was unstable; move the palm "
            "back along its -z (away from the object) or open the preshape")
    return score_closed(closed)
