"""The thesis' eleven grasp metrics (Table 3.1), as formulas on points and angles.

Each function states the exact definition implemented and its range. The metrics are those of the
thesis' Table 3.1 (Unrath 2014, after Goins et al.), which draws on Balasubramanian et al.,
"Physical human interactive guidance: identifying grasping principles from human-planned grasps"
(IEEE T-RO 2012; skewness), Roa & Suarez, "Grasp quality measures: review and performance"
(Autonomous Robots 2015; grasp-polygon shape, posture) and Ferrari & Canny, "Planning optimal
grasps" (ICRA 1992) as GraspIt! implements it (the wrench-space metrics). Several original
formulas are not public: there the definition here is an operational one, chosen to match Table
3.1's stated range and direction (larger, smaller or mid-range better). Inputs are SI: metres and
radians. Notation:

- ``fingertips`` p1, p2, p3: the most distal contact of each finger (its fingertip position when
  the finger touches nothing), ``(..., 3, 3)`` metres, one row per finger;
- ``palm_centre`` p0 and ``approach`` (the palm normal), ``(..., 3)``;
- the object's centre of mass c, principal axes ``axes`` ``(..., 3, 3)`` with rows e1 (longest),
  e2, e3 (unit), and extents L1, L2, L3 (metres) along them;
- joint angles: spread (0..pi), proximal (3,) in 0..2.44, distal (3,) in 0..0.84 rad.

The geometric metrics broadcast over leading axes (so n grasps score in one call) and return a
Python float for a single grasp. Every metric is finite for every finite input: degenerate
triangles (coincident or collinear fingertips) have documented values, never NaN.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from graspsim.assets.barrett import DISTAL_LIMIT, PROXIMAL_LIMIT, SPREAD_LIMIT
from graspsim.schema import METRIC_NAMES

#: Joint ranges of the Barrett hand (radians): :mod:`graspsim.assets.barrett`'s limits.
SPREAD_RANGE, PROXIMAL_RANGE, DISTAL_RANGE = SPREAD_LIMIT, PROXIMAL_LIMIT, DISTAL_LIMIT

#: m^3 -> cm^3.
CM3_PER_M3 = 1e6
#: The thesis' largest grasp volume (Table 3.1), cm^3: a guide, not a clip.
GRASP_VOLUME_THESIS_MAX_CM3 = 669.0
#: Symmetry metrics saturate here (the thesis' range 0..0.5).
SYMMETRY_MAX = 0.5

# Twice the smallest triangle area (m^2) treated as a triangle: below it the fingertips are
# coincident or collinear to within about a micrometre.
_DEGENERATE_AREA2 = 1e-12


def _scalar(x: np.ndarray) -> np.ndarray | float:
    return x if np.ndim(x) else float(x)


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm <= 1e-12) or not np.all(np.isfinite(norm)):
        raise ValueError(f"{what} must be finite, non-zero vectors")
    return v / norm


def _fingertips(fingertips: np.ndarray) -> np.ndarray:
    p = np.asarray(fingertips, dtype=float)
    if p.shape[-2:] != (3, 3):
        raise ValueError(f"fingertips must be (..., 3, 3), got shape {p.shape}")
    return p


def equilateralness(fingertips: np.ndarray) -> np.ndarray | float:
    """Metric 1, contact point equilateralness (larger = better), range [0, 1].

    ``1 - sum_i |angle_i - 60 deg| / 240 deg`` over the interior angles of triangle p1 p2 p3
    (Roa & Suarez's grasp-polygon shape). 1 for an equilateral triangle, 0 for a collinear one
    (angles 0, 0, 180). Coincident fingertips (a triangle of twice-area below 1e-12 m^2, i.e.
    no triangle) give 0.

    fingertips : (..., 3, 3) float, metres.
    Returns (...) float, dimensionless.
    """
    p = _fingertips(fingertips)
    angles = np.empty(p.shape[:-1])
    for i in range(3):
        a = p[..., (i + 1) % 3, :] - p[..., i, :]
        b = p[..., (i + 2) % 3, :] - p[..., i, :]
        cross = np.linalg.norm(np.cross(a, b), axis=-1)
        dot = np.einsum("...i,...i->...", a, b)
        angles[..., i] = np.degrees(np.arctan2(cross, dot))  # 0 when a or b is 0
    area2 = np.linalg.norm(np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :]),
                           axis=-1)
    value = 1.0 - np.abs(angles - 60.0).sum(axis=-1) / 240.0
    value = np.where(area2 > _DEGENERATE_AREA2, np.clip(value, 0.0, 1.0), 0.0)
    return _scalar(value)


def grasp_volume(fingertips: np.ndarray, palm_centre: np.ndarray) -> np.ndarray | float:
    """Metric 2, grasp volume (larger = better), cm^3, range [0, inf); thesis maximum ~669.

    ``area(p1 p2 p3) * distance(p0, plane(p1 p2 p3))``: the triangular prism of the fingertips
    and the palm centre. Inputs in metres, result in cm^3 (x 1e6). Not clipped: a value above
    ``GRASP_VOLUME_THESIS_MAX_CM3`` (the thesis' largest, ~669 cm^3) is reported as computed, as
    a wide-open hand can exceed it. A degenerate triangle (collinear or coincident fingertips)
    gives 0.

    fingertips : (..., 3, 3) float, metres.
    palm_centre : (..., 3) float, metres.
    Returns (...) float, cm^3.
    """
    p = _fingertips(fingertips)
    p0 = np.asarray(palm_centre, dtype=float)
    normal = np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :])
    area2 = np.linalg.norm(normal, axis=-1)
    # area * height = (|N| / 2) * |N . (p0 - p1)| / |N| = |N . (p0 - p1)| / 2
    prism = 0.5 * np.abs(np.einsum("...i,...i->...", normal, p0 - p[..., 0, :]))
    value = np.where(area2 > _DEGENERATE_AREA2, prism * CM3_PER_M3, 0.0)
    return _scalar(value)


def _normalised_angles(q: np.ndarray, joint_range: tuple[float, float]) -> np.ndarray:
    lo, hi = joint_range
    if not hi > lo:
        raise ValueError(f"joint range must have max > min, got {joint_range}")
    return (np.clip(np.asarray(q, dtype=float), lo, hi) - lo) / (hi - lo)


def finger_extension(
    proximal: np.ndarray, proximal_range: tuple[float, float] = PROXIMAL_RANGE
) -> np.ndarray | float:
    """Metric 3, finger extension (smaller = better), range [0, 1].

    ``mean over the 3 fingers of (q_proximal - min) / (max - min)``: 0 with all fingers open,
    1 fully closed. Angles outside the joint range (soft-limit overshoot in simulation) are
    clipped to it first.

    proximal : (..., 3) float, radians, proximal ("inner") joint angles.
    proximal_range : (min, max) float, radians.
    Returns (...) float, dimensionless.
    """
    return _scalar(_normalised_angles(proximal, proximal_range).mean(axis=-1))


def finger_spread(
    spread: np.ndarray | float, spread_range: tuple[float, float] = SPREAD_RANGE
) -> np.ndarray | float:
    """Metric 4, finger spread (larger = better), range [0, 1].

    ``(spread - min) / (max - min)``, i.e. spread / pi for the Barrett's 0..pi, the angle
    clipped to its range.

    spread : (...) float, radians.
    Returns (...) float, dimensionless.
    """
    return _scalar(_normalised_angles(spread, spread_range))


def finger_limit(
    proximal: np.ndarray,
    distal: np.ndarray,
    proximal_range: tuple[float, float] = PROXIMAL_RANGE,
    distal_range: tuple[float, float] = DISTAL_RANGE,
) -> np.ndarray | float:
    """Metric 5, finger limit (mid-range = better), range [0, 1].

    ``1 - mean over the 6 finger joints of ((q - q_mid) / (q_max - q_mid))^2`` (Roa & Suarez's
    Q_D1 posture form): 1 with every joint mid-range, 0 with every joint at a limit. Angles are
    clipped to their ranges first.

    proximal : (..., 3) float, radians. distal : (..., 3) float, radians.
    Returns (...) float, dimensionless.
    """
    u = np.concatenate([
        _normalised_angles(proximal, proximal_range),
        _normalised_angles(distal, distal_range),
    ], axis=-1)
    return _scalar(1.0 - np.mean((2.0 * u - 1.0) ** 2, axis=-1))


def _grasp_offset(fingertips: np.ndarray, center_of_mass: np.ndarray) -> np.ndarray:
    return _fingertips(fingertips).mean(axis=-2) - np.asarray(center_of_mass, dtype=float)


def parallel_symmetry(
    fingertips: np.ndarray,
    center_of_mass: np.ndarray,
    axes: np.ndarray,
    extents: np.ndarray,
) -> np.ndarray | float:
    """Metric 6, parallel symmetry (smaller = better), range [0, 0.5].

    ``min(|(g - c) . e1| / L1, 0.5)`` with g the centroid of p1 p2 p3: the grasp centre's offset
    from the centre of mass along the principal axis, as a fraction of the object's length.
    0.5 (a grasp centre half an object-length from the centre of mass, at or past the end of
    an object whose centre of mass is mid-length) is the saturation value; an object of zero
    length L1 gives 0 when the offset is 0, else 0.5.

    fingertips : (..., 3, 3) float, metres. center_of_mass : (..., 3) float, metres.
    axes : (..., 3, 3) float, rows e1, e2, e3 (unit). extents : (..., 3) float, metres.
    Returns (...) float, dimensionless.
    """
    e1 = _unit(np.asarray(axes, dtype=float)[..., 0, :], "principal axis e1")
    length = np.asarray(extents, dtype=float)[..., 0]
    along = np.abs(np.einsum("...i,...i->...", _grasp_offset(fingertips, center_of_mass), e1))
    return _scalar(_saturating_ratio(along, length))


def _saturating_ratio(offset: np.ndarray, extent: np.ndarray) -> np.ndarray:
    safe = np.where(extent > 0.0, extent, 1.0)
    ratio = np.where(extent > 0.0, offset / safe, np.where(offset > 1e-12, np.inf, 0.0))
    return np.minimum(ratio, SYMMETRY_MAX)


def perpendicular_symmetry(
    fingertips: np.ndarray,
    center_of_mass: np.ndarray,
    axes: np.ndarray,
    extents: np.ndarray,
) -> np.ndarray | float:
    """Metric 7, perpendicular symmetry (smaller = better), range [0, 0.5].

    ``min(|v_perp| / W(u), 0.5)``: ``v_perp`` is the part of ``g - c`` perpendicular to e1 (g the
    centroid of p1 p2 p3), ``u = v_perp / |v_perp|``, and ``W(u) = L2 |u . e2| + L3 |u . e3|`` the
    width, along u, of the object's principal-axis bounding box. 0 when the grasp centre is on the
    principal axis through the centre of mass; saturates at 0.5 as parallel_symmetry does.

    Arguments as ``parallel_symmetry``. Returns (...) float, dimensionless.
    """
    a = np.asarray(axes, dtype=float)
    e1, e2, e3 = (_unit(a[..., i, :], f"principal axis e{i + 1}") for i in range(3))
    ext = np.asarray(extents, dtype=float)
    v = _grasp_offset(fingertips, center_of_mass)
    perp = v - np.einsum("...i,...i->...", v, e1)[..., None] * e1
    dist = np.linalg.norm(perp, axis=-1)
    u = perp / np.where(dist > 0.0, dist, 1.0)[..., None]
    width = (ext[..., 1] * np.abs(np.einsum("...i,...i->...", u, e2))
             + ext[..., 2] * np.abs(np.einsum("...i,...i->...", u, e3)))
    return _scalar(_saturating_ratio(dist, width))


def volume_enclosed(
    object_points: np.ndarray | Callable[[int, np.random.Generator], np.ndarray],
    hand_points: np.ndarray,
    *,
    n_samples: int = 4096,
    seed: int | np.random.Generator | None = None,
) -> float:
    """Metric 8, object volume enclosed (larger = better), range [0, 1].

    The fraction of the object's volume inside the convex hull of the hand's links in the grasp
    pose, estimated by Monte Carlo: the fraction of points sampled uniformly inside the object
    that lie in the hull (halfspace test on qhull's facets, 1e-12 m tolerance). The hull is
    ``conv(hand_points)``; the caller supplies the links' points (mesh vertices or hull
    vertices) in the world frame. A degenerate hand hull (fewer than 4 points, coplanar) encloses
    nothing: 0.

    object_points : (m, 3) float, metres, points uniform in the object's volume; or a sampler
        ``sampler(n_samples, rng) -> (n_samples, 3)`` called with ``n_samples`` and a generator
        from ``seed``.
    hand_points : (h, 3) float, metres, world frame.
    n_samples : int, used only with a sampler. seed : int or Generator, used only with a sampler.
    Returns float, dimensionless; its Monte-Carlo standard error is about sqrt(f (1 - f) / m).
    """
    if callable(object_points):
        object_points = object_points(n_samples, np.random.default_rng(seed))
    pts = np.asarray(object_points, dtype=float).reshape(-1, 3)
    if pts.shape[0] == 0:
        raise ValueError("volume_enclosed needs at least one object point")
    hand = np.asarray(hand_points, dtype=float).reshape(-1, 3)
    if hand.shape[0] < 4:
        return 0.0
    centred = hand - hand.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    if singular[-1] <= 1e-9 * max(singular[0], 1e-300):
        return 0.0
    try:
        hull = ConvexHull(hand)
    except (QhullError, ValueError):
        return 0.0
    signed = pts @ hull.equations[:, :3].T + hull.equations[:, 3]
    inside = np.all(signed <= 1e-12, axis=1)
    return float(np.count_nonzero(inside) / pts.shape[0])


def skewness(approach: np.ndarray, principal_axis: np.ndarray) -> np.ndarray | float:
    """Metric 9, skewness (mid-range = better per the thesis), degrees, range [0, 180].

    ``arccos(a . e1 / (|a| |e1|))`` in degrees, the angle between the hand's approach axis (palm
    normal, toward the object) and the object's principal axis e1, using the signed axes as
    given: 0 and 180 are both "aligned" and 90 is "across". The sign of e1 is the caller's (for
    example the mesh's principal-axis sign convention); flipping it maps s to 180 - s.
    Zero-length axes raise ValueError.

    approach : (..., 3) float, any length > 0. principal_axis : (..., 3) float, any length > 0.
    Returns (...) float, degrees.
    """
    a = _unit(approach, "approach axis")
    e1 = _unit(principal_axis, "principal axis")
    cos = np.clip(np.einsum("...i,...i->...", a, e1), -1.0, 1.0)
    return _scalar(np.degrees(np.arccos(cos)))


def epsilon_metric(gws_epsilon: np.ndarray | float) -> np.ndarray | float:
    """Metric 10, grasp wrench epsilon (larger = better), dimensionless, range [0, 1] in practice.

    ``max(gws_epsilon, 0)`` of the raw Ferrari-Canny L1 epsilon of the 6-D wrench space of the
    real contacts (torque scaled by r_max; ``graspsim.scoring.quality.grasp_quality``). No force
    closure (gws_epsilon = -1, including no contacts at all) exports as 0. The formal bound is the
    largest generator norm, sqrt(1 + mu^2) sqrt(1 + (|r| / r_max)^2); grasps seen with mu <= 1
    stay below 1, the thesis' range.

    gws_epsilon : (...) float, from ``WrenchSpaceQuality.gws_epsilon``.
    Returns (...) float, dimensionless.
    """
    return _scalar(np.maximum(np.asarray(gws_epsilon, dtype=float), 0.0))


def wrench_volume_metric(volume: np.ndarray | float) -> np.ndarray | float:
    """Metric 11, grasp wrench volume (larger = better), dimensionless, range [0, 2^6] (thesis).

    The 6-D hull volume of the same wrench space as ``epsilon_metric``; 0 without force closure
    (graspsim's convention). The thesis' bound 2^6 is the volume of the box [-1, 1]^6; wrench
    components can reach sqrt(1 + mu^2), so it is a guide, and the value is not clipped.

    volume : (...) float, from ``WrenchSpaceQuality.volume``.
    Returns (...) float, dimensionless.
    """
    return _scalar(np.maximum(np.asarray(volume, dtype=float), 0.0))


def grasp_metrics(
    fingertips: np.ndarray,
    palm_centre: np.ndarray,
    approach: np.ndarray,
    center_of_mass: np.ndarray,
    axes: np.ndarray,
    extents: np.ndarray,
    spread: float,
    proximal: np.ndarray,
    distal: np.ndarray,
    *,
    gws_epsilon: float,
    wrench_volume: float,
    enclosed_fraction: float,
    spread_range: tuple[float, float] = SPREAD_RANGE,
    proximal_range: tuple[float, float] = PROXIMAL_RANGE,
    distal_range: tuple[float, float] = DISTAL_RANGE,
) -> dict[str, float]:
    """The eleven metrics of one grasp, keyed by ``graspsim.schema.METRIC_NAMES`` in its order.

    fingertips : (3, 3) float, metres. palm_centre : (3,) float, metres.
    approach : (3,) float, palm normal. center_of_mass : (3,) float, metres.
    axes : (3, 3) float, rows e1 e2 e3. extents : (3,) float, metres.
    spread : float, radians. proximal, distal : (3,) float, radians.
    gws_epsilon, wrench_volume : float, the 6-D L1 ``WrenchSpaceQuality`` of the real contacts
        (gws_epsilon -1 / volume 0 without force closure; the metric ``epsilon`` is clipped).
    enclosed_fraction : float, metric 8 from ``volume_enclosed()`` (the caller has the hand's
        link points).
    Returns dict name -> float, every value finite; non-finite inputs raise ValueError.
    """
    e1 = np.asarray(axes, dtype=float)[0]
    values = {
        "equilateralness": equilateralness(fingertips),
        "grasp_volume": grasp_volume(fingertips, palm_centre),
        "finger_extension": finger_extension(proximal, proximal_range),
        "finger_spread": finger_spread(spread, spread_range),
        "finger_limit": finger_limit(proximal, distal, proximal_range, distal_range),
        "parallel_symmetry": parallel_symmetry(fingertips, center_of_mass, axes, extents),
        "perpendicular_symmetry": perpendicular_symmetry(fingertips, center_of_mass, axes,
                                                         extents),
        "volume_enclosed": float(np.clip(enclosed_fraction, 0.0, 1.0)),
        "skewness": skewness(approach, e1),
        "epsilon": epsilon_metric(gws_epsilon),
        "wrench_volume": wrench_volume_metric(wrench_volume),
    }
    metrics = {name: float(values[name]) for name in METRIC_NAMES}
    bad = [name for name, value in metrics.items() if not np.isfinite(value)]
    if bad:
        raise ValueError(f"non-finite metrics {bad}: check the inputs for NaN or inf")
    return metrics
