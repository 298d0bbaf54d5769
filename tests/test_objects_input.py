"""Mesh files as users bring them: scanned textured exports, formats, fragments, sets of objects."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from graspsim import objects
from graspsim.assets.mesh_input import read_mesh, single_body
from graspsim.assets.object_sets import read_set
from graspsim.cli import main
from graspsim.errors import MeshError

BOX = (0.06, 0.04, 0.1)


def _scanned_obj(path, extents=BOX, texture="scan_texture.png"):
    """A box as a scanner's textured OBJ export: every triangle with its own vertices (UV seams
    everywhere), a UV per corner, and a material file whose texture image does not exist."""
    box = trimesh.creation.box(extents)
    corners = box.vertices[box.faces].reshape(-1, 3)
    uv = np.random.default_rng(0).random((len(corners), 2))
    lines = [f"mtllib {path.stem}.mtl", "usemtl skin"]
    lines += [f"v {a:.6f} {b:.6f} {c:.6f}" for a, b, c in corners]
    lines += [f"vt {a:.6f} {b:.6f}" for a, b in uv]
    lines += [f"f {3 * i + 1}/{3 * i + 1} {3 * i + 2}/{3 * i + 2} {3 * i + 3}/{3 * i + 3}"
              for i in range(len(box.faces))]
    path.write_text("\n".join(lines) + "\n")
    path.with_suffix(".mtl").write_text(f"newmtl skin\nKd 1 1 1\nmap_Kd {texture}\n")
    return path


def _leftovers(root):
    return sorted(p.name for p in root.iterdir()) if root.exists() else []


def test_a_scanned_textured_obj_is_watertight_once_merged_by_position(tmp_path):
    src = _scanned_obj(tmp_path / "scan.obj")
    raw = trimesh.load_mesh(src, process=False)
    raw.merge_vertices()  # trimesh's default keeps vertices whose UVs differ: still open
    assert not raw.is_watertight
    mesh, notes = read_mesh(src)
    assert len(mesh.vertices) == 8 and mesh.is_watertight
    assert mesh.volume == pytest.approx(np.prod(BOX), rel=1e-9)
    assert any("texture" in n for n in notes) and any("merged by position" in n for n in notes)


def test_a_scanned_textured_obj_builds(tmp_path, user_objects):
    src = _scanned_obj(tmp_path / "Scanned Box.obj")
    model, report = objects.build_user_mesh(src, mass=0.2, grids=False)
    assert model.name == "scanned_box" and model.mesh.is_watertight
    assert model.volume == pytest.approx(np.prod(BOX), rel=1e-6)
    assert any("texture" in n for n in report["input_notes"])
    assert "merged by position" in (model.folder / "README.md").read_text()


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".glb", ".gltf", ".off", ".obj"])
def test_every_format_trimesh_reads_gives_the_same_solid(tmp_path, suffix):
    src = tmp_path / f"box{suffix}"
    trimesh.creation.box(BOX).export(src)
    mesh, _ = read_mesh(src)
    assert mesh.is_watertight and len(mesh.vertices) == 8
    assert mesh.volume == pytest.approx(np.prod(BOX), rel=1e-6)  # STL stores float32


def test_an_unknown_format_is_refused_with_the_formats(tmp_path):
    src = tmp_path / "box.3ds"
    src.write_bytes(b"\0" * 64)
    with pytest.raises(MeshError, match=r"\.obj, \.stl, \.ply, \.glb, \.gltf, \.off.*convert"):
        read_mesh(src)


def test_two_solids_are_refused_and_nothing_is_written(tmp_path, user_objects):
    a = trimesh.creation.box(BOX)
    b = trimesh.creation.box(BOX).apply_translation((0.2, 0.0, 0.0))
    src = tmp_path / "pair.stl"
    trimesh.util.concatenate([a, b]).export(src)
    with pytest.raises(MeshError, match=r"2 separate solids \(50%, 50%.*own file"):
        objects.build_user_mesh(src, mass=0.2)
    assert _leftovers(user_objects) == []


def test_loose_fragments_are_dropped_with_a_note():
    body = trimesh.creation.box(BOX)
    crumb = trimesh.creation.box((0.005, 0.005, 0.005)).apply_translation((0.1, 0.0, 0.0))
    mesh = trimesh.util.concatenate([body, crumb])
    kept, notes = single_body(mesh, "scan")
    assert kept.volume == pytest.approx(np.prod(BOX), rel=1e-9)
    share = 0.005 ** 3 / (np.prod(BOX) + 0.005 ** 3)
    assert notes == [f"1 loose fragment dropped ({share:.2%} of the volume, each under 1%)"]
    one, none = single_body(body, "box")
    assert one is body and none == []


def test_a_3_m_mesh_gets_advice_that_fits_its_size(tmp_path, user_objects):
    src = tmp_path / "big.stl"
    trimesh.creation.box((3.0, 1.0, 1.0)).export(src)
    with pytest.raises(MeshError) as err:
        objects.build_user_mesh(src, mass=0.2)
    text = str(err.value)
    assert "centimetres pass --scale 0.01 (-> 30 mm)" in text
    assert "inches pass --scale 0.0254 (-> 76 mm)" in text
    assert "--scale 0.001" not in text  # 3 mm is no graspable object


def _set_folder(tmp_path):
    folder = tmp_path / "scans"
    (folder / "tall_box").mkdir(parents=True)
    _scanned_obj(folder / "flat_box.obj", extents=(0.08, 0.06, 0.03))
    trimesh.creation.box((0.04, 0.04, 0.12)).export(folder / "tall_box" / "scan_001.ply")
    trimesh.creation.box((50.0, 30.0, 20.0)).export(folder / "brick_mm.stl")
    return folder


def test_a_set_builds_from_a_folder_and_a_csv(tmp_path, user_objects, capsys):
    folder = _set_folder(tmp_path)
    masses = tmp_path / "masses.csv"
    masses.write_text("name,mass,scale,material,file\n"
                      "flat_box,0.15,,cardboard,\n"
                      "tall_box,0.25,,,\n"
                      "brick,0.05,0.001,plastic,brick_mm.stl\n")
    assert main(["objects", "build", "--set", str(folder), "--masses", str(masses),
                 "--json"]) == 0
    built = json.loads(capsys.readouterr().out)["objects"]
    assert [b["name"] for b in built] == ["flat_box", "tall_box", "brick"]
    assert [b["mass"] for b in built] == [0.15, 0.25, 0.05]
    assert objects.load("brick").extents.max() == pytest.approx(0.05, rel=1e-6)
    assert objects.load("flat_box").material == "cardboard"
    assert set(objects.user_names()) == {"flat_box", "tall_box", "brick"}
    # cached as a single build is: the same command again rebuilds nothing
    assert main(["objects", "build", "--set", str(folder), "--masses", str(masses),
                 "--json"]) == 0
    assert all(b["build"]["cached"] for b in json.loads(capsys.readouterr().out)["objects"])


@pytest.mark.parametrize("csv_text, message", [
    ("name,weight\nflat_box,0.1\n", "missing mass; unknown weight"),
    ("name,mass\nflat_box,heavy\n", "line 2: mass \\(kg\\) 'heavy' is not a number"),
    ("name,mass\nflat_box,0.1\nflat_box,0.2\n", "line 3: 'flat_box' is listed twice"),
    ("name,mass\nsoda_can,0.1\n", "built-in object's name"),
    ("name,mass,material\nflat_box,0.1,jelly\n", "unknown material 'jelly'"),
    ("name,mass\nflat_box,0.1\nghost,0.1\n", "line 3: no mesh for 'ghost'"),
    ("name,mass\n", "no objects listed"),
])
def test_a_bad_set_row_builds_nothing(tmp_path, user_objects, csv_text, message):
    folder = _set_folder(tmp_path)
    masses = tmp_path / "masses.csv"
    masses.write_text(csv_text)
    with pytest.raises(MeshError, match=message):
        read_set(folder, masses)
    assert main(["objects", "build", "--set", str(folder), "--masses", str(masses)]) == 2
    assert _leftovers(user_objects) == []


def test_a_bad_mesh_later_in_a_set_builds_nothing(tmp_path, user_objects, capsys):
    folder = _set_folder(tmp_path)
    a = trimesh.creation.box(BOX)
    pair = trimesh.util.concatenate([a, a.copy().apply_translation((0.2, 0, 0))])
    pair.export(folder / "pair.stl")
    masses = tmp_path / "masses.csv"
    masses.write_text("name,mass\nflat_box,0.15\npair,0.2\n")
    assert main(["objects", "build", "--set", str(folder), "--masses", str(masses)]) == 2
    assert "2 separate solids" in capsys.readouterr().err
    assert _leftovers(user_objects) == []


def test_set_arguments_go_together(tmp_path, capsys):
    assert main(["objects", "build", "--set", str(tmp_path)]) == 2
    assert "go together" in capsys.readouterr().err
    assert main(["objects", "build", "--set", str(tmp_path), "--masses", "m.csv",
                 "--mass", "0.1"]) == 2
    assert "CSV columns" in capsys.readouterr().err


def test_a_mesh_in_many_small_pieces_is_refused():
    cubes = [trimesh.creation.box((0.01, 0.01, 0.01)).apply_translation((0.02 * i, 0, 0))
             for i in range(150)]
    with pytest.raises(MeshError, match="in 150 pieces and the largest holds only 1%"):
        single_body(trimesh.util.concatenate(cubes), "debris")
    body = trimesh.creation.box(BOX)
    crumbs = [trimesh.creation.box((0.01, 0.01, 0.01)).apply_translation((0.1 + 0.015 * i, 0, 0))
              for i in range(30)]  # each 0.3% of the volume, 11% together
    with pytest.raises(MeshError, match="in 31 pieces"):
        single_body(trimesh.util.concatenate([body, *crumbs]), "scan")


def test_a_hollow_object_keeps_its_inner_shell():
    outer = trimesh.creation.box((0.08, 0.08, 0.08))
    cavity = trimesh.creation.box((0.06, 0.06, 0.06))
    cavity.invert()  # the cavity's wall faces inward: a closed hollow solid
    hollow = trimesh.util.concatenate([outer, cavity])
    kept, notes = single_body(hollow, "hollow")
    assert len(kept.faces) == len(hollow.faces)
    assert kept.volume == pytest.approx(0.08 ** 3 - 0.06 ** 3, rel=1e-9)
    assert notes == ["1 inner shell kept (the walls of a cavity inside the object)"]


def test_scale_advice_without_a_fitting_unit(tmp_path, user_objects):
    src = tmp_path / "huge.stl"
    trimesh.creation.box((5000.0, 10.0, 10.0)).export(src)
    with pytest.raises(MeshError, match=r"No common unit \(mm, cm, inch\) gives it a graspable "
                                        r"size: pass the factor"):
        objects.build_user_mesh(src, mass=0.2)
    src = tmp_path / "long_mm.stl"
    trimesh.creation.box((1500.0, 10.0, 10.0)).export(src)  # 1.5 m in millimetres still builds
    with pytest.raises(MeshError, match=r"millimetres pass --scale 0.001 \(-> 1500 mm\)"):
        objects.build_user_mesh(src, mass=0.2)


def test_set_csv_from_a_spreadsheet(tmp_path, user_objects, capsys):
    """Excel's UTF-8 CSV (a byte-order mark), blank lines, an upper-case suffix."""
    folder = tmp_path / "scans"
    folder.mkdir()
    trimesh.creation.box(BOX).export(folder / "jar.STL")
    masses = tmp_path / "masses.csv"
    masses.write_bytes("\ufeffname,mass\n\njar,0.3\n\n,\nJar Lid,0.1\n".encode())
    with pytest.raises(MeshError, match=r"line 6: object name 'Jar Lid' .* \(for example "
                                        r"'jar_lid'\)"):
        read_set(folder, masses)
    masses.write_bytes("\ufeffname,mass\n\njar,0.3\n".encode())
    (entry,) = read_set(folder, masses)
    assert entry.name == "jar" and entry.path.name == "jar.STL"
    masses.write_text("name,mass\n", encoding="utf-16")
    with pytest.raises(MeshError, match="not UTF-8 text"):
        read_set(folder, masses)
    masses.write_text("name,mass,file\njar,0.3,../outside.stl\n")
    with pytest.raises(MeshError, match="outside"):
        read_set(folder, masses)
    assert main(["objects", "build", "--set", str(folder), "--masses", str(masses),
                 "--material", "metal"]) == 2
    assert "--material" in capsys.readouterr().err
