"""User meshes through the same pipeline, the build cache, and the ``graspsim objects`` CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from graspsim import objects
from graspsim.cli import main
from graspsim.errors import MeshError, UnknownObjectError


def _mug(path, scale=1.0):
    """A mug-like solid (cylinder with a handle), metres times ``scale``, written as STL."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=32)
    handle = trimesh.creation.torus(major_radius=0.03, minor_radius=0.007)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.045, 0.0, 0.0])
    mesh = trimesh.boolean.union([body, handle], engine="manifold")
    mesh.apply_scale(scale)
    mesh.export(path)
    return mesh


def _leftovers(root):
    return sorted(p.name for p in root.iterdir()) if root.exists() else []


def test_user_mesh_builds_like_a_builtin_and_is_loadable_by_name(tmp_path, user_objects):
    src = tmp_path / "Mug.stl"
    _mug(src)
    model, report = objects.build_user_mesh(src, mass=0.3, grids=False)
    assert model.name == "mug" and not model.builtin and not report["cached"]
    assert model.folder == user_objects / "mug"
    for f in ["mug.obj", "model.xml", "scene.xml", "object.json", "README.md",
              "decomposition.json"]:
        assert (model.folder / f).is_file()
    assert model.mass == 0.3 and model.fidelity["inside_covered"] >= 0.97
    assert objects.load("mug").folder == model.folder
    assert "mug" in objects.user_names()
    # second build: the cache; a changed mesh: rebuilt, CoACD included
    again, report = objects.build_user_mesh(src, mass=0.3, grids=False)
    assert report["cached"]
    _mug(src, scale=1.1)
    _, report = objects.build_user_mesh(src, mass=0.3, grids=False)
    assert not report["cached"] and not report["coacd_cached"]
    # a changed mass re-derives the folder but reuses the decomposition
    _, report = objects.build_user_mesh(src, mass=0.4, grids=False)
    assert not report["cached"] and report["coacd_cached"]
    assert objects.load("mug").mass == 0.4


def test_a_rebuild_keeps_the_reference_grasps_of_every_hand(tmp_path, user_objects):
    src = tmp_path / "block.stl"
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(src)
    model, _ = objects.build_user_mesh(src, mass=0.1, grids=False)
    for name in ("grasps.json", "grasps_parallel_jaw.json"):
        (model.folder / name).write_text(f'{{"{name}": []}}')
    model, report = objects.build_user_mesh(src, mass=0.2, grids=False)
    assert not report["cached"]
    for name in ("grasps.json", "grasps_parallel_jaw.json"):
        assert (model.folder / name).read_text() == f'{{"{name}": []}}'


def test_a_mesh_with_a_small_hole_is_repaired(tmp_path, user_objects):
    box = trimesh.creation.box(extents=[0.06, 0.05, 0.04])
    box.update_faces(np.arange(len(box.faces)) != 0)  # drop one triangle
    assert not box.is_watertight
    src = tmp_path / "open_box.stl"
    box.export(src)
    model, _ = objects.build_user_mesh(src, mass=0.1, grids=False)
    assert model.mesh.is_watertight
    assert model.volume == pytest.approx(0.06 * 0.05 * 0.04, rel=1e-6)


def test_a_mesh_that_cannot_be_closed_is_refused_and_nothing_is_written(tmp_path, user_objects):
    tube = trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.05, sections=32)
    tube.update_faces(tube.face_normals[:, 2] < 0.5)  # remove the whole top ring: a big hole
    src = tmp_path / "open_tube.obj"
    tube.export(src)
    with pytest.raises(MeshError, match="not watertight.*close the holes"):
        objects.build_user_mesh(src, mass=0.1)
    assert _leftovers(user_objects) == []


def test_a_zero_volume_mesh_is_refused(tmp_path, user_objects):
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]],
                           faces=[[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]], process=False)
    src = tmp_path / "flat.obj"
    flat.export(src)
    with pytest.raises(MeshError, match="degenerate"):
        objects.build_user_mesh(src, mass=0.1)
    assert _leftovers(user_objects) == []


def test_a_mesh_in_millimetres_is_refused_with_the_scale_advice(tmp_path, user_objects):
    src = tmp_path / "mug_mm.stl"
    in_metres = _mug(src, scale=1000.0).extents / 1000.0  # written in millimetres
    with pytest.raises(MeshError, match=r"--scale 0\.001"):
        objects.build_user_mesh(src, mass=0.3)
    assert _leftovers(user_objects) == []
    model, _ = objects.build_user_mesh(src, mass=0.3, scale=0.001, grids=False)
    np.testing.assert_allclose(model.extents, in_metres, rtol=1e-6)


def test_bad_arguments_are_refused_with_the_fix(tmp_path, user_objects):
    src = tmp_path / "mug.stl"
    _mug(src)
    with pytest.raises(MeshError, match="--mass"):
        objects.build_user_mesh(src, mass=-1.0)
    with pytest.raises(MeshError, match="built-in"):
        objects.build_user_mesh(src, mass=0.3, name="soda_can")
    with pytest.raises(MeshError, match="no such mesh file"):
        objects.build_user_mesh(tmp_path / "missing.stl", mass=0.3)
    with pytest.raises(UnknownObjectError, match="known objects are cd_case"):
        objects.load("sodacan")
    with pytest.raises(UnknownObjectError, match="graspsim objects build"):
        objects.load(str(src))
    assert _leftovers(user_objects) == []


def test_cli_list_show_and_build(tmp_path, user_objects, capsys):
    assert main(["objects", "list", "--json"]) == 0
    names = [o["name"] for o in json.loads(capsys.readouterr().out)["objects"]]
    assert names[:9] == objects.builtin_names()

    assert main(["objects", "show", "soda_can", "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    for key in ["name", "mass", "volume", "extents", "parts", "inside_covered",
                "outside_extra", "mjcf"]:
        assert key in shown
    assert shown["name"] == "soda_can" and shown["mass"] == 0.35 and shown["parts"] >= 1

    assert main(["objects", "build", "soda_can", "remote", "--json"]) == 0
    built = json.loads(capsys.readouterr().out)["objects"]
    assert [b["name"] for b in built] == ["soda_can", "remote"]

    src = tmp_path / "cup.stl"  # a small box: the CLI build makes its distance grids too
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(src)
    assert main(["objects", "build", str(src), "--mass", "0.3", "--name", "cup", "--json"]) == 0
    cup = json.loads(capsys.readouterr().out)["objects"][0]
    assert cup["name"] == "cup" and cup["build"]["grids_cached"] is False
    assert main(["objects", "build", str(src)]) == 2
    assert "--mass" in capsys.readouterr().err
    assert main(["objects", "show", "nonesuch"]) == 2
    assert "unknown object 'nonesuch'" in capsys.readouterr().err
