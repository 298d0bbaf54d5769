"""Building a whole set of user objects: a folder of meshes and a CSV of names, masses, scales.

``graspsim objects build --set FOLDER --masses FILE.csv``. The CSV has a header row with the
columns ``name`` and ``mass`` (kg), and optionally ``scale`` (file units to metres, default 1),
``material`` (plastic, cardboard, metal, glass; default plastic) and ``file`` (the mesh's path,
relative to FOLDER). Without ``file`` an object's mesh is found by its name: ``FOLDER/NAME.EXT``
or the one mesh file inside ``FOLDER/NAME/`` (EXT one of :data:`MESH_FORMATS`). Every row is
checked, and every file found, before anything is built, so a bad row builds nothing; each object
is then built (and cached) exactly as ``graspsim objects build FILE`` builds it.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from graspsim.assets.catalog import CATALOG, PAD_FRICTION
from graspsim.assets.mesh_input import MESH_FORMATS
from graspsim.errors import MeshError

COLUMNS = ("name", "mass", "scale", "material", "file")


@dataclass(frozen=True)
class SetEntry:
    """One row of the set: what ``build_user_mesh`` gets."""

    name: str
    path: Path
    mass: float
    scale: float = 1.0
    material: str = "plastic"


def _number(text: str, what: str, where: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise MeshError(f"{where}: {what} {text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise MeshError(f"{where}: {what} must be a positive number, got {text!r}")
    return value


def _find_mesh(folder: Path, name: str, where: str) -> Path:
    found = sorted(p for p in folder.iterdir()
                   if p.is_file() and p.stem == name and p.suffix.lower() in MESH_FORMATS)
    sub = folder / name
    if sub.is_dir():
        found += sorted(p for p in sub.iterdir() if p.suffix.lower() in MESH_FORMATS)
    if len(found) == 1:
        return found[0]
    if not found:
        raise MeshError(f"{where}: no mesh for {name!r}: put {name}.obj (or another of "
                        f"{', '.join(MESH_FORMATS)}) in {folder} or one mesh in {sub}/, or name "
                        "the file in a 'file' column")
    raise MeshError(f"{where}: {len(found)} meshes could be {name!r} "
                    f"({', '.join(str(p) for p in found)}): keep one, or name it in a 'file' "
                    "column")


def read_set(folder: str | os.PathLike, masses: str | os.PathLike) -> list[SetEntry]:
    """Check the CSV ``masses`` against ``folder``; the entries to build, in the CSV's order."""
    folder, masses = Path(folder).expanduser(), Path(masses).expanduser()
    if not folder.is_dir():
        raise MeshError(f"--set {folder}: no such folder")
    if not masses.is_file():
        raise MeshError(f"--masses {masses}: no such file (a CSV with the columns name, mass "
                        "and optionally scale, material, file)")
    try:
        with open(masses, newline="", encoding="utf-8-sig") as handle:
            reader = csv.DictReader(handle)
            header = [c.strip() for c in (reader.fieldnames or [])]
            missing = [c for c in ("name", "mass") if c not in header]
            unknown = [c for c in header if c not in COLUMNS]
            twice = sorted({c for c in header if header.count(c) > 1})
            if missing or unknown or twice:
                raise MeshError(
                    f"{masses}: the header must name the columns name and mass (and may name "
                    "scale, material, file), each once; " + "; ".join(
                        ([f"missing {', '.join(missing)}"] if missing else [])
                        + ([f"unknown {', '.join(unknown)}"] if unknown else [])
                        + ([f"repeated {', '.join(twice)}"] if twice else [])))
            rows = []
            for row in reader:
                values = {k.strip(): (v or "").strip() for k, v in row.items()
                          if isinstance(k, str)}
                if any(values.values()):  # blank lines and rows of commas are skipped
                    rows.append((reader.line_num, values))
    except UnicodeDecodeError:
        raise MeshError(f"{masses}: not UTF-8 text; save it as 'CSV UTF-8'") from None
    if not rows:
        raise MeshError(f"{masses}: no objects listed (one row per object after the header)")
    entries, seen = [], set()
    for line, row in rows:
        where = f"{masses} line {line}"
        name = row.get("name", "")
        if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
            hint = re.sub(r"[^a-z0-9_]+", "_", name.lower()).strip("_")
            raise MeshError(f"{where}: object name {name!r} must be lower-case letters, digits "
                            "and _, starting with a letter"
                            + (f" (for example {hint!r})" if re.fullmatch(r"[a-z][a-z0-9_]*",
                                                                         hint) else ""))
        if name in CATALOG:
            raise MeshError(f"{where}: {name!r} is a built-in object's name: choose another")
        if name in seen:
            raise MeshError(f"{where}: {name!r} is listed twice")
        seen.add(name)
        mass = _number(row.get("mass", ""), "mass (kg)", where)
        scale = _number(row["scale"], "scale", where) if row.get("scale") else 1.0
        material = row.get("material") or "plastic"
        if material not in PAD_FRICTION:
            raise MeshError(f"{where}: unknown material {material!r}: choose one of "
                            f"{', '.join(PAD_FRICTION)}")
        if row.get("file"):
            path = (folder / row["file"]).resolve()
            if not path.is_relative_to(folder.resolve()):
                raise MeshError(f"{where}: file {row['file']!r} is outside {folder}: keep the "
                                "set's meshes in its folder")
            if not path.is_file():
                raise MeshError(f"{where}: {path}: no such mesh file")
        else:
            path = _find_mesh(folder, name, where)
        entries.append(SetEntry(name, path, mass, scale, material))
    return entries


def build_set(folder: str | os.PathLike, masses: str | os.PathLike, root: Path | None = None,
              force: bool = False) -> list[tuple]:
    """Build every object of the set; (model, report) each. Every row and every mesh is checked
    first (:func:`read_set`, then each mesh read, made one body and prepared once, as the build
    uses it), so a bad row or a bad mesh anywhere builds nothing. A failure inside a build itself
    (CoACD, a full disk, Ctrl-C) leaves the objects built before it, each whole; rerunning the
    same command reuses them from the cache."""
    from graspsim.assets.objects import build_user_object, user_object

    prepared = [user_object(e.path, e.mass, name=e.name, scale=e.scale, material=e.material)
                for e in read_set(folder, masses)]
    return [build_user_object(obj, root=root, force=force) for obj in prepared]
