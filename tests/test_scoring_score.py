"""graspsim.score: closed-hand state -> energies, wrench space and the eleven metrics."""

from __future__ import annotations

import numpy as np
import pytest

import graspsim
from graspsim.assets import objects
from graspsim.assets.kinematics import BODIES, VIRTUAL_CONTACT_SITES, HandKinematics
from graspsim.rotations import quat_to_mat
from graspsim.schema import ENERGY_NAMES, METRIC_NAMES
from graspsim.scoring import GraspNotClosedError, ScoringError, score, score_closed
from graspsim.scoring.batch import batch_energies, sample_hand_states, virtual_contact_state
from graspsim.sim import ClosedGrasp, Grasp, reference_grasp, reference_grasps

KIN = HandKinematics.default()
NAMES = objects.builtin_names()
#: Documented ranges of the metrics (graspsim.scoring.metrics); grasp volume and wrench volume
#: are not clipped, so only their lower bound is fixed.
RANGES = {
    "equilateralness": (0, 1), "grasp_volume": (0, np.inf), "finger_extension": (0, 1),
    "finger_spread": (0, 1), "finger_limit": (0, 1), "parallel_symmetry": (0, 0.5),
    "perpendicular_symmetry": (0, 0.5), "volume_enclosed": (0, 1), "skewness": (0, 180),
    "epsilon": (0, np.inf), "wrench_volume": (0, np.inf),
}
LINK_OF_SITE = {
    site: ("palm" if "palm" in site else
           f"{site[3:5]}_proximal" if "prox" in site else f"{site[3:5]}_distal")
    for site in VIRTUAL_CONTACT_SITES
}


def rigid(rng: np.random.Generator) -> np.ndarray:
    """A random rigid transform (4, 4)."""
    q = rng.normal(size=4)
    pose = np.eye(4)
    pose[:3, :3] = quat_to_mat(q / np.linalg.norm(q))
    pose[:3, 3] = rng.uniform(-0.2, 0.2, size=3)
    return pose


def synthetic_closed(name, pose, spread, proximal, distal, object_pose, points=None,
                     links=None, normals=None) -> ClosedGrasp:
    """A ClosedGrasp without MuJoCo: the hand at ``pose`` (object frame) and, unless given, the
    virtual contacts within 2 mm of the surface as its real contacts (closest points, inward
    normals), all expressed in a world where the object sits at ``object_pose``."""
    palm = object_pose @ pose
    rot, trans = object_pose[:3, :3], object_pose[:3, 3]
    if points is None:
        state = virtual_contact_state(name, pose, spread, proximal, distal)
        keep = np.flatnonzero(state.distance[0] < 0.002)
        closest = state.positions[0, keep] + np.where(
            state.inside[0, keep], -1.0, 1.0)[:, None] * state.distance[0, keep, None] \
            * state.direction[0, keep]
        points = closest @ rot.T + trans
        normals = state.direction[0, keep] @ rot.T
        links = tuple(LINK_OF_SITE[VIRTUAL_CONTACT_SITES[i]] for i in keep)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if normals is None:
        normals = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    return ClosedGrasp(
        grasp=Grasp.from_pose(name, pose), palm_pose=palm, object_pose=object_pose,
        spread=float(spread), proximal=np.asarray(proximal, float),
        distal=np.asarray(distal, float),
        fingertips=KIN.fingertips(palm, spread, proximal, distal)[0],
        contact_points=points, contact_normals=np.asarray(normals, float).reshape(-1, 3),
        contact_forces=np.ones(len(points)), contact_links=tuple(links or ()),
    )


def assert_in_ranges(result):
    assert list(result.energies) == list(ENERGY_NAMES)
    assert list(result.metrics) == list(METRIC_NAMES)
    for name, value in result.metrics.items():
        lo, hi = RANGES[name]
        assert np.isfinite(value) and lo - 1e-9 <= value <= hi + 1e-9, (name, value)
    e = result.energies
    assert all(np.isfinite(v) for v in e.values())
    assert e["contact"] >= 0.0
    assert e["potential_quality"] == 1.0 or e["potential_quality"] < 0.0
    assert e["guided_potential_quality"] == (
        e["potential_quality"] if e["potential_quality"] < 0.0 else e["contact"])
    assert e["autograsp_quality"] <= 0.0
    assert np.isfinite(result.gws_epsilon) and np.isfinite(result.volume)
    assert result.gws_epsilon == -1.0 or result.gws_epsilon > 0.0
    assert result.volume >= 0.0
    assert e["autograsp_quality"] == pytest.approx(
        -(30.0 * result.volume + 100.0 * max(result.gws_epsilon, 0.0)))
    assert result.metrics["epsilon"] == max(result.gws_epsilon, 0.0)
    assert result.metrics["wrench_volume"] == result.volume
    assert result.contact_distances_mm.shape == (19,)
    assert np.all(np.isfinite(result.contact_distances_mm))


def test_graspsim_score_is_the_scoring_entry_point():
    assert graspsim.score is score


@pytest.fixture(scope="module")
def can_wrap():
    return score(reference_grasp("soda_can", "wrap"))


def test_reference_wrap_holds_with_force_closure(can_wrap):
    assert_in_ranges(can_wrap)
    assert can_wrap.n_contacts >= 3
    assert can_wrap.gws_epsilon > 0.0 and can_wrap.volume > 0.0
    assert can_wrap.energies["autograsp_quality"] < 0.0
    assert set(can_wrap.to_dict()) >= {"energies", "gws_epsilon", "volume", "metrics",
                                       "diagnostics"}


def test_single_grasp_energies_equal_the_batched_energies(can_wrap):
    closed = can_wrap.closed
    pose = np.linalg.inv(closed.object_pose) @ closed.palm_pose
    for kind in ("contact", "potential_quality", "guided_potential_quality"):
        batched = batch_energies("soda_can", pose[None], closed.spread, closed.proximal,
                                 closed.distal, kind=kind)
        assert batched[0] == pytest.approx(can_wrap.energies[kind], abs=1e-12)


def test_rescoring_the_closed_state_gives_the_same_numbers(can_wrap):
    again = score(can_wrap.closed)
    assert again.energies == can_wrap.energies and again.metrics == can_wrap.metrics


def test_a_grasp_touching_nothing_has_finite_no_closure_values():
    result = score(reference_grasp("soda_can", "beside"))
    assert_in_ranges(result)
    assert result.n_contacts == 0
    assert result.gws_epsilon == -1.0 and result.volume == 0.0
    assert result.energies["autograsp_quality"] == 0.0
    np.testing.assert_allclose(result.fingertip_points, result.closed.fingertips, atol=1e-9)


def test_an_unclosable_grasp_raises_a_clear_error():
    below_table = Grasp("soda_can", (0.0, 0.0, -0.03), (1.0, 0.0, 0.0, 0.0), name="under")
    with pytest.raises(GraspNotClosedError, match="could not be closed"):
        score(below_table)
    with pytest.raises(ScoringError):
        score("soda_can")


def test_equilateral_contacts_around_the_centre_of_mass():
    """Three distal-link contacts 120 degrees apart around the com: equilateralness 1 and
    both symmetries 0, in any world pose of the object."""
    obj = objects.load("soda_can")
    object_pose = rigid(np.random.default_rng(4))
    phi = np.radians([90.0, 210.0, 330.0])
    local = obj.com + 0.03 * np.c_[np.cos(phi), np.sin(phi), np.zeros(3)]
    world = local @ object_pose[:3, :3].T + object_pose[:3, 3]
    inward = (obj.com - local) @ object_pose[:3, :3].T
    pose = reference_grasp("soda_can", "wrap").pose
    closed = synthetic_closed("soda_can", pose, 0.0, np.full(3, 1.2), np.full(3, 0.4),
                              object_pose, world, ("f1_distal", "f2_distal", "f3_distal"),
                              inward / np.linalg.norm(inward, axis=1, keepdims=True))
    result = score_closed(closed)
    np.testing.assert_allclose(result.fingertip_points, world, atol=1e-12)
    assert result.metrics["equilateralness"] == pytest.approx(1.0, abs=1e-9)
    assert result.metrics["parallel_symmetry"] == pytest.approx(0.0, abs=1e-9)
    assert result.metrics["perpendicular_symmetry"] == pytest.approx(0.0, abs=1e-9)


def test_the_most_distal_contact_of_a_finger_is_chosen():
    obj_pose = np.eye(4)
    pose = reference_grasp("soda_can", "wrap").pose
    q = (0.3, np.array([1.0, 1.0, 1.0]), np.array([0.3, 0.3, 0.3]))
    frames = KIN.link_frames(obj_pose @ pose, *q)[0]
    tips = KIN.fingertips(obj_pose @ pose, *q)[0]
    joint = frames[BODIES.index("f1_distal"), :3, 3]
    prox = frames[BODIES.index("f2_proximal"), :3, 3]
    points = [joint + 0.2 * (tips[0] - joint), joint + 0.8 * (tips[0] - joint), prox]
    closed = synthetic_closed("soda_can", pose, *q, obj_pose, points,
                              ("f1_distal", "f1_distal", "f2_proximal"))
    result = score_closed(closed)
    np.testing.assert_allclose(result.fingertip_points[0], points[1])  # furthest along F1
    np.testing.assert_allclose(result.fingertip_points[1], prox)  # F2: proximal contact
    np.testing.assert_allclose(result.fingertip_points[2], tips[2])  # F3: no contact


@pytest.mark.parametrize(("proximal", "expected"), [(0.0, 0.0), (2.44, 1.0)])
def test_finger_extension_is_zero_open_and_one_closed(proximal, expected):
    pose = reference_grasp("soda_can", "beside").pose
    closed = synthetic_closed("soda_can", pose, 0.0, np.full(3, proximal),
                              np.full(3, proximal / 3), np.eye(4), [], ())
    assert score_closed(closed).metrics["finger_extension"] == pytest.approx(expected)


@pytest.mark.parametrize("name", NAMES)
def test_scores_are_finite_and_in_range_on_every_object(name):
    """Property test: one reference grasp closed in MuJoCo, and 12 synthetic closed states from
    random hand states (their near-surface virtual contacts as the real contacts)."""
    assert_in_ranges(score(reference_grasps(name)[0]))
    rng = np.random.default_rng(23)
    s = sample_hand_states(name, 12, seed=rng)
    for i in range(12):
        closed = synthetic_closed(name, s["poses"][i], s["spread"][i], s["proximal"][i],
                                  s["distal"][i], rigid(rng))
        assert_in_ranges(score_closed(closed))
