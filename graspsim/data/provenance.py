"""What a dataset was made from: its objects' physics and files, its hand's files, the machine.

A dataset's labels depend on more than its config: rebuilding an object (another mass, mesh,
friction or scale under the same name) or editing a hand's MJCF changes every grasp while the
config hash stays the same. ``graspsim generate`` therefore records in the manifest, under
``"provenance"``:

- ``objects``: per object its physics (mass kg, com m, inertia kg m^2, material, friction,
  GraspIt! mu, scale, riser m, resting pose) and a SHA-256 ``digest`` over the files that decide
  its behaviour (``object.json``, ``model.xml``, the source mesh and the convex parts; not the
  README, the viewer's ``scene.xml`` or the lazily built distance grids), with each file's own
  digest under ``files`` so a change can be named;
- ``hand``: the hand's name, source and the same ``digest``/``files`` over its MJCF folder
  (every file but ``README.md`` and the viewer's ``scene.xml``);
- ``environment``: :func:`graspsim.environment.environment` (platform, CPU and SIMD path, MuJoCo
  build, BLAS, package versions).

:func:`changes` compares a recorded provenance with the files here and names what moved; the
store refuses to resume on a change, every worker checks the job's digests against its own files
before it runs a task (:func:`check_task`), and ``graspsim verify`` reports a change as a problem.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError

#: Files of an object or hand folder that do not decide its behaviour.
IGNORED = ("README.md", "scene.xml", "sdf.npz")
#: The physics an object's provenance records, as named in its ``object.json``.
OBJECT_PHYSICS = ("mass", "com", "inertia", "material", "friction", "graspit_mu", "scale",
                  "riser", "resting_pos", "resting_quat")


class ProvenanceError(GraspsimError):
    """Objects or hand files that differ from those a dataset (or a job) was made with."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def folder_digest(folder: Path, files: list[Path] | None = None) -> dict:
    """``{"digest", "files": {relative path: sha256}}`` of ``files`` (default: every file of
    ``folder`` but :data:`IGNORED` and hidden ones), the digest over the sorted pairs."""
    folder = Path(folder)
    if files is None:
        files = [p for p in folder.rglob("*") if p.is_file() and p.name not in IGNORED
                 and not any(part.startswith(".") for part in p.relative_to(folder).parts)]
    digests = {p.relative_to(folder).as_posix(): _sha256(p) for p in files}
    total = hashlib.sha256()
    for name in sorted(digests):
        total.update(f"{name}\0{digests[name]}\n".encode())
    return {"digest": total.hexdigest(), "files": dict(sorted(digests.items()))}


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def object_provenance(model) -> dict:
    """An :class:`graspsim.assets.objects.ObjectModel`'s physics and file digests."""
    folder = Path(model.folder)
    files = [folder / "object.json", folder / "model.xml"]
    files += [folder / part for part in model.part_files]
    files += [p for p in folder.glob("*.obj")]
    record = {key: _plain(getattr(model, key)) for key in OBJECT_PHYSICS}
    return {**record, **folder_digest(folder, sorted(set(files)))}


def hand_provenance(name: str) -> dict:
    """The hand's name, source and the digests of its MJCF folder."""
    from graspsim.assets.hands import get_hand

    spec = get_hand(name)
    return {"name": spec.name, "source": spec.source, **folder_digest(Path(spec.mjcf).parent)}


def dataset_provenance(objects: list[str], hand: str) -> dict:
    """The manifest's ``"provenance"`` of a job over ``objects`` with ``hand`` (objects not
    built yet are built first, as the job would)."""
    from graspsim.assets.objects import load
    from graspsim.environment import environment

    return {"objects": {name: object_provenance(load(name)) for name in objects},
            "hand": hand_provenance(hand), "environment": environment()}


def current(recorded: dict) -> tuple[dict, list[str]]:
    """The provenance of ``recorded``'s objects and hand as this machine's files are now (read,
    never built), and notes on those that cannot be checked here."""
    from graspsim.assets.objects import read_object

    out, notes = {"objects": {}}, []
    for name in recorded.get("objects") or {}:
        folder = _object_folder(name)
        if (folder / "object.json").is_file():
            out["objects"][name] = object_provenance(read_object(folder))
        else:
            notes.append(f"object {name!r} is not built here ({folder}): not checked")
    hand = (recorded.get("hand") or {}).get("name")
    if hand is not None:
        try:
            out["hand"] = hand_provenance(hand)
        except GraspsimError as exc:
            notes.append(f"hand {hand!r} is not available here ({exc}): not checked")
    return out, notes


def _moved_files(before: dict, after: dict) -> list[str]:
    old, new = before.get("files", {}), after.get("files", {})
    return sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))


def changes(recorded: dict, current: dict) -> list[str]:
    """What differs between two provenances' objects and hand, one sentence each (empty when
    every digest matches; the environment is compared elsewhere)."""
    out = []
    for name, before in sorted((recorded.get("objects") or {}).items()):
        after = (current.get("objects") or {}).get(name)
        if after is None or after.get("digest") == before.get("digest"):
            continue
        physics = [f"{key} {before.get(key)!r} -> {after.get(key)!r}" for key in OBJECT_PHYSICS
                   if before.get(key) != after.get(key)]
        out.append(f"object {name!r} differs from the one the dataset was made with ("
                   + "; ".join(physics + [f"files {', '.join(_moved_files(before, after))}"])
                   + ")")
    before, after = recorded.get("hand"), current.get("hand")
    if before and after and before.get("digest") != after.get("digest"):
        out.append(f"hand {before.get('name')!r} differs from the one the dataset was made with "
                   f"(files {', '.join(_moved_files(before, after))})")
    return out


def job_digests(provenance: dict, obj: str) -> tuple[str, str]:
    """(object digest, hand digest) a task of ``obj`` carries to its worker."""
    return provenance["objects"][obj]["digest"], provenance["hand"]["digest"]


_checked: dict[tuple, tuple[str, str]] = {}


def _object_folder(name: str) -> Path:
    from graspsim.assets.catalog import CATALOG
    from graspsim.paths import OBJECTS_DIR, user_objects_dir

    return (OBJECTS_DIR if name in CATALOG else user_objects_dir()) / name


def _stamp(obj: str, hand: str) -> tuple:
    """What changes when the object is rebuilt or the hand's files are edited (a rebuild
    replaces the object's folder), without reading the files."""
    from graspsim.assets.hands import get_hand

    folders = [_object_folder(obj), Path(get_hand(hand).mjcf).parent]
    stats = []
    for folder in folders:
        for path in sorted(folder.glob("*")):
            if path.is_file():
                info = path.stat()
                stats.append((str(path), info.st_mtime_ns, info.st_size))
    return obj, hand, tuple(stats)


def check_task(obj: str, hand: str, expected: tuple[str, str] | None) -> None:
    """Raise ProvenanceError when this machine's ``obj`` or ``hand`` files differ from the job's
    (``expected``: :func:`job_digests`); the digests are computed again only when a file of
    the object's or hand's folder has changed since this process last computed them."""
    if expected is None:
        return
    stamp = _stamp(obj, hand)
    if stamp not in _checked:
        from graspsim.assets.objects import load

        model = load(obj)  # builds a built-in object whose build is stale, as the worker would
        stamp = _stamp(obj, hand)
        _checked[stamp] = (object_provenance(model)["digest"], hand_provenance(hand)["digest"])
    mine = _checked[stamp]
    if mine == tuple(expected):
        return
    what = ([f"object {obj!r}"] if mine[0] != expected[0] else []) \
        + ([f"hand {hand!r}"] if mine[1] != expected[1] else [])
    import socket

    raise ProvenanceError(
        f"the worker on {socket.gethostname()} has other {' and '.join(what)} files than the "
        "job (the digest of its files differs): give every worker the job's graspsim checkout "
        "(objects/, models/) and user objects and hands ($GRASPSIM_OBJECTS_DIR, "
        "$GRASPSIM_HANDS_DIR), or build them there the same way, then rerun the same command "
        "to resume")
