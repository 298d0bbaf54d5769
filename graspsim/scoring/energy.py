"""GraspIt!'s planner energies, computed from arrays of contact distances and normals.

Lower is better. The four energies, by the names of ``graspsim.schema.ENERGY_NAMES``, are those of
GraspIt!'s ``src/EGPlanner/energy/`` (graspit-simulator/graspit): ``contactEnergy.cpp``
(``ContactEnergy::energy``), ``potentialQualityEnergy.cpp`` (with its
``potentialQualityScalingFunction``), ``guidedPotentialQualityEnergy.cpp`` and
``autoGraspQualityEnergy.cpp``:

``contact``
    ``mean_i [dist_i + 50 * (1 - cos theta_i)]`` in millimetres, over the virtual contacts.
``potential_quality``
    ``-epsilon`` of the 3-D (force-only) L1 wrench space of the virtual contacts' friction cones,
    each scaled by ``sf(dist, theta)``; ``+1`` without force closure or with fewer than 3 contacts
    whose ``sf > 0.25``.
``guided_potential_quality``
    ``potential_quality`` where it is negative (force closure), else ``contact``.
``autograsp_quality``
    ``-(30 * volume + 100 * max(epsilon, 0))`` of the 6-D L1 wrench space of the *real* contacts
    after the hand has closed.

Units: graspsim is SI. Every input here is in metres; the two formulas that GraspIt! writes in
millimetres (the contact energy and the scale factor) convert at this boundary only, so the
energies take GraspIt!'s values (a contact 10 mm off the surface, aligned, scores 10).

Geometry of a virtual contact (GraspIt!'s VirtualContact): a point on a hand link with an
outward unit normal ``n`` (away from the hand, toward the object) and friction ``mu``;
``d`` = vector from the contact to the closest point of the object's surface,
``dist = |d|``, ``cos theta = n . d / |d|``. The functions take ``dist`` and the unit direction
``d / |d|`` separately so that a touching contact (``dist = 0``) still has a direction: use
``contact_offsets`` to get both from closest points.

Every function broadcasts over leading "state" axes: contacts are ``(..., k)`` (for example
``(n, 19)`` for n hand states of GraspIt!'s 19 Barrett contacts) and the energy is ``(...)``.
The contact energy is fully vectorised; the potential-quality energy needs one qhull call per
state that has at least three counting contacts, so it loops over those states only.
Batched scoring of hand states (the virtual contacts' kinematics, the distance query, then
``contact_energy``, ``potential_quality_energy`` or ``guided_potential_quality_energy`` on
``(n, k)`` arrays) is ``graspsim.scoring.batch.batch_energies``.
"""

from __future__ import annotations

import numpy as np

from graspsim.schema import ENERGY_NAMES
from graspsim.scoring.quality import (
    WrenchSpaceQuality,
    friction_cone,
    grasp_quality,
    l1_wrench_space,
    wrench_space_quality,
)

#: GraspIt!'s energies are written in millimetres; graspsim's inputs are metres.
MM_PER_M = 1000.0
#: Contact energy: millimetres charged per unit of (1 - cos theta) ("d * 100 / 2").
NORMAL_MISALIGNMENT_MM = 50.0
#: Potential quality: contacts farther than this (mm) or with cos theta below the threshold
#: get no friction cone.
PQ_MAX_DISTANCE_MM = 50.0
PQ_MIN_COS_THETA = 0.7
#: A contact "counts" toward the three needed for a hull when its scale factor exceeds this.
PQ_COUNT_THRESHOLD = 0.25
PQ_MIN_CONTACTS = 3
#: Potential-quality energy without force closure (GraspIt! returns -gq with gq = -1).
PQ_NO_FORCE_CLOSURE = 1.0
#: Autograsp quality weights: E = -(30 * volume + 100 * max(epsilon, 0)).
AUTOGRASP_VOLUME_WEIGHT = 30.0
AUTOGRASP_EPSILON_WEIGHT = 100.0


def contact_offsets(
    points: np.ndarray,
    closest_points: np.ndarray,
    object_normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Distance and unit direction from each contact to its closest point on the object.

    Where a contact touches the surface (distance below 1e-9 m) the direction ``d / |d|`` is
    undefined; its limit from outside is the object's inward normal, so ``-object_normals`` is
    used when given. Without ``object_normals`` a touching contact's direction is unknown and is
    returned as the zero vector, so it scores ``cos theta = 0`` (charged as perpendicular: 50 in
    the contact energy, no cone in the potential quality); pass ``object_normals`` whenever
    contacts can touch.

    points : (..., k, 3) float, metres, contact points.
    closest_points : (..., k, 3) float, metres, closest points of the object's surface.
    object_normals : (..., k, 3) float, outward unit surface normals at ``closest_points``.
    Returns distances (..., k) float, metres, and directions (..., k, 3) float, unit or zero.
    """
    d = np.asarray(closest_points, dtype=float) - np.asarray(points, dtype=float)
    dist = np.linalg.norm(d, axis=-1)
    touching = dist < 1e-9
    directions = d / np.where(touching, 1.0, dist)[..., None]
    if np.any(touching):
        if object_normals is None:
            directions[touching] = 0.0
        else:
            inward = -np.broadcast_to(np.asarray(object_normals, dtype=float), d.shape)
            inward_t = inward[touching]
            directions[touching] = inward_t / np.linalg.norm(inward_t, axis=-1, keepdims=True)
    return dist, directions


def _cos_theta(directions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", np.asarray(directions, float), np.asarray(normals, float))


def contact_energy_terms(
    distances: np.ndarray, directions: np.ndarray, normals: np.ndarray
) -> np.ndarray:
    """Each virtual contact's term ``dist_mm + 50 * (1 - cos theta)`` of the contact energy.

    distances : (..., k) float, metres, >= 0.
    directions : (..., k, 3) float, unit vectors from contact toward the closest surface point.
    normals : (..., k, 3) float, unit outward contact normals.
    Returns (..., k) float, millimetres, in ``[dist_mm, dist_mm + 100]``.
    """
    cos_theta = _cos_theta(directions, normals)
    return np.asarray(distances, float) * MM_PER_M + NORMAL_MISALIGNMENT_MM * (1.0 - cos_theta)


def contact_energy(
    distances: np.ndarray, directions: np.ndarray, normals: np.ndarray
) -> np.ndarray:
    """GraspIt!'s "Hand Contacts" energy: the mean over contacts of the per-contact terms.

    ``E = mean_i [dist_i(mm) + 50 * (1 - n_i . d_i / |d_i|)]``. Range ``[0, inf)``, 0 when every
    contact touches with its normal aligned; a contact 10 mm away and aligned adds 10, a touching
    contact with a perpendicular normal adds 50. Vectorised over all leading axes. Inputs are
    not validated (this is the hot path): finite inputs with unit vectors give finite energies;
    zero contacts (k = 0) raise ValueError, as the mean is undefined.

    distances : (..., k) float, metres, >= 0.
    directions : (..., k, 3) float, unit vectors from contact toward the closest surface point.
    normals : (..., k, 3) float, unit outward contact normals.
    Returns (...) float, millimetres (a Python float for a single state).
    """
    dist = np.asarray(distances, dtype=float)
    k = dist.shape[-1]
    if k == 0:
        raise ValueError("the contact energy needs at least one virtual contact")
    cos_sum = np.einsum("...ki,...ki->...", np.asarray(directions, float),
                        np.asarray(normals, float))
    energy = dist.mean(axis=-1) * MM_PER_M + NORMAL_MISALIGNMENT_MM * (1.0 - cos_sum / k)
    return energy if np.ndim(energy) else float(energy)


def potential_quality_scale(distances: np.ndarray, cos_theta: np.ndarray) -> np.ndarray:
    """GraspIt!'s friction-cone scale factor ``sf(dist, theta)``.

    ``sf = 0`` if ``cos theta < 0.7`` or ``dist > 50 mm``, else ``cos(3.14 * dist_mm / 50) + 1``:
    2 at contact, about 1.0008 at 25 mm, about 1.3e-6 at 50 mm (3.14, not pi, as in GraspIt!).
    A contact counts toward force closure when ``sf > 0.25`` (dist below about 38.5 mm).

    distances : (...) float, metres, >= 0.
    cos_theta : (...) float, dimensionless.
    Returns (...) float, dimensionless, in [0, 2].
    """
    dist_mm = np.asarray(distances, dtype=float) * MM_PER_M
    sf = np.cos(3.14 * dist_mm / PQ_MAX_DISTANCE_MM) + 1.0
    off = (np.asarray(cos_theta, float) < PQ_MIN_COS_THETA) | (dist_mm > PQ_MAX_DISTANCE_MM)
    return np.where(off, 0.0, sf)


def _potential_quality_one(cones: np.ndarray, sf: np.ndarray) -> float:
    """E_pq of one state with >= 3 counting contacts: its unit cones (k, e, 3), scales (k,)."""
    # GraspIt! builds the hull over every contact's scaled cone; a contact with sf = 0 adds only
    # the origin, which cannot change an interior origin's epsilon, so it is dropped.
    live = sf > 0.0
    generators = l1_wrench_space(cones[live] * sf[live, None, None])
    quality = wrench_space_quality(generators)
    return -quality.gws_epsilon if quality.force_closure else PQ_NO_FORCE_CLOSURE


def potential_quality_energy(
    distances: np.ndarray,
    directions: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
) -> np.ndarray:
    """GraspIt!'s potential-quality energy: ``-epsilon`` of distance-scaled friction cones.

    Each virtual contact's 8-edge friction cone (around its outward normal, the direction it
    would push) is scaled by ``potential_quality_scale``; with at least 3 contacts of
    ``sf > 0.25`` the 3-D force-only L1 wrench space is built and ``E = -epsilon`` when the
    origin is strictly inside it, else ``E = +1`` (also with fewer than 3 counting contacts).
    Range: ``[-2 sqrt(1 + mu_max^2), 0)`` with force closure, or exactly ``+1``.

    Cost: states with fewer than 3 counting contacts cost no hull; the others one 3-D qhull
    each (about 0.35 ms for 19 counting contacts on one core), so this loops over states.

    distances : (..., k) float, metres, >= 0.
    directions : (..., k, 3) float, unit vectors from contact toward the closest surface point.
    normals : (..., k, 3) float, unit outward contact normals.
    mu : float, (k,) or (..., k) float, friction coefficient of each contact.
    Returns (...) float, dimensionless (a Python float for a single state).
    """
    dist = np.asarray(distances, dtype=float)
    n = np.asarray(normals, dtype=float)
    sf = potential_quality_scale(dist, _cos_theta(directions, n))
    mu_b = np.broadcast_to(np.asarray(mu, dtype=float), dist.shape)
    batch = dist.shape[:-1]
    k = dist.shape[-1]
    states = int(np.prod(batch, dtype=int))
    sf_f, n_f, mu_f = sf.reshape(states, k), n.reshape(states, k, 3), mu_b.reshape(states, k)
    energy = np.full(sf_f.shape[0], PQ_NO_FORCE_CLOSURE)
    candidates = np.flatnonzero(np.count_nonzero(sf_f > PQ_COUNT_THRESHOLD, axis=1)
                                >= PQ_MIN_CONTACTS)
    if candidates.size:
        cones = friction_cone(n_f[candidates], mu_f[candidates])  # (c, k, 8, 3), one call
        for cone, i in zip(cones, candidates, strict=True):
            energy[i] = _potential_quality_one(cone, sf_f[i])
    energy = energy.reshape(batch)
    return energy if batch else float(energy)


def guided_potential_quality_energy(
    distances: np.ndarray,
    directions: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
) -> np.ndarray:
    """GraspIt!'s "Contacts AND Quality" energy: ``E_pq`` if ``E_pq < 0``, else ``E_contact``.

    Range: ``[-2 sqrt(1 + mu_max^2), 0)`` (force closure) or ``[0, inf)`` millimetres (contact
    energy). Arguments as ``potential_quality_energy``; returns (...) float.
    """
    e_pq = np.asarray(potential_quality_energy(distances, directions, normals, mu))
    e_contact = np.asarray(contact_energy(distances, directions, normals))
    energy = np.where(e_pq < 0.0, e_pq, e_contact)
    return energy if np.ndim(energy) else float(energy)


def autograsp_quality_energy(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    center_of_mass: np.ndarray,
    r_max: float,
) -> float:
    """GraspIt!'s autograsp-quality energy of the real contacts of a closed hand.

    ``E = -(30 * volume + 100 * max(epsilon, 0))`` on the 6-D L1 wrench space (torque scaled by
    ``r_max``). Without force closure epsilon = -1 and volume = 0 (graspsim's convention), so
    ``E = 0``; with it ``E < 0``. Range ``(-inf, 0]``: three contacts 120 degrees apart on a
    sphere's equator with mu = 0.5 give -29.96; contacts at the six face centres of a cube with
    mu = 1 (r_max = half the diagonal) give -108.4.

    points : (k, 3) float, metres, real contact points on the object (k may be 0).
    normals : (k, 3) float, inward object normals at the contacts (the push directions).
    mu : float or (k,) float, friction coefficients.
    center_of_mass : (3,) float, metres.
    r_max : float, metres, largest centre-of-mass-to-vertex distance of the object.
    Returns float, dimensionless.
    """
    return autograsp_energy_of(grasp_quality(points, normals, mu, center_of_mass, r_max))


def autograsp_energy_of(quality: WrenchSpaceQuality) -> float:
    """The autograsp-quality energy of a wrench space already measured (``grasp_quality`` of the
    real contacts): ``-(30 * volume + 100 * max(epsilon, 0))``."""
    return -(AUTOGRASP_VOLUME_WEIGHT * quality.volume
             + AUTOGRASP_EPSILON_WEIGHT * max(quality.gws_epsilon, 0.0))


def grasp_energies(
    distances: np.ndarray,
    directions: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    contact_points: np.ndarray,
    contact_normals: np.ndarray,
    contact_mu: float | np.ndarray,
    center_of_mass: np.ndarray,
    r_max: float,
    contact_quality: WrenchSpaceQuality | None = None,
) -> dict[str, float]:
    """All four energies of one grasp, keyed by ``graspsim.schema.ENERGY_NAMES``.

    distances, directions, normals, mu : the virtual contacts of the hand in its pre-grasp
        pose, shapes (k,), (k, 3), (k, 3), scalar or (k,); see ``contact_energy``.
    contact_points, contact_normals, contact_mu : the real contacts after closing, shapes
        (c, 3) metres, (c, 3) inward normals, scalar or (c,); see ``autograsp_quality_energy``.
    center_of_mass : (3,) float, metres. r_max : float, metres.
    contact_quality : the real contacts' ``grasp_quality`` when the caller has it (the 6-D hull
        is most of a grasp's scoring time; scoring needs its epsilon and volume too).
    Returns dict name -> float.
    """
    e_contact = contact_energy(distances, directions, normals)
    e_pq = potential_quality_energy(distances, directions, normals, mu)
    values = {
        "contact": float(e_contact),
        "potential_quality": float(e_pq),
        "guided_potential_quality": float(e_pq if e_pq < 0.0 else e_contact),
        "autograsp_quality": autograsp_quality_energy(
            contact_points, contact_normals, contact_mu, center_of_mass, r_max
        ) if contact_quality is None else autograsp_energy_of(contact_quality),
    }
    return {name: values[name] for name in ENERGY_NAMES}
