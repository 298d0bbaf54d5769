"""Batched energies of hand states: forward kinematics, distance queries, energies; no MuJoCo.

Given an object and n hand configurations -- palm poses in the object's frame and finger angles
-- this computes GraspIt!'s 19 virtual contacts with the numpy kinematics
(``graspsim.assets.kinematics.HandKinematics``), their distances and directions to the object's
surface (``graspsim.scoring.distance.SurfaceDistance``: the cached signed-distance grid, exact
mesh queries near the surface) and the energies of ``graspsim.scoring.energy``. No rollout, no
closing: the hand is scored where it is, as GraspIt!'s planner scores a search state.

The single-grasp scorer (``graspsim.scoring.score``) goes through the same two functions, so a
batched energy equals the single-grasp energy of the same configuration to the last bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspsim.assets.kinematics import HandKinematics
from graspsim.errors import GraspsimError
from graspsim.scoring.distance import SurfaceDistance, object_surface
from graspsim.scoring.energy import (
    contact_energy,
    guided_potential_quality_energy,
    potential_quality_energy,
)

#: Energies that need only the hand's virtual contacts (the fourth, ``autograsp_quality``,
#: needs the real contacts of a closed hand: see ``graspsim.score``).
BATCH_ENERGIES = ("contact", "potential_quality", "guided_potential_quality")
_ENERGY_FUNCTIONS = {
    "contact": lambda d, u, n, mu: contact_energy(d, u, n),
    "potential_quality": potential_quality_energy,
    "guided_potential_quality": guided_potential_quality_energy,
}
#: States per chunk: keeps the (chunk, 19, 3) temporaries in cache.
CHUNK_STATES = 4096


class ScoringError(GraspsimError, ValueError):
    """A scoring request that cannot be met: an unknown energy, bad shapes, an unclosable grasp."""


@dataclasses.dataclass(frozen=True)
class VirtualContactState:
    """GraspIt!'s 19 virtual contacts of n hand states and where they stand to the object.

    positions : (n, 19, 3) float, metres, object frame. normals : (n, 19, 3) float, unit,
    outward from the links. mu : (19,) float. distance : (n, 19) float, metres, unsigned.
    direction : (n, 19, 3) float, unit, toward the closest surface point (inward normal on or
    inside the surface). inside : (n, 19) bool.
    """

    positions: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    distance: np.ndarray
    direction: np.ndarray
    inside: np.ndarray


def _surface(obj) -> tuple[SurfaceDistance, object]:
    if isinstance(obj, SurfaceDistance):
        return obj, None
    if isinstance(obj, str):
        from graspsim.assets.objects import load

        obj = load(obj)
    return object_surface(obj), obj


def _configurations(poses, spread, proximal, distal):
    poses = np.asarray(poses, dtype=float)
    if poses.shape[-2:] != (4, 4):
        raise ScoringError(f"poses must be (n, 4, 4) palm poses, got shape {poses.shape}")
    poses = poses.reshape(-1, 4, 4)
    n = len(poses)
    try:
        spread = np.broadcast_to(np.asarray(spread, dtype=float).reshape(-1), (n,))
        proximal = np.broadcast_to(np.asarray(proximal, dtype=float).reshape(-1, 3), (n, 3))
        distal = np.broadcast_to(np.asarray(distal, dtype=float).reshape(-1, 3), (n, 3))
    except ValueError as exc:
        raise ScoringError(
            f"{n} poses need spread (n,) or scalar, proximal and distal (n, 3) or (3,): {exc}"
        ) from exc
    for name, arr in (("poses", poses), ("spread", spread), ("proximal", proximal),
                      ("distal", distal)):
        if not np.all(np.isfinite(arr)):
            raise ScoringError(f"{name} must be finite")
    return poses, spread, proximal, distal


def virtual_contact_state(obj, poses, spread, proximal, distal,
                          kinematics: HandKinematics | None = None) -> VirtualContactState:
    """The virtual contacts of n hand states and their offsets to the object's surface.

    obj : ObjectModel, object name, or a SurfaceDistance (its mesh's frame is the object frame).
    poses : (n, 4, 4) or (4, 4) float, metres, palm frames in the object frame.
    spread : (n,) or scalar float, rad. proximal, distal : (n, 3) or (3,) float, rad.
    kinematics : the hand's HandKinematics (default: ``HandKinematics.default()``).
    Returns a VirtualContactState with n states.
    """
    surface, _ = _surface(obj)
    poses, spread, proximal, distal = _configurations(poses, spread, proximal, distal)
    kin = kinematics or HandKinematics.default()
    vc = kin.virtual_contacts(poses, spread, proximal, distal)
    q = surface.query(vc.positions)
    return VirtualContactState(vc.positions, vc.normals, vc.mu, q.distance, q.direction,
                               q.inside)


def batch_energies(obj, poses, spread, proximal, distal, kind: str = "contact",
                   kinematics: HandKinematics | None = None) -> np.ndarray:
    """One GraspIt! energy of each of n hand states, without rollouts.

    obj : ObjectModel, object name, or SurfaceDistance.
    poses : (n, 4, 4) float, metres, palm frames in the object frame.
    spread : (n,) or scalar float, rad. proximal, distal : (n, 3) or (3,) float, rad.
    kind : "contact" (mm, >= 0), "potential_quality" (-epsilon or +1) or
        "guided_potential_quality"; see ``graspsim.scoring.energy``.
    Returns (n,) float. The contact energy runs at tens of thousands of states per second on one
    core (``experiments/benchmarks/energy.py``); the potential-quality energies add one qhull per
    state with at least three contacts within about 38 mm.
    """
    if kind not in _ENERGY_FUNCTIONS:
        hint = (" (it needs the real contacts of a closed hand: use graspsim.score)"
                if kind == "autograsp_quality" else "")
        raise ScoringError(f"unknown batched energy {kind!r}{hint}: choose one of "
                           f"{', '.join(BATCH_ENERGIES)}")
    surface, _ = _surface(obj)
    poses, spread, proximal, distal = _configurations(poses, spread, proximal, distal)
    energy = _ENERGY_FUNCTIONS[kind]
    out = np.empty(len(poses))
    for start in range(0, len(poses), CHUNK_STATES):
        sl = slice(start, start + CHUNK_STATES)
        state = virtual_contact_state(surface, poses[sl], spread[sl], proximal[sl], distal[sl],
                                      kinematics)
        out[sl] = energy(state.distance, state.direction, state.normals, state.mu)
    return out


def sample_hand_states(obj, n: int, seed: int | np.random.Generator = 0,
                       max_gap: float = 0.060, max_tilt_deg: float = 30.0) -> dict:
    """Random hand states around an object, for property tests and benchmarks (not a planner).

    Each palm faces a random surface point (area-uniform): its approach axis (+z) is the inward
    surface normal tilted by up to ``max_tilt_deg``, its origin ``gap`` ~ U(0, max_gap) metres
    out along the outward normal, its roll about the approach uniform. Joint angles are uniform
    in their ranges (spread 0..pi, proximal 0..2.44, distal 0..0.84 rad), so fingers may pass
    through the object, as in GraspIt!'s search.

    obj : ObjectModel or name. n : int. seed : int or Generator.
    Returns dict poses (n, 4, 4) float metres (object frame), spread (n,), proximal (n, 3),
    distal (n, 3) float rad.
    """
    import trimesh

    from graspsim.scoring.metrics import DISTAL_RANGE, PROXIMAL_RANGE, SPREAD_RANGE

    if isinstance(obj, str):
        from graspsim.assets.objects import load

        obj = load(obj)
    rng = np.random.default_rng(seed)
    mesh = obj.mesh
    points, faces = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(2**31)))
    outward = np.asarray(mesh.face_normals)[faces]
    # approach = -outward tilted by a random angle about a random perpendicular axis
    helper = np.where(np.abs(outward[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(outward, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(outward, t1)
    tilt = np.radians(max_tilt_deg) * np.sqrt(rng.random(n))
    az = 2.0 * np.pi * rng.random(n)
    side = np.cos(az)[:, None] * t1 + np.sin(az)[:, None] * t2
    z = -outward * np.cos(tilt)[:, None] + side * np.sin(tilt)[:, None]
    roll = 2.0 * np.pi * rng.random(n)
    x0 = np.cross(z, np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
    x0 /= np.linalg.norm(x0, axis=1, keepdims=True)
    y0 = np.cross(z, x0)
    x = np.cos(roll)[:, None] * x0 + np.sin(roll)[:, None] * y0
    y = np.cross(z, x)
    poses = np.zeros((n, 4, 4))
    poses[:, :3, 0], poses[:, :3, 1], poses[:, :3, 2] = x, y, z
    poses[:, :3, 3] = points + outward * (max_gap * rng.random(n))[:, None]
    poses[:, 3, 3] = 1.0

    def uniform(bounds, size):
        return bounds[0] + (bounds[1] - bounds[0]) * rng.random(size)

    return {"poses": poses, "spread": uniform(SPREAD_RANGE, n),
            "proximal": uniform(PROXIMAL_RANGE, (n, 3)), "distal": uniform(DISTAL_RANGE, (n, 3))}
