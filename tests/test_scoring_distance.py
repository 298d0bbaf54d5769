"""Distance queries of object surfaces: the grids where reliable, exact mesh queries elsewhere,
and their error bound against trimesh. The grids and the exact queries themselves are assets
(tests/test_objects_sdf.py)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from graspsim.assets import objects
from graspsim.assets.geometry import inside_mesh
from graspsim.assets.mesh_distance import MeshDistance
from graspsim.assets.sdf import CACHE_FILE, SignedDistanceGrid
from graspsim.scoring.distance import SurfaceDistance, load_or_build_surface, object_surface

NAMES = objects.builtin_names()


def box_surface(spacing=0.005, margin=0.03):
    """A 10 x 6 x 4 cm box with coarse grids (fast to build), distances known in closed form."""
    mesh = trimesh.creation.box(extents=(0.10, 0.06, 0.04))
    exact = MeshDistance(mesh)
    fine = SignedDistanceGrid.from_mesh(mesh, spacing, margin, exact)
    far = SignedDistanceGrid.from_mesh(mesh, 4 * spacing, 0.2, exact)
    return mesh, SurfaceDistance(mesh, fine, far)


def test_box_distances_directions_and_sign_in_closed_form():
    _, surface = box_surface()
    points = np.array([
        [0.05 + 0.010, 0.0, 0.0],     # 10 mm off the +x face
        [0.0, 0.0, 0.02 + 0.025],     # 25 mm above the top
        [0.0, 0.0, 0.02 - 0.005],     # 5 mm inside, under the top face
        [0.0, -0.03 - 0.150, 0.0],    # 150 mm off -y: far grid
        [0.0, 0.0, 0.02 + 0.400],     # beyond both grids: mesh query
        [0.05, 0.0, 0.0],             # on the +x face
    ])
    q = surface.query(points)
    np.testing.assert_allclose(q.distance, [0.010, 0.025, 0.005, 0.150, 0.400, 0.0], atol=2e-4)
    inward = np.array([[-1, 0, 0], [0, 0, -1], [0, 0, -1], [0, 1, 0], [0, 0, -1], [-1, 0, 0]])
    np.testing.assert_allclose(q.direction, inward, atol=2e-3)
    assert q.inside.tolist() == [False, False, True, False, False, False]
    # the closest point lies on the surface in every case
    np.testing.assert_allclose(q.closest[[0, 1, 2]], [[0.05, 0, 0], [0, 0, 0.02], [0, 0, 0.02]],
                               atol=2e-4)


def test_a_surface_builds_its_grids_once_into_its_folder(tmp_path):
    mesh = trimesh.creation.box(extents=(0.04, 0.03, 0.02))
    surface, cached = load_or_build_surface(mesh, tmp_path, "block")
    assert not cached and (tmp_path / CACHE_FILE).is_file()
    again, cached = load_or_build_surface(mesh, tmp_path, "block")
    assert cached
    pts = np.array([[0.0, 0.0, 0.03], [0.05, 0.0, 0.0]])
    np.testing.assert_allclose(again.query(pts).distance, surface.query(pts).distance)


def near_points(mesh, n, rng):
    """Points around the surface: along the normal from -5 to +60 mm, and in the margin box."""
    surface_pts, faces = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 30)))
    offset = rng.uniform(-0.005, 0.060, size=n)
    lo, hi = mesh.bounds
    box = lo - 0.06 + rng.random((n // 2, 3)) * (hi - lo + 0.12)
    return np.concatenate([surface_pts + mesh.face_normals[faces] * offset[:, None], box])


@pytest.mark.parametrize("name", NAMES)
def test_distance_error_against_exact_closest_points_is_bounded(name):
    """Against trimesh's exact closest points: mean error below 0.1 mm, every error below
    1.5 mm (measured: mean 0.01-0.06 mm, max under 0.9 mm), directions 3 degrees on average,
    and the inside flag right wherever the point is more than 0.1 mm from the surface."""
    obj = objects.load(name)
    rng = np.random.default_rng(11)
    pts = near_points(obj.mesh, 300, rng)
    q = object_surface(obj).query(pts)
    closest, exact, _ = trimesh.proximity.closest_point(obj.mesh, pts)
    err_mm = np.abs(q.distance - exact) * 1000.0
    assert err_mm.mean() < 0.1
    assert err_mm.max() < 1.5
    inside = inside_mesh(obj.mesh.vertices, obj.mesh.faces, pts)
    clear = exact > 1e-4
    assert np.array_equal(q.inside[clear], inside[clear])
    ref = (closest - pts) * np.where(inside, -1.0, 1.0)[:, None]
    ref = ref[clear] / exact[clear, None]
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", ref, q.direction[clear]), -1, 1)))
    assert angle.mean() < 3.0
    np.testing.assert_allclose(np.linalg.norm(q.direction, axis=1), 1.0, atol=1e-9)


def test_touching_points_take_the_inward_normal():
    obj = objects.load("cereal_box")
    mesh = obj.mesh
    pts, faces = trimesh.sample.sample_surface(mesh, 50, seed=2)
    q = object_surface(obj).query(pts)
    assert q.distance.max() < 1e-9
    cos = np.einsum("ij,ij->i", q.direction, -mesh.face_normals[faces])
    assert np.all(cos > 1 - 1e-6)
