"""Grasps as a person picks them with the Barrett hand: the ``plausible`` sampling strategy.

A person guiding a Barrett hand onto an object (the thesis' grasps were "selected by humans as
plausibly good grasps"; Balasubramanian et al., T-RO 2012, recorded such grasps) lines the wrist up
with the object's principal axes, closes the fingers across a width the hand spans, wraps the
palm around the body near the centre of mass rather than the neck or a corner, and puts the
thumb (F3) opposite the fingers. Each of those habits is one rule below, set by a documented
``[sampler]`` key of :class:`graspsim.sim.config.SamplerConfig`:

Proposal (:func:`propose`), in the world frame of the object at rest:

1. *Approach along a principal axis, as the shape invites* (``wrap_probability``,
   ``max_end_aspect``, ``flat_thickness``, ``approach_jitter``): with probability
   ``wrap_probability`` the palm approaches perpendicular to the longest axis e1 (a wrap around
   the body: from the side of an upright bottle), otherwise along e1 (onto the end of the
   object: the top of a glass's bowl or of a pitcher's lid). An elongated object (e1 at least
   ``max_end_aspect`` times the middle extent: bottle, can, soap bottle, remote) is wrapped
   only: a hand put onto its end meets a cap, a neck or a narrow rim. A flat object (thinner
   than ``flat_thickness``: CD case, remote) is approached onto its broad face only (along e3):
   fingers cannot wrap a thickness under a finger's width, so a person lays the hand on the
   face and closes the fingers round the edges. A round cross-section (the two other extents
   within 15% of each other) takes any direction around e1; otherwise the approach is along e2
   or e3. Only directions whose elevation lies between ``min_elevation`` and
   ``max_elevation`` are used (never from below the support); each is tilted by a Gaussian
   ``approach_jitter`` degrees about a random axis, as a hand is never placed exactly (a tilt
   below ``min_elevation`` is mirrored upward).
2. *Fingers across a width the hand spans* (``min_width``, ``max_width``): the closing line
   (palm +y, from F3 towards F1/F2) lies along a principal axis perpendicular to the approach
   whose extent is between ``min_width`` and ``max_width`` (the Barrett closes around 15 to 200
   mm: its finger pivots are 100 mm apart and each finger reaches 125 mm); around the long axis
   when it can (``around_probability``: a wrap), always around it for an elongated object (a
   person does not close a hand on a can's top and bottom rims, or a remote's two ends), rolled
   by ``roll_jitter`` degrees. No such axis: no candidate.
3. *Near the centre of mass* (``centre_offset``, ``aim_jitter``): the aim point is the centre
   of mass moved along the remaining axis by up to ``centre_offset`` of the object's extent
   there, plus a little jitter across it.
4. *Power or precision, with the usual spreads* (``power_probability``, ``curl_range``,
   ``wrap_spreads`` / ``wrap_preshapes``, ``end_spreads`` / ``end_preshapes``): with probability
   ``power_probability`` a power grasp (fingers open, the palm laid on the object: kept only if
   the palm face ends within ``max_palm_gap`` of it, below), otherwise a precision grasp (the
   pre-shape: fingers pre-curled to a closure drawn from ``curl_range`` so the fingertips lead,
   as for a pinch); wraps mostly with F1 and F2
   side by side opposite F3 (spread 0), end grasps mostly with the three fingers 120 degrees
   apart (spread 60 degrees).
5. The open hand is then approached to contact along the approach line, as for every strategy.

Acceptance (:meth:`graspsim.sim.sampling.GraspSampler.accept`, after the dynamic closing):
two fingers touch (``min_fingers``), two real contacts on different links are antipodal within
the object's friction cone (``require_antipodal``: the line between them lies inside both
cones, Nguyen's two-contact condition, so the thumb or palm really opposes a finger), the
contacts' centroid lies within ``max_centre_offset`` of the object's length from the centre of
mass along e1 (not the neck of a bottle, not the top corner of a tall box), a power grasp's palm
face lies within ``max_palm_gap`` of the object (:func:`palm_gap`: in the taxonomy of human
grasps a power grasp holds the object against the palm; on the first plausible dataset, grasps
with the palm touching held in 92% of cases, those without in 52%), and no palm, knuckle or
proximal link rests on the support.
"""

from __future__ import annotations

import numpy as np

#: Relative difference under which two extents make a round cross-section.
ROUND = 0.15


def _tilt(direction: np.ndarray, degrees: float, rng: np.random.Generator) -> np.ndarray:
    """``direction`` turned by a Gaussian ``degrees`` about a random perpendicular axis."""
    axis = np.cross(direction, rng.normal(size=3))
    if np.linalg.norm(axis) < 1e-9:
        return direction
    axis /= np.linalg.norm(axis)
    angle = np.deg2rad(degrees) * rng.normal()
    return (direction * np.cos(angle) + np.cross(axis, direction) * np.sin(angle)
            + axis * np.dot(axis, direction) * (1.0 - np.cos(angle)))


def _allowed(direction: np.ndarray, elevations: tuple[float, float]) -> bool:
    """An approach direction (pointing into the object) whose elevation (deg below the
    horizontal: 0 from the side, 90 from above) lies within ``elevations``."""
    elevation = np.rad2deg(np.arcsin(np.clip(-direction[2], -1.0, 1.0)))
    return elevations[0] - 1e-6 <= elevation <= elevations[1] + 1e-6


def approach_kinds(extents: np.ndarray, max_end_aspect: float,
                   flat_thickness: float) -> tuple[bool, bool, bool]:
    """(wraps allowed, end approaches allowed, flat) for an object of these principal extents.

    Flat (thinner than ``flat_thickness``): the hand goes onto the broad face only. Elongated
    (longest over middle extent of ``max_end_aspect`` or more): around the long axis only.
    """
    flat = extents[2] < flat_thickness
    end = extents[0] / extents[1] < max_end_aspect and not flat
    return True, end, flat


def approach_directions(axes: np.ndarray, extents: np.ndarray, wrap: bool, flat: bool,
                        elevations: tuple[float, float],
                        rng: np.random.Generator) -> list[np.ndarray]:
    """Candidate approach directions (unit, world, pointing into the object) of one kind."""
    e1, e2, e3 = axes
    if flat:
        return [d for d in (e3, -e3) if _allowed(d, elevations)]
    if not wrap:
        return [d for d in (e1, -e1) if _allowed(d, elevations)]
    if abs(extents[1] - extents[2]) <= ROUND * max(extents[1], extents[2]):
        # round: any direction around e1; sample a few and keep those not from below
        out = []
        for phi in rng.uniform(0.0, 2.0 * np.pi, size=8):
            d = np.cos(phi) * e2 + np.sin(phi) * e3
            if _allowed(d, elevations):
                out.append(d)
        return out
    return [d for d in (e2, -e2, e3, -e3) if _allowed(d, elevations)]


def closing_axes(axes: np.ndarray, extents: np.ndarray, approach: np.ndarray,
                 min_width: float, max_width: float) -> list[tuple[np.ndarray, float, int]]:
    """Principal axes perpendicular (within 45 deg) to the approach whose extent the hand
    spans: (axis, extent, index) with the long axis first when it qualifies."""
    out = []
    for k in range(3):
        if abs(np.dot(axes[k], approach)) > np.cos(np.deg2rad(45.0)):
            continue
        if min_width <= extents[k] <= max_width:
            out.append((axes[k], float(extents[k]), k))
    return out


def propose(sampler, rng: np.random.Generator):
    """One plausible candidate: (palm pose (4, 4) world, spread rad, pre-shape rad), approached
    to contact; None when this draw gives no candidate (no direction, no spannable width, or
    the approach line touches nothing)."""
    cfg = sampler.config
    axes, extents = sampler.axes, sampler.extents
    _, end_ok, flat = approach_kinds(extents, cfg.max_end_aspect, cfg.flat_thickness)
    wrap = rng.uniform() < cfg.wrap_probability or not end_ok
    elevations = (cfg.min_elevation, cfg.max_elevation)
    directions = approach_directions(axes, extents, wrap, flat, elevations, rng)
    if not directions:
        return None
    approach = _tilt(directions[rng.integers(len(directions))], cfg.approach_jitter, rng)
    if not _allowed(approach, elevations):
        approach = np.array([approach[0], approach[1], -abs(approach[2])])  # mirror upward tilts
        if not _allowed(approach, elevations):
            return None
    spans = closing_axes(axes, extents, approach, cfg.min_width, cfg.max_width)
    if extents[0] / extents[1] >= cfg.max_end_aspect:
        spans = [span for span in spans if span[2] != 0]  # elongated: close across e1 only
    if not spans:
        return None
    around = [span for span in spans if span[2] != 0]  # closing lines across the long axis
    pool = around if around and rng.uniform() < cfg.around_probability else spans
    closing, _, k_close = pool[rng.integers(len(pool))]
    y = closing - np.dot(closing, approach) * approach
    y /= np.linalg.norm(y)
    if rng.uniform() < 0.5:
        y = -y  # F3 on either side
    x = np.cross(y, approach)
    roll = np.deg2rad(rng.normal(0.0, cfg.roll_jitter))
    y = np.cos(roll) * y - np.sin(roll) * x
    rot = np.column_stack([np.cross(y, approach), y, approach])
    # the remaining principal axis: the aim slides along it, near the centre of mass
    k_approach = int(np.argmax(abs(axes @ approach)))
    k_free = ({0, 1, 2} - {k_close, k_approach}).pop() if k_close != k_approach else 0
    aim = sampler.com + rng.uniform(-cfg.centre_offset, cfg.centre_offset) \
        * extents[k_free] * axes[k_free]
    jitter = rng.normal(0.0, cfg.aim_jitter * extents[1:].mean(), size=3)
    aim = aim + jitter - np.dot(jitter, approach) * approach
    spread = sampler.draw_spread(rng, cfg.wrap_spreads if wrap else cfg.end_spreads)
    preshape = 0.0 if rng.uniform() < cfg.power_probability \
        else float(rng.uniform(*cfg.curl_range))
    return sampler.approached(rot, aim, approach, spread, preshape)


def antipodal(points: np.ndarray, normals: np.ndarray, links, mu: float) -> bool:
    """Do two contacts on different links face each other within the friction cone?

    points (k, 3), normals (k, 3) unit, the directions the hand pushes (into the object),
    links (k,) names. Two contacts i, j are antipodal when the segment from i to j lies inside
    both friction cones (half-angle atan mu): the pair can squeeze the object in equilibrium
    (Nguyen's two-finger force closure; a rotation about the line between them is resisted only
    by the contacts' torsional friction, condim 4, and by any further contacts).
    """
    half = np.arctan(mu)
    cos_half = np.cos(half)
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            if links[i] == links[j]:
                continue
            line = points[j] - points[i]
            length = np.linalg.norm(line)
            if length < 1e-6:
                continue
            line /= length
            if np.dot(normals[i], line) >= cos_half and np.dot(normals[j], -line) >= cos_half:
                return True
    return False


#: The palm plate's half-size in the palm frame (models/barrett: ``palm_plate``), m.
PALM_PLATE = (0.038, 0.0265)


def palm_gap(closed, mesh) -> float:
    """Distance (m) from the palm face to the object along the approach, after closing: the
    nearest hit of nine rays cast along palm +z from a 3 x 3 grid over the palm plate (inf when
    none hits; 0 when the palm touches or presses in)."""
    u = np.linspace(-PALM_PLATE[0], PALM_PLATE[0], 3)
    v = np.linspace(-PALM_PLATE[1], PALM_PLATE[1], 3)
    local = np.array([[a, b, 0.0, 1.0] for a in u for b in v])
    to_object = np.linalg.inv(closed.object_pose) @ closed.palm_pose
    origins = (local @ to_object.T)[:, :3]
    direction = np.tile(to_object[:3, 2], (len(origins), 1))
    hits, rays, _ = mesh.ray.intersects_location(origins, direction, multiple_hits=False)
    if not len(hits):
        return float("inf")
    if mesh.contains(origins).any():
        return 0.0
    return float(np.min(np.einsum("ij,ij->i", hits - origins[rays], direction[rays])))
