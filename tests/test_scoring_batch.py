"""Batched energies of hand states: kinematics + distances + energies, no rollouts."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.assets import objects
from graspsim.assets.kinematics import VIRTUAL_CONTACT_SITES, HandKinematics
from graspsim.scoring.batch import (
    ScoringError,
    batch_energies,
    sample_hand_states,
    virtual_contact_state,
)
from graspsim.scoring.energy import contact_energy, contact_energy_terms

NAMES = objects.builtin_names()
HAND = HandKinematics.default()
PALM = [i for i, s in enumerate(VIRTUAL_CONTACT_SITES) if s.startswith("vc_palm")]


def palm_on_box_face(gap: float) -> np.ndarray:
    """Palm frame facing the cereal box's +y face (approach -y), ``gap`` metres from it."""
    lo, hi = objects.load("cereal_box").mesh.bounds
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]).T  # x, y, z columns
    pose[:3, 3] = [(lo[0] + hi[0]) / 2, hi[1] + gap, (lo[2] + hi[2]) / 2]
    return pose


@pytest.mark.parametrize(("gap", "expected"), [(0.0, 0.0), (0.010, 10.0)])
def test_palm_contacts_facing_a_flat_face_score_their_gap_in_mm(gap, expected):
    """GraspIt!'s hand-solved terms through the whole pipeline: the four palm contacts, normal
    aligned with the face's inward normal, score 0 touching and 10 at 10 mm."""
    state = virtual_contact_state("cereal_box", palm_on_box_face(gap), 0.0, np.zeros(3),
                                  np.zeros(3))
    terms = contact_energy_terms(state.distance, state.direction, state.normals)[0]
    np.testing.assert_allclose(terms[PALM], expected, atol=1e-6)


def test_touching_contacts_with_perpendicular_normals_score_fifty():
    """Palm turned so that its +y is the face's outward normal and two palm contacts (palm y =
    +9.6 mm) lie on the face: touching, with normals along the face."""
    lo, hi = objects.load("cereal_box").mesh.bounds
    pose = np.eye(4)  # palm x = +x, y = +y (outward), z = +z (along the face)
    on_face = [i for i in PALM if np.isclose(HAND.site_pos[i, 1], 0.009636)]
    pose[:3, 3] = [(lo[0] + hi[0]) / 2, hi[1] - HAND.site_pos[on_face[0], 1], (lo[2] + hi[2]) / 2]
    state = virtual_contact_state("cereal_box", pose, 0.0, np.zeros(3), np.zeros(3))
    assert len(on_face) == 2 and state.distance[0, on_face].max() < 1e-9
    terms = contact_energy_terms(state.distance, state.direction, state.normals)[0]
    np.testing.assert_allclose(terms[on_face], 50.0, atol=1e-6)


def test_batched_energies_equal_one_by_one_energies():
    s = sample_hand_states("soda_can", 40, seed=5)
    for kind in ("contact", "potential_quality", "guided_potential_quality"):
        batched = batch_energies("soda_can", s["poses"], s["spread"], s["proximal"],
                                 s["distal"], kind=kind)
        single = [batch_energies("soda_can", s["poses"][i], s["spread"][i], s["proximal"][i],
                                 s["distal"][i], kind=kind)[0] for i in range(40)]
        np.testing.assert_allclose(batched, single, rtol=0, atol=1e-12)


def test_unknown_and_unbatchable_energies_are_refused():
    s = sample_hand_states("soda_can", 2, seed=0)
    args = ("soda_can", s["poses"], s["spread"], s["proximal"], s["distal"])
    with pytest.raises(ScoringError, match="graspsim.score"):
        batch_energies(*args, kind="autograsp_quality")
    with pytest.raises(ScoringError, match="choose one of"):
        batch_energies(*args, kind="energy")
    with pytest.raises(ScoringError, match="4, 4"):
        batch_energies("soda_can", np.zeros((3, 3)), 0.0, np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("name", NAMES)
def test_sampled_states_give_finite_energies_in_their_ranges(name):
    """Property test: 300 random hand states per object (palms 0-60 mm out, random joints)."""
    obj = objects.load(name)
    s = sample_hand_states(obj, 300, seed=17)
    state = virtual_contact_state(obj, s["poses"], s["spread"], s["proximal"], s["distal"])
    assert np.all(np.isfinite(state.distance)) and np.all(np.isfinite(state.direction))
    assert np.all(state.distance >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(state.direction, axis=-1), 1.0, atol=1e-9)
    contact = batch_energies(obj, s["poses"], s["spread"], s["proximal"], s["distal"])
    assert np.all(np.isfinite(contact))
    dist_mm = state.distance.mean(axis=1) * 1000.0
    assert np.all(contact >= dist_mm - 1e-9) and np.all(contact <= dist_mm + 100.0 + 1e-9)
    np.testing.assert_allclose(contact, contact_energy(state.distance, state.direction,
                                                       state.normals))
    pq = batch_energies(obj, s["poses"], s["spread"], s["proximal"], s["distal"],
                        kind="potential_quality")
    bound = 2.0 * np.sqrt(1.0 + state.mu.max() ** 2)
    assert np.all((pq == 1.0) | ((pq < 0.0) & (pq >= -bound)))
    guided = batch_energies(obj, s["poses"], s["spread"], s["proximal"], s["distal"],
                            kind="guided_potential_quality")
    np.testing.assert_array_equal(guided, np.where(pq < 0.0, pq, contact))
