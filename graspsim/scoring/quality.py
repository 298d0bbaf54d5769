"""Friction cones, grasp wrench spaces (GWS) and their Ferrari-Canny epsilon and volume.

Pure numerics (numpy + scipy's qhull), no MuJoCo: everything here works on arrays of contact
points and normals, so both the simulator's real contacts and GraspIt!-style virtual contacts can
be scored. The facts reproduced are those of GraspIt!'s source (graspit-simulator/graspit):

- a point contact's friction cone is approximated by 8 edges
  ``f_k = n + mu * (cos(2 pi k / 8) t1 + sin(2 pi k / 8) t2)`` with unit normal force
  (``src/contact/pointContact.cpp``, ``PointContact::setUpFrictionEdges``);
- an edge's torque is ``(r x f_k) / r_max``, ``r`` = contact point - object centre of mass and
  ``r_max`` = the largest distance from the centre of mass to a vertex of the object, so wrenches
  are dimensionless (``src/contact/contact.cpp``, ``Contact::wrenchFromFrictionEdge``);
- the L1 GWS is the convex hull of the union of all edge wrenches (total normal force <= 1), the
  L-infinity GWS the hull of the Minkowski sum of each contact's ``{0} u edges`` (each normal
  force <= 1; GraspIt!'s ``minkowskiSum`` includes the "no contribution" term) (``src/gws.cpp``,
  ``L1GWS::build`` and ``LInfGWS::build``);
- epsilon is the distance from the origin to the nearest facet of the hull
  (``src/quality/qualEpsilon.cpp``, ``QualEpsilon::evaluate``).

Conventions (graspsim's, where GraspIt! is silent or differs):

- ``normals`` are the directions along which the hand pushes on the object: for real contacts the
  object's *inward* surface normal at the contact, for virtual contacts their outward normal
  (pointing away from the hand toward the object). They need not be unit length; they are
  normalised here. A zero-length normal is a caller bug and raises ``ValueError``.
- No force closure -- the origin not strictly inside the hull (distance <= ``FORCE_CLOSURE_TOL``
  times the wrench scale), fewer than ``dim + 1`` wrenches, a hull of lower dimension (collinear,
  coplanar, duplicate contacts), or any qhull failure -- gives ``gws_epsilon = -1`` and
  ``volume = 0``. (GraspIt! keeps the hull volume of a non-force-closure grasp; graspsim reports 0
  so that "volume" always means "volume of a grasp that holds".) No qhull error escapes.
- qhull runs with joggle (``QJ``), graspsim's choice; joggle is deterministic. (GraspIt!'s
  ``GWS::buildHyperplanesFromWrenches`` in ``src/gws.cpp`` passes ``Qx C-0.0001`` instead.)
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

#: Edges of the polyhedral friction cone of a point contact (GraspIt!'s point-contact preset).
FRICTION_CONE_EDGES = 8

#: Relative tolerance (times the largest wrench norm) below which the origin counts as on or
#: outside the hull: qhull's joggle moves facets by far less than this.
FORCE_CLOSURE_TOL = 1e-9

#: epsilon of a grasp without force closure (GraspIt!'s convention).
NO_FORCE_CLOSURE_EPSILON = -1.0

Norm = Literal["L1", "Linf"]


class WrenchSpaceQuality(NamedTuple):
    """Ferrari-Canny quality of one grasp wrench space.

    gws_epsilon : float, dimensionless, the raw Ferrari-Canny epsilon: radius of the largest
        origin-centred ball inside the GWS; ``-1`` without force closure. (The thesis' metric
        ``epsilon`` is ``max(gws_epsilon, 0)``, ``graspsim.scoring.metrics.epsilon_metric``.)
    volume : float, dimensionless. Hull volume (3-D or 6-D); ``0`` without force closure.
    """

    gws_epsilon: float
    volume: float

    @property
    def force_closure(self) -> bool:
        """True when the origin is strictly inside the grasp wrench space."""
        return self.gws_epsilon > 0.0


NO_FORCE_CLOSURE = WrenchSpaceQuality(NO_FORCE_CLOSURE_EPSILON, 0.0)


def _unit(vectors: np.ndarray, what: str) -> np.ndarray:
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    if np.any(norms <= 1e-12) or not np.all(np.isfinite(norms)):
        raise ValueError(f"{what} must be finite and non-zero; got a zero or non-finite vector")
    return vectors / norms


def tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal tangent basis ``(t1, t2)`` of each unit normal, as GraspIt! builds it.

    ``t1 = normalise(y x n)``, ``t2 = n x t1`` (VirtualContact::computeWrenches); where ``n`` is
    (anti)parallel to the y axis, ``t1 = normalise(x x n)`` instead.

    normals : (..., 3) float, unit vectors.
    Returns t1, t2 : (..., 3) float, unit vectors, with (t1, t2, n) right-handed.
    """
    n = np.asarray(normals, dtype=float)
    t1 = np.cross(np.array([0.0, 1.0, 0.0]), n)
    near_y = np.linalg.norm(t1, axis=-1) < 1e-6
    if np.any(near_y):
        t1[near_y] = np.cross(np.array([1.0, 0.0, 0.0]), n[near_y])
    t1 = t1 / np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(n, t1)
    return t1, t2


def friction_cone(
    normals: np.ndarray, mu: float | np.ndarray, n_edges: int = FRICTION_CONE_EDGES
) -> np.ndarray:
    """Edge forces of each contact's linearised Coulomb friction cone.

    ``f_k = n + mu * (cos(2 pi k / n_edges) t1 + sin(2 pi k / n_edges) t2)``: unit normal force,
    not renormalised (GraspIt!'s convention), so ``|f_k| = sqrt(1 + mu^2)``. Broadcasts over
    leading axes (for example (n, k, 3) normals of n hand states).

    normals : (..., 3) float, push directions (normalised here).
    mu : float or (...) float, dimensionless Coulomb friction coefficients, >= 0.
    n_edges : int, edges per cone.
    Returns (..., n_edges, 3) float, dimensionless (per unit normal force).
    """
    n = _unit(np.asarray(normals, dtype=float), "contact normals")
    mu = np.broadcast_to(np.asarray(mu, dtype=float), n.shape[:-1])
    if np.any(mu < 0) or not np.all(np.isfinite(mu)):
        raise ValueError("friction coefficients must be finite and >= 0")
    t1, t2 = tangent_basis(n)
    angles = 2.0 * np.pi * np.arange(n_edges) / n_edges
    tangential = (
        np.cos(angles)[:, None] * t1[..., None, :] + np.sin(angles)[:, None] * t2[..., None, :]
    )
    return n[..., None, :] + mu[..., None, None] * tangential


def max_radius(vertices: np.ndarray, center_of_mass: np.ndarray) -> float:
    """GraspIt!'s torque scale ``r_max``: the largest distance from the centre of mass to a vertex.

    vertices : (v, 3) float, metres, the object's mesh vertices.
    center_of_mass : (3,) float, metres.
    Returns float, metres.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    return float(np.max(np.linalg.norm(v - np.asarray(center_of_mass, dtype=float), axis=1)))


def contact_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    center_of_mass: np.ndarray | None = None,
    r_max: float | None = None,
    *,
    force_only: bool = False,
    scale: np.ndarray | None = None,
    n_edges: int = FRICTION_CONE_EDGES,
) -> np.ndarray:
    """Per-contact edge wrenches ``(f_k, (r x f_k) / r_max)``, optionally scaled per contact.

    points : (k, 3) float, metres, contact points (ignored when ``force_only``).
    normals : (k, 3) float, push directions (inward object normals for real contacts).
    mu : float or (k,) float, friction coefficients.
    center_of_mass : (3,) float, metres; required unless ``force_only``.
    r_max : float, metres, > 0; required unless ``force_only``.
    force_only : bool, keep only (fx, fy, fz) -- GraspIt!'s 3-D potential-quality GWS.
    scale : (k,) float, dimensionless, multiplies every wrench of a contact (GraspIt!'s
        ``scaleWrenches``, used by the potential-quality energy); ``None`` = 1.
    Returns (k, n_edges, 6) or (k, n_edges, 3) float, dimensionless.
    """
    forces = friction_cone(np.asarray(normals, dtype=float).reshape(-1, 3), mu, n_edges)
    if force_only:
        wrenches = forces
    else:
        if center_of_mass is None or r_max is None:
            raise ValueError("a 6-D wrench space needs center_of_mass and r_max")
        if not (np.isfinite(r_max) and r_max > 0):
            raise ValueError(f"r_max must be a positive length in metres, got {r_max!r}")
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if p.shape[0] != forces.shape[0]:
            raise ValueError(f"{p.shape[0]} contact points but {forces.shape[0]} normals")
        r = p - np.asarray(center_of_mass, dtype=float).reshape(3)
        torques = np.cross(r[:, None, :], forces) / float(r_max)
        wrenches = np.concatenate([forces, torques], axis=-1)
    if scale is not None:
        s = np.broadcast_to(np.asarray(scale, dtype=float), (forces.shape[0],))
        wrenches = wrenches * s[:, None, None]
    return wrenches


def l1_wrench_space(wrenches: np.ndarray) -> np.ndarray:
    """Generators of the L1 GWS: the union of all contacts' edge wrenches.

    wrenches : (k, e, d) float, dimensionless, per-contact edge wrenches.
    Returns (k * e, d) float, dimensionless; the GWS is their convex hull.
    """
    w = np.asarray(wrenches, dtype=float)
    return w.reshape(-1, w.shape[-1])


def _hull_vertices(points: np.ndarray) -> np.ndarray:
    """The vertices of ``conv(points)``, found in the points' own affine span.

    Wrenches of one contact, or of contacts sharing a line, span fewer than d dimensions; the
    hull is then taken in that subspace so that a flat Minkowski sum stays small.
    """
    mean = points.mean(axis=0)
    _, singular, vt = np.linalg.svd(points - mean, full_matrices=False)
    scale = max(float(singular[0]), 1e-300)
    rank = int(np.count_nonzero(singular > FORCE_CLOSURE_TOL * scale))
    if rank == 0:
        return points[:1]
    coords = (points - mean) @ vt[:rank].T
    if rank == 1:
        return points[[int(np.argmin(coords[:, 0])), int(np.argmax(coords[:, 0]))]]
    try:
        return points[ConvexHull(coords, qhull_options="QJ").vertices]
    except (QhullError, ValueError):
        return np.unique(np.round(points, 12), axis=0)


#: Largest intermediate Minkowski sum (points) that ``linf_wrench_space`` will hull.
LINF_MAX_POINTS = 40_000


def linf_wrench_space(wrenches: np.ndarray) -> np.ndarray:
    """Generators of the L-infinity GWS: Minkowski sum of each contact's ``{0} u edges``.

    Computed incrementally, keeping only hull vertices after each contact, instead of
    GraspIt!'s full ``(e + 1)^k`` enumeration; the hull is the same. The vertex count still grows
    fast in 6-D (3 contacts: ~600 vertices, 1 s; 4 contacts: ~3000, 15 s on one core), so the
    6-D L-infinity space is for a few contacts only; 3-D (force-only) stays cheap (19 contacts:
    0.2 s). The energies use L1.

    wrenches : (k, e, d) float, dimensionless, per-contact edge wrenches.
    Returns (m, d) float, dimensionless; the GWS is their convex hull (``m = 0`` when k = 0).
    Raises ValueError when an intermediate sum exceeds ``LINF_MAX_POINTS`` points (use L1).
    """
    w = np.asarray(wrenches, dtype=float)
    k, e, d = w.shape
    if k == 0:
        return np.zeros((0, d))
    total = np.zeros((1, d))
    for contact in w:
        if total.shape[0] * (e + 1) > LINF_MAX_POINTS:
            raise ValueError(
                f"the L-infinity wrench space of {k} contacts is too large to hull "
                f"(over {LINF_MAX_POINTS} points); use norm='L1' or force_only=True"
            )
        generators = np.vstack([np.zeros((1, d)), contact])
        total = (total[:, None, :] + generators[None, :, :]).reshape(-1, d)
        total = _hull_vertices(total)
    return total


def wrench_space_quality(generators: np.ndarray) -> WrenchSpaceQuality:
    """Ferrari-Canny epsilon and hull volume of ``conv(generators)``, through qhull (QJ).

    epsilon = min over facets of the origin's distance to the facet, when the origin is strictly
    inside; otherwise ``NO_FORCE_CLOSURE`` (-1, 0). Degenerate sets (fewer than d + 1 points,
    all points in a lower-dimensional affine subspace, all on one side of a plane through the
    origin) are recognised before qhull is called; any remaining qhull failure also gives
    ``NO_FORCE_CLOSURE``.

    generators : (m, d) float, dimensionless, d >= 2.
    Returns WrenchSpaceQuality(gws_epsilon, volume).
    """
    w = np.asarray(generators, dtype=float)
    if w.ndim != 2 or w.shape[1] < 2:
        raise ValueError(f"generators must be (m, d) with d >= 2, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("wrenches must be finite")
    m, d = w.shape
    if m < d + 1:
        return NO_FORCE_CLOSURE
    wrench_scale = float(np.max(np.linalg.norm(w, axis=1)))
    if wrench_scale <= 0.0:
        return NO_FORCE_CLOSURE
    mean = w.mean(axis=0)
    # All generators strictly on one side of a plane through the origin: origin outside.
    if np.linalg.norm(mean) > 0.0 and np.min(w @ mean) > 0.0:
        return NO_FORCE_CLOSURE
    singular = np.linalg.svd(w - mean, compute_uv=False)
    if singular[-1] <= FORCE_CLOSURE_TOL * max(singular[0], wrench_scale):
        return NO_FORCE_CLOSURE  # flat hull: collinear, coplanar or duplicate contacts
    try:
        hull = ConvexHull(w, qhull_options="QJ")
    except (QhullError, ValueError):
        return NO_FORCE_CLOSURE
    # qhull's facet equations: unit normal . x + offset <= 0 inside; origin's distance = -offset.
    gws_epsilon = float(-np.max(hull.equations[:, -1]))
    if not gws_epsilon > FORCE_CLOSURE_TOL * wrench_scale:
        return NO_FORCE_CLOSURE
    return WrenchSpaceQuality(gws_epsilon, float(hull.volume))


def grasp_wrench_space(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    center_of_mass: np.ndarray | None = None,
    r_max: float | None = None,
    *,
    norm: Norm = "L1",
    force_only: bool = False,
    scale: np.ndarray | None = None,
    n_edges: int = FRICTION_CONE_EDGES,
) -> np.ndarray:
    """The generators of a grasp's wrench space; its convex hull is the GWS.

    points : (k, 3) float, metres, contact points (unused when ``force_only``).
    normals : (k, 3) float, push directions (for real contacts: inward object normals).
    mu : float or (k,) float, friction coefficients.
    center_of_mass : (3,) float, metres (unused when ``force_only``).
    r_max : float, metres, the object's largest centre-of-mass-to-vertex distance.
    norm : "L1" (union of edge wrenches) or "Linf" (Minkowski sum).
    force_only : bool, 3-D (fx, fy, fz) instead of 6-D.
    scale : (k,) float, per-contact wrench scale (see ``contact_wrenches``).
    Returns (m, 6) or (m, 3) float, dimensionless; m = 0 for k = 0 contacts.
    """
    d = 3 if force_only else 6
    if np.asarray(normals).size == 0:
        return np.zeros((0, d))
    w = contact_wrenches(
        points, normals, mu, center_of_mass, r_max,
        force_only=force_only, scale=scale, n_edges=n_edges,
    )
    if norm == "L1":
        return l1_wrench_space(w)
    if norm == "Linf":
        return linf_wrench_space(w)
    raise ValueError(f"norm must be 'L1' or 'Linf', got {norm!r}")


def grasp_quality(points: np.ndarray, normals: np.ndarray, mu: float | np.ndarray,
                  center_of_mass: np.ndarray | None = None, r_max: float | None = None,
                  **options) -> WrenchSpaceQuality:
    """Epsilon and volume of a grasp's wrench space (``grasp_wrench_space`` + qhull).

    Arguments as ``grasp_wrench_space``, its keyword-only ones (``norm``, ``force_only``,
    ``scale``, ``n_edges``) included. Returns WrenchSpaceQuality(gws_epsilon, volume):
    gws_epsilon in (0, max generator norm] with force closure, else -1; volume >= 0, 0 without
    force closure. Zero, one or two contacts, collinear or coplanar contacts, and duplicates give
    ``NO_FORCE_CLOSURE`` where they cannot hold, never an exception.
    """
    generators = grasp_wrench_space(points, normals, mu, center_of_mass, r_max, **options)
    if generators.shape[0] == 0:
        return NO_FORCE_CLOSURE
    return wrench_space_quality(generators)
