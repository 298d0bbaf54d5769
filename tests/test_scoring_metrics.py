"""The eleven thesis metrics on hand-solved grasps, degenerate inputs and random inputs."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.schema import METRIC_NAMES
from graspsim.scoring.metrics import (
    DISTAL_RANGE,
    PROXIMAL_RANGE,
    epsilon_metric,
    equilateralness,
    finger_extension,
    finger_limit,
    finger_spread,
    grasp_metrics,
    grasp_volume,
    parallel_symmetry,
    perpendicular_symmetry,
    skewness,
    volume_enclosed,
    wrench_volume_metric,
)

AXES = np.eye(3)  # e1 = x, e2 = y, e3 = z
EXTENTS = np.array([0.20, 0.10, 0.05])  # m
COM = np.array([0.1, -0.2, 0.3])


def equilateral(side: float = 0.05, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Equilateral fingertip triangle in a plane z = const, centroid at ``centre``."""
    r = side / np.sqrt(3.0)
    phi = np.radians([90.0, 210.0, 330.0])
    return np.asarray(centre) + r * np.c_[np.cos(phi), np.sin(phi), np.zeros(3)]


# --- 1 equilateralness ----------------------------------------------------------------------

def test_equilateral_triangle_gives_one():
    assert equilateralness(equilateral()) == pytest.approx(1.0)
    rotated = equilateral() @ np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    assert equilateralness(rotated + 5.0) == pytest.approx(1.0)


def test_right_isosceles_triangle():
    p = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float)
    # angles 90, 45, 45: 1 - (30 + 15 + 15) / 240
    assert equilateralness(p) == pytest.approx(0.75)


@pytest.mark.parametrize(
    "p",
    [
        [[0, 0, 0], [0.05, 0, 0], [0.1, 0, 0]],   # collinear
        [[0, 0, 0], [0.1, 0, 0], [0.1, 0, 0]],    # two coincident
        [[0.02, 0, 0]] * 3,                       # all coincident
    ],
)
def test_degenerate_triangles_give_zero(p):
    assert equilateralness(np.array(p, dtype=float)) == 0.0
    assert grasp_volume(np.array(p, dtype=float), [0.0, 0.0, 0.1]) == 0.0


def test_geometric_metrics_broadcast_over_grasps():
    tips = np.stack([equilateral(), equilateral(0.03)])
    assert equilateralness(tips).shape == (2,)
    assert grasp_volume(tips, np.zeros((2, 3))).shape == (2,)


# --- 2 grasp volume -------------------------------------------------------------------------

def test_grasp_volume_of_a_known_prism_in_cm3():
    p = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float)  # area 0.005 m^2
    palm = np.array([0.03, 0.03, -0.1])  # 0.1 m from the plane
    assert grasp_volume(p, palm) == pytest.approx(0.005 * 0.1 * 1e6)  # 500 cm^3
    assert grasp_volume(p, np.array([0.5, -2.0, -0.1])) == pytest.approx(500.0)  # height only
    assert grasp_volume(p, np.array([0.02, 0.02, 0.0])) == pytest.approx(0.0)  # palm in plane


def test_grasp_volume_is_not_clipped_at_the_thesis_maximum():
    p = 3 * np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float)
    assert grasp_volume(p, [0, 0, 0.3]) == pytest.approx(0.045 * 0.3 * 1e6)  # 13500 cm^3


# --- 3-5 hand posture -----------------------------------------------------------------------

def test_finger_extension_is_zero_open_and_one_closed():
    assert finger_extension(np.zeros(3)) == 0.0
    assert finger_extension(np.full(3, PROXIMAL_RANGE[1])) == pytest.approx(1.0)
    assert finger_extension([0.0, 1.22, 2.44]) == pytest.approx(0.5)
    assert finger_extension(np.full(3, 2.5)) == pytest.approx(1.0)  # overshoot clipped


def test_finger_spread_is_spread_over_pi():
    assert finger_spread(0.0) == 0.0
    assert finger_spread(np.pi / 2) == pytest.approx(0.5)
    assert finger_spread(np.pi) == pytest.approx(1.0)


def test_finger_limit_is_one_mid_range_and_zero_at_limits():
    mid_p = np.full(3, PROXIMAL_RANGE[1] / 2)
    mid_d = np.full(3, DISTAL_RANGE[1] / 2)
    assert finger_limit(mid_p, mid_d) == pytest.approx(1.0)
    assert finger_limit(np.zeros(3), np.zeros(3)) == pytest.approx(0.0)
    assert finger_limit(np.full(3, 2.44), np.full(3, 0.84)) == pytest.approx(0.0)
    # Three joints mid-range, three at a limit: 1 - 3/6.
    assert finger_limit(mid_p, np.zeros(3)) == pytest.approx(0.5)


# --- 6-7 symmetry ---------------------------------------------------------------------------

def test_grasp_centred_on_the_centre_of_mass_has_zero_symmetries():
    tips = equilateral(centre=COM)
    assert parallel_symmetry(tips, COM, AXES, EXTENTS) == pytest.approx(0.0, abs=1e-12)
    assert perpendicular_symmetry(tips, COM, AXES, EXTENTS) == pytest.approx(0.0, abs=1e-12)


def test_parallel_symmetry_is_the_offset_along_e1_over_its_extent():
    tips = equilateral(centre=COM + [0.05, 0.02, 0.0])  # 0.05 m along e1 (L1 = 0.2)
    assert parallel_symmetry(tips, COM, AXES, EXTENTS) == pytest.approx(0.25)
    far = equilateral(centre=COM + [0.5, 0.0, 0.0])
    assert parallel_symmetry(far, COM, AXES, EXTENTS) == 0.5  # saturates


def test_perpendicular_symmetry_divides_by_the_width_in_that_direction():
    along_e2 = equilateral(centre=COM + [0.03, 0.01, 0.0])
    assert perpendicular_symmetry(along_e2, COM, AXES, EXTENTS) == pytest.approx(0.01 / 0.10)
    along_e3 = equilateral(centre=COM + [0.0, 0.0, 0.01])
    assert perpendicular_symmetry(along_e3, COM, AXES, EXTENTS) == pytest.approx(0.01 / 0.05)
    diagonal = equilateral(centre=COM + [0.0, 0.01, 0.01])
    width = 0.10 / np.sqrt(2) + 0.05 / np.sqrt(2)
    assert perpendicular_symmetry(diagonal, COM, AXES, EXTENTS) == pytest.approx(
        np.sqrt(2) * 0.01 / width)


def test_symmetries_follow_rotated_axes():
    rot = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    axes = AXES @ rot.T  # rows are the rotated e1, e2, e3
    tips = equilateral(centre=COM) + 0.05 * axes[0]
    assert parallel_symmetry(tips, COM, axes, EXTENTS) == pytest.approx(0.25)
    assert perpendicular_symmetry(tips, COM, axes, EXTENTS) == pytest.approx(0.0, abs=1e-12)


# --- 8 volume enclosed ----------------------------------------------------------------------

def unit_cube_corners(lo=0.0, hi=1.0) -> np.ndarray:
    g = np.array([lo, hi])
    return np.array(np.meshgrid(g, g, g)).reshape(3, -1).T


def test_volume_enclosed_is_the_fraction_of_object_points_in_the_hand_hull():
    g = (np.arange(20) + 0.5) / 20  # cell centres of the unit cube
    grid = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T
    half = unit_cube_corners() * [0.5, 1.0, 1.0]  # the box x <= 0.5
    assert volume_enclosed(grid, half) == pytest.approx(0.5)
    assert volume_enclosed(grid, unit_cube_corners(-1.0, 2.0)) == 1.0
    assert volume_enclosed(grid, unit_cube_corners(2.0, 3.0)) == 0.0


def test_volume_enclosed_with_a_seeded_sampler():
    def sampler(n, rng):
        return rng.uniform(0.0, 1.0, size=(n, 3))

    hand = unit_cube_corners() * [0.25, 1.0, 1.0]
    a = volume_enclosed(sampler, hand, n_samples=20000, seed=7)
    assert a == volume_enclosed(sampler, hand, n_samples=20000, seed=7)
    assert a == pytest.approx(0.25, abs=0.02)


@pytest.mark.parametrize(
    "hand",
    [
        np.zeros((0, 3)),                                                      # no points
        np.eye(3),                                                             # three points
        np.c_[np.random.default_rng(2).normal(size=(10, 2)), np.zeros(10)],    # coplanar
        np.tile([[0.5, 0.5, 0.5]], (8, 1)),                                    # duplicates
    ],
)
def test_degenerate_hand_hulls_enclose_nothing(hand):
    assert volume_enclosed(np.random.default_rng(3).uniform(size=(100, 3)), hand) == 0.0


# --- 9 skewness, 10-11 wrench space ---------------------------------------------------------

def test_skewness_in_degrees():
    assert skewness([1.0, 0, 0], [2.0, 0, 0]) == pytest.approx(0.0)
    assert skewness([1.0, 0, 0], [-1.0, 0, 0]) == pytest.approx(180.0)
    assert skewness([0, 0, 1.0], [1.0, 0, 0]) == pytest.approx(90.0)
    assert skewness([1.0, 1.0, 0], [1.0, 0, 0]) == pytest.approx(45.0)
    with pytest.raises(ValueError):
        skewness([0.0, 0, 0], [1.0, 0, 0])


def test_wrench_metrics_export_no_force_closure_as_zero():
    assert epsilon_metric(-1.0) == 0.0
    assert epsilon_metric(0.3) == 0.3
    assert wrench_volume_metric(0.0) == 0.0
    np.testing.assert_allclose(epsilon_metric(np.array([-1.0, 0.2])), [0.0, 0.2])


# --- all eleven -----------------------------------------------------------------------------

def test_grasp_metrics_are_keyed_by_the_schema_names_in_order():
    m = grasp_metrics(
        equilateral(centre=COM), COM + [0, 0, -0.08], [0, 0, 1.0], COM, AXES, EXTENTS,
        spread=0.0, proximal=np.full(3, 1.22), distal=np.full(3, 0.42),
        gws_epsilon=-1.0, wrench_volume=0.0, enclosed_fraction=0.4,
    )
    assert tuple(m) == METRIC_NAMES
    assert m["equilateralness"] == pytest.approx(1.0)
    assert m["finger_extension"] == pytest.approx(0.5)
    assert m["finger_limit"] == pytest.approx(1.0)
    assert m["parallel_symmetry"] == pytest.approx(0.0, abs=1e-12)
    assert m["skewness"] == pytest.approx(90.0)
    assert m["epsilon"] == 0.0 and m["wrench_volume"] == 0.0
    assert m["volume_enclosed"] == 0.4


def test_grasp_metrics_reject_non_finite_inputs():
    with pytest.raises(ValueError, match="non-finite"):
        grasp_metrics(
            equilateral(), np.zeros(3), [0, 0, 1.0], COM, AXES, EXTENTS,
            spread=0.0, proximal=np.zeros(3), distal=np.zeros(3),
            gws_epsilon=np.nan, wrench_volume=0.0, enclosed_fraction=0.0,
        )


RANGES = {
    "equilateralness": (0.0, 1.0),
    "grasp_volume": (0.0, np.inf),
    "finger_extension": (0.0, 1.0),
    "finger_spread": (0.0, 1.0),
    "finger_limit": (0.0, 1.0),
    "parallel_symmetry": (0.0, 0.5),
    "perpendicular_symmetry": (0.0, 0.5),
    "volume_enclosed": (0.0, 1.0),
    "skewness": (0.0, 180.0),
    "epsilon": (0.0, np.inf),
    "wrench_volume": (0.0, np.inf),
}


def test_random_grasps_give_finite_metrics_within_their_ranges():
    rng = np.random.default_rng(4)
    object_points = rng.uniform(-0.05, 0.05, size=(500, 3))
    for i in range(300):
        tips = rng.normal(scale=0.05, size=(3, 3))
        if i % 10 == 0:
            tips[1] = tips[0]  # duplicate fingertip
        if i % 10 == 1:
            tips[2] = 2 * tips[1] - tips[0]  # collinear
        axes = np.linalg.qr(rng.normal(size=(3, 3)))[0].T
        extents = np.sort(rng.uniform(0.0, 0.3, size=3))[::-1]
        if i % 10 == 2:
            extents[1:] = 0.0  # a line-like object
        hand = rng.normal(scale=0.06, size=(int(rng.integers(0, 30)), 3))
        palm, approach, com = rng.normal(scale=0.05, size=(3, 3))
        m = grasp_metrics(
            tips, palm, approach, com, axes, extents,
            spread=rng.uniform(-0.2, 3.5), proximal=rng.uniform(-0.1, 2.6, size=3),
            distal=rng.uniform(-0.1, 1.0, size=3),
            gws_epsilon=rng.choice([-1.0, rng.uniform(0, 1)]), wrench_volume=rng.uniform(0, 2),
            enclosed_fraction=volume_enclosed(object_points, hand),
        )
        for name, value in m.items():
            lo, hi = RANGES[name]
            assert np.isfinite(value), name
            assert lo <= value <= hi, (name, value)
