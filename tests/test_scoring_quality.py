"""Friction cones, wrench spaces, epsilon and volume, checked against hand-solved cases."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from graspsim.scoring.quality import (
    NO_FORCE_CLOSURE,
    contact_wrenches,
    friction_cone,
    grasp_quality,
    grasp_wrench_space,
    l1_wrench_space,
    linf_wrench_space,
    max_radius,
    tangent_basis,
    wrench_space_quality,
)

RADIUS = 0.04  # m, sphere of the hand-solved cases
ORIGIN = np.zeros(3)


def equator_contacts(n_contacts: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Contacts evenly spaced on the equator of a sphere centred at the origin; inward normals."""
    phi = 2.0 * np.pi * np.arange(n_contacts) / n_contacts
    points = RADIUS * np.c_[np.cos(phi), np.sin(phi), np.zeros(n_contacts)]
    return points, -points / RADIUS


def hand_built_equator_wrenches(mu: float, force_only: bool = False) -> np.ndarray:
    """The 24 wrenches of three equator contacts, written out from the cone formula by hand.

    For an inward normal n in the equator plane, GraspIt!'s basis is t1 = normalise(y x n) = +-z
    and t2 = n x t1; the 8-edge set is the same for either sign of t1 (it is symmetric under a
    rotation by pi), so t1 = z here. Torque: (p x f) / R with p = -R n.
    """
    z = np.array([0.0, 0.0, 1.0])
    rows = []
    for phi in np.radians([0.0, 120.0, 240.0]):
        p = RADIUS * np.array([np.cos(phi), np.sin(phi), 0.0])
        n = -p / RADIUS
        t2 = np.cross(n, z)
        for k in range(8):
            a = 2.0 * np.pi * k / 8
            f = n + mu * (np.cos(a) * z + np.sin(a) * t2)
            rows.append(f if force_only else np.r_[f, np.cross(p, f) / RADIUS])
    return np.array(rows)


def polar_vertex_epsilon(wrenches: np.ndarray) -> float:
    """Epsilon by brute-force vertex enumeration of the polar polytope, without qhull.

    With the origin inside H = conv(w_j), the largest origin-centred ball in H has radius
    1 / max |u| over the polar P = {u : w_j . u <= 1 for all j}; the maximum of the convex |u|
    over P lies at a vertex, and every vertex solves d of the constraints with equality.
    """
    m, d = wrenches.shape
    combos = np.array(list(itertools.combinations(range(m), d)))
    systems = wrenches[combos]
    regular = np.abs(np.linalg.det(systems)) > 1e-10
    u = np.linalg.solve(systems[regular], np.ones((int(regular.sum()), d, 1)))[..., 0]
    feasible = np.all(u @ wrenches.T <= 1.0 + 1e-9, axis=1)
    return float(1.0 / np.max(np.linalg.norm(u[feasible], axis=1)))


# --- friction cones and wrenches ------------------------------------------------------------

def test_tangent_basis_is_orthonormal_including_normals_along_y():
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(50, 3))
    normals = np.vstack([normals, [[0, 1, 0], [0, -1, 0]]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    t1, t2 = tangent_basis(normals)
    for a, b in [(t1, t2), (t1, normals), (t2, normals)]:
        np.testing.assert_allclose(np.einsum("ij,ij->i", a, b), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(t1, t2), normals), 1.0)


def test_friction_cone_has_unit_normal_force_and_mu_tangential():
    normals = np.array([[0.0, 0.0, 2.0], [1.0, 1.0, 0.0]])  # not unit: normalised inside
    cone = friction_cone(normals, [0.3, 1.0])
    assert cone.shape == (2, 8, 3)
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    normal_part = np.einsum("kei,ki->ke", cone, unit)
    np.testing.assert_allclose(normal_part, 1.0)
    tangential = cone - normal_part[..., None] * unit[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=-1), [[0.3] * 8, [1.0] * 8])
    np.testing.assert_allclose(tangential.sum(axis=1), 0.0, atol=1e-12)  # edges symmetric


def test_torque_is_scaled_by_r_max():
    w = contact_wrenches([[0.1, 0.0, 0.0]], [[0.0, 1.0, 0.0]], 0.0, ORIGIN, 0.2)
    np.testing.assert_allclose(w[0, 0], [0, 1, 0, 0, 0, 0.5])  # (0.1 x) x (y) = 0.1 z, / 0.2


def test_zero_normal_is_rejected():
    with pytest.raises(ValueError, match="normals"):
        friction_cone([[0.0, 0.0, 0.0]], 0.5)


def test_max_radius():
    vertices = np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, -0.5]])
    assert max_radius(vertices, [0.0, 0.0, 0.0]) == pytest.approx(2.0)


# --- epsilon and volume of simple hulls -----------------------------------------------------

def test_cube_generators_have_epsilon_one_and_volume_eight():
    cube = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
    q = wrench_space_quality(cube)
    assert q.gws_epsilon == pytest.approx(1.0, abs=1e-9)
    assert q.volume == pytest.approx(8.0, rel=1e-9)


def test_octahedron_generators_have_epsilon_one_over_root_three():
    octahedron = np.vstack([np.eye(3), -np.eye(3)])
    q = wrench_space_quality(octahedron)
    assert q.gws_epsilon == pytest.approx(1.0 / np.sqrt(3.0), abs=1e-9)
    assert q.volume == pytest.approx(4.0 / 3.0, rel=1e-9)


def test_origin_outside_or_on_the_boundary_is_no_force_closure():
    cube = np.array(list(itertools.product([0.0, 1.0], repeat=3)))  # origin is a vertex
    assert wrench_space_quality(cube) == NO_FORCE_CLOSURE
    assert wrench_space_quality(cube + 0.5) == NO_FORCE_CLOSURE  # origin outside
    assert wrench_space_quality(cube - 0.5).gws_epsilon == pytest.approx(0.5, abs=1e-9)


# --- the hand-solved grasps -----------------------------------------------------------------

@pytest.mark.parametrize("mu", [0.2, 0.5, 1.0])
def test_three_contacts_120_degrees_apart_match_independent_epsilon(mu):
    points, normals = equator_contacts(3)
    generators = grasp_wrench_space(points, normals, mu, ORIGIN, RADIUS)
    by_hand = hand_built_equator_wrenches(mu)
    # The library's wrench set is the hand-built one (as a set of rows).
    np.testing.assert_allclose(np.sort(generators, axis=0), np.sort(by_hand, axis=0),
                               atol=1e-12)
    q = grasp_quality(points, normals, mu, ORIGIN, RADIUS)
    assert q.force_closure
    assert q.gws_epsilon == pytest.approx(polar_vertex_epsilon(by_hand), abs=1e-8)
    assert q.volume > 0.0


def test_three_contacts_epsilon_value_at_mu_half():
    """The reported number: polar vertex enumeration gives 0.275925155... for mu = 0.5."""
    points, normals = equator_contacts(3)
    eps_independent = polar_vertex_epsilon(hand_built_equator_wrenches(0.5))
    assert eps_independent == pytest.approx(0.2759251557, abs=1e-9)
    assert grasp_quality(points, normals, 0.5, ORIGIN, RADIUS).gws_epsilon == pytest.approx(
        eps_independent, abs=1e-8)


@pytest.mark.parametrize("mu", [0.1, 0.5, 0.9])
def test_three_contacts_force_only_epsilon_is_mu(mu):
    """Closed form: the plane z = mu holds the three edges n_i + mu z and bounds every edge
    (|f_z| <= mu), so epsilon <= mu; vertex enumeration confirms it is the nearest facet."""
    points, normals = equator_contacts(3)
    q = grasp_quality(points, normals, mu, force_only=True)
    assert q.gws_epsilon == pytest.approx(mu, abs=1e-8)
    assert polar_vertex_epsilon(hand_built_equator_wrenches(mu, True)) == pytest.approx(mu)


def test_support_function_never_falls_below_epsilon():
    """h(u) = max_j u . w_j >= epsilon for every unit u (the ball lies inside the hull)."""
    points, normals = equator_contacts(3)
    generators = grasp_wrench_space(points, normals, 0.5, ORIGIN, RADIUS)
    eps = grasp_quality(points, normals, 0.5, ORIGIN, RADIUS).gws_epsilon
    u = np.random.default_rng(1).normal(size=(20000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    assert np.min(np.max(u @ generators.T, axis=1)) >= eps - 1e-9


@pytest.mark.parametrize("norm", ["L1", "Linf"])
@pytest.mark.parametrize("force_only", [False, True])
def test_two_antipodal_frictionless_contacts_have_no_force_closure(norm, force_only):
    points = np.array([[RADIUS, 0, 0], [-RADIUS, 0, 0]])
    normals = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    q = grasp_quality(points, normals, 0.0, ORIGIN, RADIUS, norm=norm, force_only=force_only)
    assert q == NO_FORCE_CLOSURE


def test_linf_contains_l1_and_matches_full_minkowski_enumeration():
    points, normals = equator_contacts(3)
    q1 = grasp_quality(points, normals, 0.5, ORIGIN, RADIUS)
    qinf = grasp_quality(points, normals, 0.5, ORIGIN, RADIUS, norm="Linf")
    assert qinf.gws_epsilon >= q1.gws_epsilon and qinf.volume >= q1.volume
    # GraspIt!'s enumeration: every choice of (nothing or one edge) per contact, (8 + 1)^3 sums.
    w = contact_wrenches(points, normals, 0.5, ORIGIN, RADIUS)
    options = [np.vstack([np.zeros((1, 6)), c]) for c in w]
    full = np.array([a + b + c for a, b, c in itertools.product(*options)])
    q_full = wrench_space_quality(full)
    # 729 points with many coplanar: qhull's joggle (QJ) moves facets by ~1e-8 here.
    assert qinf.gws_epsilon == pytest.approx(q_full.gws_epsilon, abs=1e-7)
    assert qinf.volume == pytest.approx(q_full.volume, rel=1e-6)
    assert linf_wrench_space(w).shape[0] <= full.shape[0]


# --- degenerate contact sets ----------------------------------------------------------------

DEGENERATE = {
    "none": (np.zeros((0, 3)), np.zeros((0, 3))),
    "one": (np.array([[RADIUS, 0, 0]]), np.array([[-1.0, 0, 0]])),
    "two": (np.array([[RADIUS, 0, 0], [-RADIUS, 0, 0]]), np.array([[-1.0, 0, 0], [1.0, 0, 0]])),
    "collinear": (np.array([[0, 0, -0.02], [0, 0, 0.0], [0, 0, 0.02]]),
                  np.array([[1.0, 0, 0], [-1.0, 0, 0], [1.0, 0, 0]])),
    "duplicates": (np.tile([[RADIUS, 0, 0]], (19, 1)), np.tile([[-1.0, 0, 0]], (19, 1))),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
@pytest.mark.parametrize("norm", ["L1", "Linf"])
@pytest.mark.parametrize("force_only", [False, True])
def test_degenerate_contact_sets_give_no_force_closure(case, norm, force_only):
    points, normals = DEGENERATE[case]
    for mu in (0.0, 0.5):
        q = grasp_quality(points, normals, mu, ORIGIN, RADIUS, norm=norm, force_only=force_only)
        if force_only and mu > 0 and case in ("two", "collinear"):
            assert q.force_closure  # opposed friction cones resist every force (not torque)
        else:
            assert q == NO_FORCE_CLOSURE, (case, mu)
        assert np.isfinite(q.gws_epsilon) and np.isfinite(q.volume)


def test_coplanar_frictionless_contacts_give_flat_wrench_space():
    """Four frictionless contacts on the equator: wrenches span only (fx, fy, tz)."""
    points, normals = equator_contacts(4)
    assert grasp_quality(points, normals, 0.0, ORIGIN, RADIUS) == NO_FORCE_CLOSURE
    assert grasp_quality(points, normals, 0.0, force_only=True) == NO_FORCE_CLOSURE


def test_nearly_flat_and_tiny_sets_do_not_raise():
    rng = np.random.default_rng(2)
    flat = np.c_[rng.normal(size=(30, 5)), 1e-14 * rng.normal(size=30)]
    assert wrench_space_quality(flat) == NO_FORCE_CLOSURE
    assert wrench_space_quality(np.zeros((10, 6))) == NO_FORCE_CLOSURE
    assert wrench_space_quality(rng.normal(size=(6, 6))) == NO_FORCE_CLOSURE  # < d + 1 points


def test_random_grasps_have_finite_quality_within_range():
    rng = np.random.default_rng(3)
    closures = 0
    for _ in range(150):
        k = int(rng.integers(0, 7))
        points = rng.normal(size=(k, 3))
        points = RADIUS * points / np.linalg.norm(points, axis=1, keepdims=True)
        normals = -points / RADIUS + 0.3 * rng.normal(size=(k, 3))
        mu = rng.uniform(0.0, 1.0, size=k)
        generators = l1_wrench_space(contact_wrenches(points, normals, mu, ORIGIN, RADIUS))
        q = grasp_quality(points, normals, mu, ORIGIN, RADIUS)
        assert np.isfinite(q.gws_epsilon) and np.isfinite(q.volume)
        if q.force_closure:
            closures += 1
            bound = np.max(np.linalg.norm(generators, axis=1))
            assert 0.0 < q.gws_epsilon <= bound
            assert 0.0 < q.volume <= np.pi**3 / 6 * bound**6  # the 6-ball of that radius
        else:
            assert q == NO_FORCE_CLOSURE
    assert closures > 10  # the sample exercises both branches
