"""The distance assets of an object: exact closest points on its mesh and its signed-distance grids
(``sdf.npz``), built with the object, cached by key, rebuilt lazily where missing."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from graspsim.assets import objects, sdf
from graspsim.assets.mesh_distance import MeshDistance, closest_points_on_triangles
from graspsim.assets.sdf import (
    CACHE_FILE,
    SignedDistanceGrid,
    grid_key,
    load_grids,
    load_or_build_grids,
    save_grids,
)

NAMES = objects.builtin_names()


def test_triangle_closest_points_match_trimesh():
    rng = np.random.default_rng(0)
    tri = rng.normal(size=(5000, 3, 3))
    pts = rng.normal(size=(5000, 3)) * 2.0
    ours = closest_points_on_triangles(pts, tri)
    theirs = trimesh.triangles.closest_point(tri, pts)
    assert np.abs(ours - theirs).max() < 1e-12


def test_degenerate_triangle_gives_a_point_on_it():
    tri = np.array([[[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]]])
    out = closest_points_on_triangles(np.array([[0.5, 1.0, 0.0]]), tri)
    assert np.all(np.isfinite(out))
    assert out[0, 1] == 0.0 and out[0, 2] == 0.0


def test_mesh_distance_agrees_with_trimesh_on_the_coil():
    mesh = objects.load("coil").mesh  # 4508 small triangles, many near-equidistant candidates
    rng = np.random.default_rng(3)
    pts, faces = trimesh.sample.sample_surface(mesh, 400, seed=3)
    pts = pts + mesh.face_normals[faces] * rng.uniform(-0.005, 0.060, size=400)[:, None]
    _, ours, _ = MeshDistance(mesh).closest(pts)
    _, exact, _ = trimesh.proximity.closest_point(mesh, pts)
    assert np.abs(ours - exact).max() < 5e-4
    assert np.median(np.abs(ours - exact)) < 1e-12


def test_grids_round_trip_through_the_cache_file_byte_for_byte(tmp_path):
    mesh = trimesh.creation.box(extents=(0.10, 0.06, 0.04))
    exact = MeshDistance(mesh)
    grids = {"fine": SignedDistanceGrid.from_mesh(mesh, 0.01, 0.02, exact),
             "far": SignedDistanceGrid.from_mesh(mesh, 0.04, 0.2, exact)}
    save_grids(tmp_path / "a.npz", "k", grids)
    save_grids(tmp_path / "b.npz", "k", grids)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    key, loaded = load_grids(tmp_path / "a.npz")
    assert key == "k"
    for name, grid in grids.items():
        np.testing.assert_allclose(loaded[name].values, grid.values, atol=1e-5)
        np.testing.assert_allclose(loaded[name].origin, grid.origin)


def test_grids_are_built_once_into_the_folder_or_else_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GRASPSIM_CACHE_DIR", str(tmp_path / "cache"))
    mesh = trimesh.creation.box(extents=(0.04, 0.03, 0.02))
    grids, cached = load_or_build_grids(mesh, tmp_path, "block")
    assert not cached and set(grids) == {"fine", "far"}
    assert load_grids(tmp_path / CACHE_FILE)[0] == grid_key(mesh)
    again, cached = load_or_build_grids(mesh, tmp_path, "block")
    assert cached
    for name in ("fine", "far"):  # built or read, the same grids: the same scores either way
        np.testing.assert_array_equal(again[name].values, grids[name].values)
    assert sdf.refresh_grids(mesh, tmp_path, "block")
    # no folder (or none that can be written): the user cache, keyed by name and key
    assert sdf.grid_cache_dir() == tmp_path / "cache" / "sdf"
    _, cached = load_or_build_grids(mesh, None, "block")
    assert not cached
    assert (tmp_path / "cache" / "sdf" / f"block-{grid_key(mesh)}.npz").is_file()
    assert load_or_build_grids(mesh, None, "block")[1]


def test_a_stale_grid_file_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("GRASPSIM_CACHE_DIR", str(tmp_path / "cache"))
    mesh = trimesh.creation.box(extents=(0.04, 0.03, 0.02))
    load_or_build_grids(mesh, tmp_path, "block")
    other = trimesh.creation.box(extents=(0.05, 0.03, 0.02))
    assert not sdf.refresh_grids(other, tmp_path, "block")
    assert load_grids(tmp_path / CACHE_FILE)[0] == grid_key(other)


def test_building_an_object_builds_its_grids_and_refreshes_missing_ones(tmp_path, user_objects):
    src = tmp_path / "block.stl"
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(src)
    model, report = objects.build_user_mesh(src, mass=0.1)
    assert not report["grids_cached"]
    assert load_grids(model.folder / CACHE_FILE)[0] == grid_key(model.mesh)
    _, report = objects.build_user_mesh(src, mass=0.1)
    assert report["cached"] and report["grids_cached"]
    # an older folder without grids: the (cached) build adds them
    (model.folder / CACHE_FILE).unlink()
    _, report = objects.build_user_mesh(src, mass=0.1)
    assert report["cached"] and not report["grids_cached"]
    assert (model.folder / CACHE_FILE).is_file()
    # a rebuild (another mass) keeps the current grids
    _, report = objects.build_user_mesh(src, mass=0.2)
    assert not report["cached"] and report["grids_cached"]


@pytest.mark.parametrize("name", NAMES)
def test_builtin_grid_cache_matches_the_mesh(name):
    obj = objects.load(name)
    key, _ = load_grids(obj.folder / CACHE_FILE)
    assert key == grid_key(obj.mesh), (
        f"objects/{name}/{CACHE_FILE} is stale: run 'graspsim objects build {name}' to rebuild "
        "it, then commit it")
