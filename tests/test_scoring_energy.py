"""GraspIt!'s four energies from contact distances and normals: metres in, GraspIt! values out."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.schema import ENERGY_NAMES
from graspsim.scoring.energy import (
    PQ_NO_FORCE_CLOSURE,
    autograsp_quality_energy,
    contact_energy,
    contact_energy_terms,
    contact_offsets,
    grasp_energies,
    guided_potential_quality_energy,
    potential_quality_energy,
    potential_quality_scale,
)
from graspsim.scoring.quality import grasp_quality

X, Y, Z = np.eye(3)
RADIUS = 0.04


def ring(n_contacts: int = 3, gap: float = 0.0):
    """Virtual contacts on a ring of radius RADIUS + gap around a sphere, normals at the centre.

    Returns distances (k,), directions (k, 3), normals (k, 3), contact points (k, 3).
    """
    phi = 2.0 * np.pi * np.arange(n_contacts) / n_contacts
    outward = np.c_[np.cos(phi), np.sin(phi), np.zeros(n_contacts)]
    points = (RADIUS + gap) * outward
    return np.full(n_contacts, gap), -outward, -outward, points


# --- contact energy -------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("distance", "direction", "normal", "expected"),
    [
        (0.0, X, X, 0.0),      # touching, normal aligned
        (0.010, X, X, 10.0),   # 10 mm away, aligned: 10 (mm)
        (0.0, X, Y, 50.0),     # touching, normal perpendicular
        (0.0, X, -X, 100.0),   # touching, normal opposite
        (0.005, X, (X + Y) / np.sqrt(2), 5.0 + 50.0 * (1 - np.sqrt(0.5))),
    ],
)
def test_contact_energy_terms_match_graspit(distance, direction, normal, expected):
    term = contact_energy_terms(np.array([distance]), direction[None], normal[None])
    assert term[0] == pytest.approx(expected, abs=1e-12)
    assert contact_energy(np.array([distance]), direction[None], normal[None]) == pytest.approx(
        expected, abs=1e-12)


def test_contact_energy_is_the_mean_of_its_terms():
    d = np.array([0.0, 0.010, 0.0])
    dirs = np.array([X, X, X])
    normals = np.array([X, X, Y])
    assert contact_energy(d, dirs, normals) == pytest.approx((0 + 10 + 50) / 3)


def test_contact_energy_is_vectorised_over_states():
    rng = np.random.default_rng(0)
    n, k = 200, 19
    dist = rng.uniform(0, 0.08, size=(n, k))
    dirs = rng.normal(size=(n, k, 3))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    normals = rng.normal(size=(n, k, 3))
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    batched = contact_energy(dist, dirs, normals)
    assert batched.shape == (n,)
    one_by_one = [contact_energy(dist[i], dirs[i], normals[i]) for i in range(n)]
    np.testing.assert_allclose(batched, one_by_one, rtol=1e-12)
    np.testing.assert_allclose(batched, contact_energy_terms(dist, dirs, normals).mean(axis=1))
    assert contact_energy(dist.reshape(10, 20, k), dirs.reshape(10, 20, k, 3),
                          normals.reshape(10, 20, k, 3)).shape == (10, 20)


def test_contact_offsets_from_closest_points():
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    closest = np.array([[0.0, 0.0, 0.01], [1.0, 0.0, 0.0]])  # second one touches
    outward = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0]])
    dist, dirs = contact_offsets(points, closest, outward)
    np.testing.assert_allclose(dist, [0.01, 0.0])
    np.testing.assert_allclose(dirs, [[0, 0, 1], [0, 1, 0]])  # touching: -object normal
    dist, dirs = contact_offsets(points, closest)
    np.testing.assert_allclose(dirs[1], 0.0)  # no normal known: zero direction
    assert contact_energy(dist, dirs, np.array([Z, Y])) == pytest.approx((10 + 50) / 2)


# --- potential quality ----------------------------------------------------------------------

def test_scale_factor_at_0_25_and_50_mm():
    sf = potential_quality_scale(np.array([0.0, 0.025, 0.050]), np.ones(3))
    assert sf[0] == pytest.approx(2.0)
    assert sf[1] == pytest.approx(np.cos(3.14 / 2) + 1.0)  # 1.0008: 3.14, not pi
    assert sf[1] == pytest.approx(1.0, abs=1e-3)
    assert sf[2] == pytest.approx(np.cos(3.14) + 1.0)  # 1.3e-6: still on at exactly 50 mm
    assert 0.0 < sf[2] < 1e-5


def test_scale_factor_cutoffs_and_counting_distance():
    assert potential_quality_scale(0.0501, 1.0) == 0.0          # beyond 50 mm
    assert potential_quality_scale(0.0, 0.69) == 0.0            # cos(theta) < 0.7
    assert potential_quality_scale(0.0, 0.70) == pytest.approx(2.0)
    # A contact counts (sf > 0.25) up to about 38.5 mm.
    assert potential_quality_scale(0.038, 1.0) > 0.25 > potential_quality_scale(0.039, 1.0)


@pytest.mark.parametrize("mu", [0.2, 0.5])
def test_potential_quality_of_three_touching_contacts_is_minus_twice_mu(mu):
    """Three contacts 120 degrees apart, touching (sf = 2): the force-only epsilon of unit cones
    is mu (the facet z = mu, see test_scoring_quality), scaled by sf = 2."""
    dist, dirs, normals, _ = ring(3)
    assert potential_quality_energy(dist, dirs, normals, mu) == pytest.approx(-2 * mu, abs=1e-8)


def test_potential_quality_scales_with_the_distance_factor():
    dist, dirs, normals, _ = ring(3, gap=0.030)
    sf = np.cos(3.14 * 30 / 50) + 1
    assert potential_quality_energy(dist, dirs, normals, 0.5) == pytest.approx(-0.5 * sf, abs=1e-8)


def test_potential_quality_without_three_counting_contacts_is_plus_one():
    dist, dirs, normals, _ = ring(3, gap=0.040)  # sf = 0.19 < 0.25: none counts
    assert potential_quality_energy(dist, dirs, normals, 0.5) == PQ_NO_FORCE_CLOSURE
    dist, dirs, normals, _ = ring(2)
    assert potential_quality_energy(dist, dirs, normals, 1.0) == PQ_NO_FORCE_CLOSURE
    dist, dirs, normals, _ = ring(0)
    assert potential_quality_energy(dist, dirs, normals, 1.0) == PQ_NO_FORCE_CLOSURE
    assert potential_quality_energy(np.zeros((4, 0)), np.zeros((4, 0, 3)), np.zeros((4, 0, 3)),
                                    1.0).tolist() == [PQ_NO_FORCE_CLOSURE] * 4
    with pytest.raises(ValueError, match="at least one"):
        contact_energy(dist, dirs, normals)


def test_potential_quality_without_force_closure_is_plus_one():
    # Five contacts all pushing roughly +x: counted, but no closure.
    dirs = np.tile(X, (5, 1))
    normals = dirs + 0.1 * np.random.default_rng(1).normal(size=(5, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    assert potential_quality_energy(np.zeros(5), dirs, normals, 0.5) == PQ_NO_FORCE_CLOSURE
    # Frictionless contacts in a plane: a flat 3-D force space.
    dist, dirs, normals, _ = ring(4)
    assert potential_quality_energy(dist, dirs, normals, 0.0) == PQ_NO_FORCE_CLOSURE


def test_potential_quality_is_batched_like_single_states():
    rng = np.random.default_rng(2)
    states = []
    for i in range(40):
        gap = rng.uniform(0, 0.045)
        dist, dirs, normals, _ = ring(6, gap=gap)
        normals = normals + rng.normal(scale=0.3 * (i % 3), size=normals.shape)
        states.append((dist, dirs, normals / np.linalg.norm(normals, axis=1, keepdims=True)))
    dist, dirs, normals = (np.stack(a) for a in zip(*states, strict=True))
    mu = np.array([0.2, 0.2, 0.2, 1.0, 1.0, 1.0])
    batched = potential_quality_energy(dist, dirs, normals, mu)
    assert batched.shape == (40,)
    single = [potential_quality_energy(*s, mu) for s in states]
    np.testing.assert_allclose(batched, single)
    assert np.any(batched < 0) and np.any(batched == PQ_NO_FORCE_CLOSURE)


# --- guided and autograsp -------------------------------------------------------------------

def test_guided_energy_uses_quality_with_closure_else_contact_energy():
    dist, dirs, normals, _ = ring(3)
    assert guided_potential_quality_energy(dist, dirs, normals, 0.5) == pytest.approx(-1.0)
    dist, dirs, normals, _ = ring(3, gap=0.045)  # too far to count: contact energy = 45
    assert guided_potential_quality_energy(dist, dirs, normals, 0.5) == pytest.approx(45.0)
    both = guided_potential_quality_energy(
        np.stack([np.zeros(3), np.full(3, 0.045)]), np.stack([dirs, dirs]),
        np.stack([normals, normals]), 0.5)
    np.testing.assert_allclose(both, [-1.0, 45.0], atol=1e-8)


def test_autograsp_quality_weights_volume_and_epsilon():
    _, _, normals, points = ring(3)
    q = grasp_quality(points, normals, 0.5, np.zeros(3), RADIUS)
    assert q.force_closure
    expected = -(30.0 * q.volume + 100.0 * q.gws_epsilon)
    assert autograsp_quality_energy(points, normals, 0.5, np.zeros(3), RADIUS) == pytest.approx(
        expected)
    assert expected < -27.0  # epsilon 0.276 alone gives -27.6


def test_autograsp_quality_without_closure_is_zero():
    points = np.array([[RADIUS, 0, 0], [-RADIUS, 0, 0]])
    normals = np.array([-X, X])
    assert autograsp_quality_energy(points, normals, 0.0, np.zeros(3), RADIUS) == 0.0
    assert autograsp_quality_energy(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3),
                                    RADIUS) == 0.0


def test_grasp_energies_are_keyed_by_the_schema_names():
    dist, dirs, normals, points = ring(3)
    energies = grasp_energies(dist, dirs, normals, 0.5, points, normals, 0.5, np.zeros(3), RADIUS)
    assert tuple(energies) == ENERGY_NAMES
    # the real contacts' wrench space, when the caller has measured it, is not hulled again
    quality = grasp_quality(points, normals, 0.5, np.zeros(3), RADIUS)
    assert grasp_energies(dist, dirs, normals, 0.5, points, normals, 0.5, np.zeros(3), RADIUS,
                          contact_quality=quality) == energies
    assert energies["contact"] == pytest.approx(0.0)
    assert energies["potential_quality"] == pytest.approx(-1.0)
    assert energies["guided_potential_quality"] == pytest.approx(-1.0)
    assert energies["autograsp_quality"] < 0.0


# --- property: finite and in range ----------------------------------------------------------

def test_random_states_give_finite_energies_within_their_ranges():
    rng = np.random.default_rng(3)
    n, k = 300, 19
    dist = rng.uniform(0, 0.06, size=(n, k)) * (rng.random((n, k)) > 0.3)
    dirs = rng.normal(size=(n, k, 3))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    normals = dirs + rng.normal(scale=rng.uniform(0, 1.5, size=(n, 1, 1)), size=(n, k, 3))
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    mu = np.where(np.arange(k) < 16, 0.2, 1.0)
    e_c = contact_energy(dist, dirs, normals)
    e_pq = potential_quality_energy(dist, dirs, normals, mu)
    e_g = guided_potential_quality_energy(dist, dirs, normals, mu)
    for e in (e_c, e_pq, e_g):
        assert e.shape == (n,) and np.all(np.isfinite(e))
    assert np.all((e_c >= 0) & (e_c <= dist.mean(axis=1) * 1000 + 100 + 1e-9))
    pq_floor = -2 * np.sqrt(1 + mu.max() ** 2)
    assert np.all((e_pq == 1.0) | ((e_pq < 0) & (e_pq >= pq_floor)))
    assert np.any(e_pq < 0) and np.any(e_pq == 1.0)
    np.testing.assert_allclose(e_g, np.where(e_pq < 0, e_pq, e_c))
    for _ in range(60):
        c = int(rng.integers(0, 6))
        points = rng.normal(size=(c, 3))
        points = RADIUS * points / np.linalg.norm(points, axis=1, keepdims=True)
        inward = -points / RADIUS + 0.2 * rng.normal(size=(c, 3))
        e_a = autograsp_quality_energy(points, inward, rng.uniform(0, 1), np.zeros(3), RADIUS)
        assert np.isfinite(e_a) and e_a <= 0.0
