"""Convex decomposition with CoACD: documented, seeded parameters and an on-disk cache.

MuJoCo collides meshes through their convex hulls, so a non-convex object needs one convex geom per
part. CoACD (Wei et al., SIGGRAPH 2022) cuts the mesh by a concavity threshold; each part is then
reduced to hulls of at most 64 vertices (MuJoCo's guidance for speed) by
:func:`representable_hulls`, which splits a part in two where 64 vertices cannot hold 98% of its
volume.

The cache is the object's own folder: ``decomposition.json`` records the key (a hash of the mesh,
the parameters and the CoACD version) beside the part files, so a second build reuses the parts
and a changed mesh or parameter rebuilds them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import trimesh

#: Bump when graspsim's processing of CoACD's output changes, so that cached parts are redone.
PIPELINE_VERSION = 3


@dataclasses.dataclass(frozen=True)
class DecompositionParams:
    """CoACD's parameters, as passed to ``coacd.run_coacd`` (see its documentation).

    threshold : concavity threshold; lower cuts finer. 0.05 is CoACD's default; thin curved parts
        (the coil, handles) need about 0.03 (measured with CoACD 1.0.14 on a 4,800-triangle
        helical coil: 11% of the hulls' volume outside the mesh at 0.05, 4.5% at 0.03, 3.7% at
        0.02).
    max_hull_vertices : vertices per part after :func:`representable_hulls` (graspsim's step,
        not CoACD's: CoACD's own ``decimate`` lost up to 10% of a round part's volume).
    hull_keep : a part whose reduced hull keeps less of its volume than this is split in two
        (0.98: the water bottle keeps 98.7% in 4 parts; 0.99 needed 9 parts for 99.3%).
    max_convex_hull : cap on the number of parts (-1: no cap).
    seed : CoACD's random seed; the same mesh, parameters and seed give the same parts.
    """

    threshold: float = 0.05
    max_hull_vertices: int = 64
    hull_keep: float = 0.98
    max_convex_hull: int = -1
    preprocess_mode: str = "auto"
    preprocess_resolution: int = 50
    resolution: int = 2000
    mcts_nodes: int = 20
    mcts_iterations: int = 150
    mcts_max_depth: int = 3
    merge: bool = True
    seed: int = 0

    def as_dict(self) -> dict:
        """Every parameter (the build cache's key)."""
        return dataclasses.asdict(self)

    def coacd_kwargs(self) -> dict:
        """The parameters ``coacd.run_coacd`` takes (graspsim's own steps left out)."""
        kwargs = self.as_dict()
        kwargs.pop("max_hull_vertices")
        kwargs.pop("hull_keep")
        return kwargs


def coacd_version() -> str:
    """The installed CoACD's version (part of the build cache's key)."""
    return metadata.version("coacd")


def mesh_digest(mesh: trimesh.Trimesh) -> str:
    """SHA-256 of the mesh's vertices (float64, as stored) and faces (int64)."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()


def decomposition_key(mesh: trimesh.Trimesh, params: DecompositionParams) -> str:
    """Cache key: the mesh digest, the parameters and the CoACD version, hashed together."""
    payload = json.dumps(
        {"mesh": mesh_digest(mesh), "params": params.as_dict(), "coacd": coacd_version(),
         "pipeline": PIPELINE_VERSION},
        sort_keys=True,
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def simplify_hull(points: np.ndarray, max_vertices: int = 64) -> np.ndarray:
    """At most ``max_vertices`` hull vertices of ``points`` ((n, 3), metres), chosen greedily.

    Starts from a large tetrahedron of hull vertices and repeatedly adds the vertex farthest
    outside the current hull (quickhull stopped early), so the result is an inner approximation
    whose largest gap to the full hull shrinks at every step. Returns (m <= max_vertices, 3).
    """
    from scipy.spatial import ConvexHull

    verts = np.asarray(points, dtype=float)[ConvexHull(points).vertices]
    if len(verts) <= max_vertices:
        return verts
    a = int(np.argmax(verts[:, 0]))
    b = int(np.argmax(np.linalg.norm(verts - verts[a], axis=1)))
    ab = verts[b] - verts[a]
    off_line = np.linalg.norm(np.cross(verts - verts[a], ab), axis=1)
    c = int(np.argmax(off_line))
    normal = np.cross(ab, verts[c] - verts[a])
    d = int(np.argmax(abs((verts - verts[a]) @ normal)))
    chosen = [a, b, c, d]
    while len(chosen) < max_vertices:
        eq = ConvexHull(verts[chosen]).equations
        outside = (verts @ eq[:, :3].T + eq[:, 3]).max(axis=1)
        far = int(np.argmax(outside))
        if outside[far] <= 1e-12:
            break
        chosen.append(far)
    return verts[chosen]


def split_convex(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cut the convex hull of ``points`` ((n, 3), metres) in two across its longest axis.

    The plane passes through the hull's vertex centroid, normal to the principal axis of largest
    spread. Returns the vertices of the two convex halves (each includes the cut's section).
    """
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    verts = np.asarray(points, dtype=float)
    centre = verts[hull.vertices].mean(axis=0)
    _, _, vt = np.linalg.svd(verts[hull.vertices] - centre, full_matrices=False)
    normal = vt[0]
    side = (verts - centre) @ normal
    edges = {tuple(sorted((int(a), int(b)))) for f in hull.simplices
             for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    section = []
    for a, b in edges:
        if (side[a] < 0) != (side[b] < 0):
            t = side[a] / (side[a] - side[b])
            section.append(verts[a] + t * (verts[b] - verts[a]))
    section = np.asarray(section).reshape(-1, 3)
    return (np.concatenate([verts[side < 0], section]),
            np.concatenate([verts[side >= 0], section]))


def representable_hulls(points: np.ndarray, max_vertices: int = 64, keep: float = 0.98,
                        depth: int = 3) -> list[np.ndarray]:
    """Convex pieces covering the hull of ``points``, each of at most ``max_vertices`` vertices.

    A hull that :func:`simplify_hull` cannot reduce without losing more than ``1 - keep`` of its
    volume (a long round part: many rings of vertices) is split in two by :func:`split_convex`
    and each half is reduced again, up to ``depth`` times. Returns a list of (m_i, 3) arrays.
    """
    from scipy.spatial import ConvexHull

    simple = simplify_hull(points, max_vertices)
    if depth == 0 or len(simple) < max_vertices:
        return [simple]
    if ConvexHull(simple).volume >= keep * ConvexHull(points).volume:
        return [simple]
    lower, upper = split_convex(points)
    return (representable_hulls(lower, max_vertices, keep, depth - 1)
            + representable_hulls(upper, max_vertices, keep, depth - 1))


def run_coacd(mesh: trimesh.Trimesh, params: DecompositionParams) -> list[trimesh.Trimesh]:
    """Decompose ``mesh`` (metres) into convex parts, largest first.

    Each CoACD part becomes one or more hulls of at most ``params.max_hull_vertices`` vertices
    (:func:`representable_hulls`).
    """
    import coacd

    coacd.set_log_level("error")
    raw = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), **params.coacd_kwargs()
    )
    parts = [trimesh.convex.convex_hull(piece) for v, _ in raw
             for piece in representable_hulls(np.asarray(v), params.max_hull_vertices,
                                              params.hull_keep)]
    parts.sort(key=lambda p: -p.volume)
    return parts


def load_cached(folder: Path, key: str) -> list[trimesh.Trimesh] | None:
    """The parts stored in ``folder`` if its ``decomposition.json`` carries ``key``, else None."""
    record_path = folder / "decomposition.json"
    if not record_path.is_file():
        return None
    try:
        record = json.loads(record_path.read_text())
    except json.JSONDecodeError:
        return None
    if record.get("key") != key:
        return None
    files = [folder / f for f in record.get("parts", [])]
    if not files or not all(f.is_file() for f in files):
        return None
    return [trimesh.load_mesh(f, process=False) for f in files]


def write_parts(folder: Path, name: str, parts: list[trimesh.Trimesh], key: str,
                params: DecompositionParams, seconds: float) -> list[str]:
    """Write parts as OBJ files under ``folder/parts/`` plus ``decomposition.json``.

    Returns the part file names relative to ``folder``.
    """
    (folder / "parts").mkdir(parents=True, exist_ok=True)
    names = []
    for i, part in enumerate(parts):
        rel = f"parts/{name}_{i:03d}.obj"
        # named as a part read back from the cache is, so that a fresh decomposition and a
        # cached one write the same bytes (the dataset provenance digests these files)
        part.metadata["name"] = Path(rel).name
        part.export(folder / rel, file_type="obj", digits=8)
        names.append(rel)
    record = {
        "key": key,
        "coacd": coacd_version(),
        "params": params.as_dict(),
        "parts": names,
        "seconds": round(seconds, 3),
    }
    (folder / "decomposition.json").write_text(json.dumps(record, indent=2) + "\n")
    return names


def decompose(mesh: trimesh.Trimesh, params: DecompositionParams, cache: Path | None = None
              ) -> tuple[list[trimesh.Trimesh], str, bool, float]:
    """Convex parts of ``mesh``, from ``cache`` (an object folder) when its key matches.

    Returns (parts, key, cached, seconds), where seconds is CoACD's run time (0 when cached).
    """
    key = decomposition_key(mesh, params)
    if cache is not None:
        parts = load_cached(cache, key)
        if parts is not None:
            return parts, key, True, 0.0
    start = time.perf_counter()
    parts = run_coacd(mesh, params)
    return parts, key, False, time.perf_counter() - start
