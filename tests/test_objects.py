"""The nine thesis objects: meshes, decomposition fidelity, MJCF, and resting on a table."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from graspsim import objects
from graspsim.assets import geometry, physical, shapes
from graspsim.assets.catalog import CATALOG
from graspsim.assets.decompose import DecompositionParams, run_coacd

NAMES = objects.builtin_names()
NON_CONVEX = ["pitcher", "coil", "martini_glass", "soap_dispenser"]


def test_the_nine_thesis_objects_are_registered():
    assert NAMES == ["cd_case", "cereal_box", "coil", "pitcher", "remote", "soap_dispenser",
                     "soda_can", "water_bottle", "martini_glass"]


@pytest.mark.parametrize("name", NAMES)
def test_mesh_is_watertight_with_the_stated_size(name):
    mesh = shapes.BUILDERS[name]()
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0
    stated = np.asarray(CATALOG[name].size_mm) / 1000.0
    np.testing.assert_allclose(mesh.extents, stated, rtol=0.05)
    # the committed source mesh is the one the builder makes (rounded to 0.1 micron)
    model = objects.load(name)
    np.testing.assert_allclose(model.mesh.vertices, np.round(mesh.vertices, 7), atol=2e-7)


@pytest.mark.parametrize("name", NAMES)
def test_decomposition_fidelity_by_sampling(name):
    model = objects.load(name)
    fid = geometry.decomposition_fidelity(model.mesh.vertices, model.mesh.faces, model.hulls,
                                          n_points=30_000, seed=1)
    assert fid["points_in_mesh"] > 1000
    assert fid["inside_covered"] >= 0.97
    assert fid["outside_extra"] <= 0.05
    assert all(len(h) <= 64 for h in model.hulls)
    if name in NON_CONVEX:
        assert len(model.hulls) >= 3


def test_pitcher_handle_keeps_its_hole():
    model = objects.load("pitcher")
    hole = np.array([[-0.071, 0.0, 0.115]])  # between the body wall (x=-59 mm) and the handle
    assert not geometry.inside_mesh(model.mesh.vertices, model.mesh.faces, hole)[0]
    assert not geometry.inside_hulls(model.hulls, hole)[0]
    # and the handle itself is solid collision geometry
    handle = np.array([[-0.092, 0.0, 0.115]])
    assert geometry.inside_hulls(model.hulls, handle)[0]


def test_inside_mesh_agrees_with_trimesh_ray_tests():
    mesh = shapes.pitcher()
    pts = np.random.default_rng(3).uniform(mesh.bounds[0], mesh.bounds[1], size=(1500, 3))
    ours = geometry.inside_mesh(mesh.vertices, mesh.faces, pts)
    theirs = mesh.contains(pts)
    assert 0.2 < ours.mean() < 0.8
    assert (ours != theirs).sum() <= 1  # a point within 1e-7 m of the surface may differ


@pytest.mark.parametrize("name", NAMES)
def test_mjcf_has_one_collision_geom_per_part_and_the_mesh_inertia(name):
    model = objects.load(name)
    m = mujoco.MjModel.from_xml_path(str(model.mjcf))
    body = m.body(name).id
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body]
    collision = [g for g in geoms if m.geom_contype[g] or m.geom_conaffinity[g]]
    visual = [g for g in geoms if g not in collision]
    assert len(collision) == len(model.part_files)
    assert len(visual) == 1 and m.geom_group[visual[0]] == 2
    assert all(m.geom_group[g] == 3 for g in collision)
    assert m.body_mass[body] == pytest.approx(model.mass)
    # inertia of the compiled body equals the watertight mesh's, not the hulls'
    com, inertia = physical.inertia_about_com(model.mesh, model.mass)
    np.testing.assert_allclose(np.sort(m.body_inertia[body]), np.sort(np.linalg.eigvalsh(inertia)),
                               rtol=1e-5)
    np.testing.assert_allclose(model.com, com, atol=1e-9)


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(data.warning[i].number)
            for i in range(len(data.warning)) if data.warning[i].number}


@pytest.mark.parametrize("name", NAMES)
def test_object_rests_on_a_table(name):
    """2 s on the floor from the resting pose: no warning, no deep penetration, no drift."""
    model = objects.load(name)
    m = mujoco.MjModel.from_xml_path(str(model.scene))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    start = d.qpos[:3].copy()
    deepest = 0.0
    for _ in range(int(round(2.0 / m.opt.timestep))):
        mujoco.mj_step(m, d)
        if d.ncon:
            deepest = min(deepest, float(d.contact.dist[: d.ncon].min()))
    assert _warnings(d) == {}
    assert np.all(np.isfinite(d.qpos))
    assert d.ncon > 0  # still standing on the floor
    assert -deepest < 1e-3
    assert np.linalg.norm(d.qpos[:3] - start) < 5e-3


def test_principal_axes_of_a_box_follow_its_extents():
    box = trimesh.creation.box(extents=[0.1, 0.3, 0.2])
    com, inertia = physical.inertia_about_com(box, 1.0)
    axes, extents = physical.principal_axes(box, inertia, com)
    np.testing.assert_allclose(extents, [0.3, 0.2, 0.1], atol=1e-9)
    np.testing.assert_allclose(abs(axes), [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-9)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    # solid box: I_xx = m (b^2 + c^2) / 12
    assert inertia[0, 0] == pytest.approx((0.3**2 + 0.2**2) / 12)


def test_resting_pose_of_a_tipped_box_lies_on_a_face():
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.05])
    tilt = trimesh.transformations.rotation_matrix(0.3, [1, 0, 0])
    box.apply_transform(tilt)
    pos, quat = physical.resting_pose(box.vertices, box.center_mass)
    rot = trimesh.transformations.quaternion_matrix(quat)[:3, :3]
    rested = box.vertices @ rot.T + pos
    assert rested[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    # four vertices on the table, the undone tilt of 0.3 rad is the smallest rotation
    assert np.sum(abs(rested[:, 2]) < 1e-9) == 4
    assert 2 * np.arccos(min(1.0, abs(quat[0]))) == pytest.approx(0.3, abs=1e-9)
    com = rot @ box.center_mass + pos
    np.testing.assert_allclose(com[:2], 0.0, atol=1e-12)


def test_coacd_is_seeded_and_parts_obey_the_vertex_limit():
    """Two runs on an L-shaped solid give the same parts; a long cylinder is split to fit."""
    l_shape = trimesh.boolean.union(
        [trimesh.creation.box([0.1, 0.02, 0.02]),
         trimesh.creation.box([0.02, 0.1, 0.02], transform=trimesh.transformations
                              .translation_matrix([0.04, 0.04, 0.0]))], engine="manifold")
    params = DecompositionParams()
    first, second = run_coacd(l_shape, params), run_coacd(l_shape, params)
    assert len(first) >= 2 and len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(np.sort(a.vertices, axis=0), np.sort(b.vertices, axis=0))
    rod = trimesh.creation.cylinder(radius=0.03, height=0.2, sections=96)
    rings = np.concatenate([rod.vertices, rod.vertices * [1, 1, 0]])  # three rings of 96
    from graspsim.assets.decompose import representable_hulls

    pieces = representable_hulls(rings, 64, keep=0.98)
    assert all(len(p) <= 64 for p in pieces)
    kept = sum(trimesh.convex.convex_hull(p).volume for p in pieces)
    assert kept >= 0.98 * trimesh.convex.convex_hull(rings).volume


def test_the_build_key_moves_with_every_physical_input(monkeypatch):
    """A changed friction, GraspIt! coefficient, mass or scale re-derives the object folder (its
    model.xml carries the friction), so a catalog edit cannot leave stale files in use."""
    import dataclasses

    from graspsim.assets import catalog
    from graspsim.assets.objects import _build_key, prepare_mesh

    spec = catalog.CATALOG["soda_can"]
    mesh = prepare_mesh(spec.builder(), spec.name)
    key = _build_key(mesh, spec)
    assert _build_key(mesh, spec) == key
    assert _build_key(mesh, dataclasses.replace(spec, mass=spec.mass * 1.1)) != key
    assert _build_key(mesh, dataclasses.replace(spec, scale=2.0)) != key
    monkeypatch.setitem(catalog.PAD_FRICTION, spec.material, spec.friction * 1.1)
    assert _build_key(mesh, spec) != key
    monkeypatch.undo()
    monkeypatch.setitem(catalog.GRASPIT_MU, spec.graspit_material, spec.graspit_mu * 1.1)
    assert _build_key(mesh, spec) != key
