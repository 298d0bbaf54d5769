"""Distances from points (virtual contacts) to an object's surface: closest point, direction.

Two methods, one answer:

``MeshDistance``
    Closest points on the triangle mesh itself. Surface samples (a barycentric lattice of every
    triangle, at most 2 mm apart, and a 8 mm one for far queries) in a k-d tree give each query a
    few candidate triangles; the exact point-triangle closest point (Ericson's regions,
    vectorised) over those candidates gives the answer. It misses the true closest triangle
    only when none of that triangle's samples is among the query's k nearest. Against
    ``trimesh.proximity.closest_point`` on 3,000 random points within 60 mm of each of the nine
    objects, 99 to 100% of the distances agree to 1e-12 m and the rest are off by at most
    0.33 mm; at 5,500 (pitcher) to 77,000 (cereal box) points per second it is 1.5 to 36 times
    faster than trimesh's per-point search, but far slower than the grid.
``SignedDistanceGrid``
    The signed distance (negative inside) sampled on a regular grid from ``MeshDistance`` at the
    nodes, the sign from ray parity; a query is a trilinear interpolation of the value and its
    analytic gradient (tens of nanoseconds per point, the speed the batched energies need). Two
    per object: a fine one (``GRID_SPACING`` = 3 mm, ``GRID_MARGIN`` = 60 mm beyond the mesh's
    bounds, covering GraspIt!'s 50 mm cut-off) and a far one (12 mm, 250 mm) for points beyond
    it, where every point is at least 60 mm from the surface and the field is smooth. Both are
    cached in one file per object keyed by ``mesh_digest`` (``sdf.npz`` in the object's folder,
    0.01 mm steps, LZMA: 30 to 250 kB; building costs seconds to a minute).

``SurfaceDistance`` (what the energies use) combines them: the grids where they are reliable;
``MeshDistance`` for points within ``EXACT_BAND`` = 3 mm of the surface (touching contacts, where
edges and facets make the grid's direction least accurate), outside both grids, or in cells whose
interpolated gradient is not unit length (``MIN_GRADIENT``..``MAX_GRADIENT``: the medial-axis
cells where trilinear interpolation of a kinked field is worst). Its measured error against
trimesh's exact closest points is in the README and bounded by ``tests/test_scoring_distance.py``.

Conventions (``graspsim.scoring.energy`` uses them): ``distance = |d|`` with ``d`` the vector from
the point to its closest surface point (GraspIt!'s unsigned distance), ``direction = d / |d|``.
A point exactly on the surface has no ``d``; its direction is the limit from outside, the inward
surface normal. A point *inside* the object (GraspIt!'s planner never scores one, as it rejects
colliding states; a MuJoCo closed hand presses its pads about a millimetre into the object) keeps
``distance = depth`` but takes the inward normal as its direction too, so that the energies are
continuous across the surface: a penetration of 1 mm costs what a 1 mm gap costs, instead of the
flipped direction (+100 in the contact energy) that the literal closest-point vector would give.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from graspsim.assets.decompose import mesh_digest
from graspsim.assets.geometry import inside_mesh
from graspsim.scoring.triangles import closest_points_on_triangles, surface_lattice

#: Grid spacing and the margin it covers beyond the mesh's bounding box, metres: the fine grid
#: and, for points beyond its margin (where the field is smooth), a coarse far grid.
GRID_SPACING = 0.003
GRID_MARGIN = 0.060
FAR_GRID_SPACING = 0.012
FAR_GRID_MARGIN = 0.250
#: Stored values are int16 multiples of this (metres): 0.01 mm steps, +-327 mm range.
GRID_QUANTUM = 1e-5
#: Bump when the grid's construction changes, so cached grids are rebuilt.
GRID_VERSION = 1
#: Cells whose interpolated gradient is shorter or longer than these fall back to the mesh
#: query (a distance field's gradient is unit length away from its medial axis).
MIN_GRADIENT = 0.95
MAX_GRADIENT = 1.05
#: Points closer to the surface than this (by the grid) use the mesh query: touching and
#: nearly touching contacts, where edges and facets make the field least smooth, get the
#: exact direction.
EXACT_BAND = 0.003
#: Within ``EXACT_BAND``, the grid's sign is trusted where its value is at least this far from
#: zero (well above its interpolation error); closer points get the ray-parity test.
SIGN_BAND = 0.001
#: Surface-sample spacing of MeshDistance (fine, near queries) and of its far tree, metres.
SAMPLE_SPACING = 0.002
FAR_SAMPLE_SPACING = 0.008
#: Queries farther than this from the coarse samples use the far tree.
NEAR_DISTANCE = 0.015
#: Candidate samples per query (near, far).
NEAR_CANDIDATES = 8
FAR_CANDIDATES = 8
#: Cache file of an object's grid, in its folder.
CACHE_FILE = "sdf.npz"
_CHUNK = 65536


class MeshDistance:
    """Closest points on a triangle mesh (see the module docstring for the method and its error).

    mesh : trimesh.Trimesh, metres. Building it samples the surface (tens of milliseconds).
    """

    def __init__(self, mesh: trimesh.Trimesh):
        self.triangles = np.asarray(mesh.triangles, dtype=float)
        near_pts, self._near_face = surface_lattice(self.triangles, SAMPLE_SPACING)
        far_pts, self._far_face = surface_lattice(self.triangles, FAR_SAMPLE_SPACING)
        self._near = cKDTree(near_pts)
        self._far = cKDTree(far_pts)

    def _refine(self, points: np.ndarray, tree: cKDTree, face_of: np.ndarray,
                k: int) -> tuple[np.ndarray, np.ndarray]:
        k = min(k, tree.n)
        _, idx = tree.query(points, k=k)
        cand = np.sort(face_of[np.asarray(idx).reshape(len(points), k)], axis=1)
        new = np.ones_like(cand, dtype=bool)
        new[:, 1:] = cand[:, 1:] != cand[:, :-1]
        owner = np.broadcast_to(np.arange(len(points))[:, None], cand.shape)[new]
        faces = cand[new]
        closest = closest_points_on_triangles(points[owner], self.triangles[faces])
        d2 = np.einsum("ij,ij->i", closest - points[owner], closest - points[owner])
        order = np.lexsort((d2, owner))
        first = np.ones(len(order), dtype=bool)
        first[1:] = owner[order][1:] != owner[order][:-1]
        best = order[first]
        return closest[best], faces[best]

    def closest(self, points: np.ndarray, near: bool | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points of ``points``.

        points : (n, 3) float, metres.
        near : True when every point is known to lie within ``NEAR_DISTANCE`` of the surface
            (skips the far tree), None to decide per point.
        Returns closest (n, 3) float metres, distance (n,) float metres (unsigned), and the
        face index (n,) int of each closest point.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        closest = np.empty_like(pts)
        face = np.empty(len(pts), dtype=int)
        for start in range(0, len(pts), _CHUNK):
            chunk = pts[start:start + _CHUNK]
            if near is None:
                d0, _ = self._far.query(chunk, k=1)
                is_near = d0 < NEAR_DISTANCE
            else:
                is_near = np.full(len(chunk), bool(near))
            out_c = np.empty_like(chunk)
            out_f = np.empty(len(chunk), dtype=int)
            for mask, tree, face_of, k in (
                    (is_near, self._near, self._near_face, NEAR_CANDIDATES),
                    (~is_near, self._far, self._far_face, FAR_CANDIDATES)):
                if np.any(mask):
                    out_c[mask], out_f[mask] = self._refine(chunk[mask], tree, face_of, k)
            closest[start:start + _CHUNK], face[start:start + _CHUNK] = out_c, out_f
        return closest, np.linalg.norm(closest - pts, axis=1), face


@dataclasses.dataclass(frozen=True)
class SignedDistanceGrid:
    """The signed distance of a mesh on a regular grid (negative inside), metres.

    origin : (3,) float, metres, the node (0, 0, 0). spacing : float, metres.
    values : (nx, ny, nz) float32, metres.
    """

    origin: np.ndarray
    spacing: float
    values: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(s) for s in self.values.shape)

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, spacing: float = GRID_SPACING,
                  margin: float = GRID_MARGIN, exact: MeshDistance | None = None
                  ) -> SignedDistanceGrid:
        """Sample the signed distance of ``mesh`` (metres) at the grid nodes.

        The origin is shifted off the bounds by a different fraction of a cell per axis, and
        the ray-parity sign test runs on nodes jittered by at most 0.1 micrometre, so that no
        node lies on the faces, edges or symmetry planes of procedural meshes, where parity is
        ambiguous (a node on a shared edge would count no crossing). Costs about 1 to 30 s per
        object (``MeshDistance`` at every node).
        """
        exact = exact or MeshDistance(mesh)
        lo, hi = np.asarray(mesh.bounds, dtype=float)
        origin = lo - margin - np.array([0.37, 0.61, 0.23]) * spacing
        shape = np.ceil((hi + margin - origin) / spacing).astype(int) + 1
        axes = [origin[i] + spacing * np.arange(shape[i]) for i in range(3)]
        nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        _, dist, _ = exact.closest(nodes)
        jitter = np.random.default_rng(0).uniform(-1e-7, 1e-7, size=nodes.shape)
        inside = inside_mesh(mesh.vertices, mesh.faces, nodes + jitter)
        values = np.where(inside, -dist, dist).reshape(tuple(shape)).astype(np.float32)
        return cls(origin, float(spacing), values)

    # -- storage ---------------------------------------------------------------------------------

    def to_arrays(self) -> tuple[dict, np.ndarray]:
        """(meta, int16 array) for storage: steps of ``GRID_QUANTUM`` (or of max|value| / 32000
        where that is coarser: 0.014 mm for the far grids), delta-coded along z so
        that LZMA finds the field's smoothness (about 0.2 to 0.6 bytes per node)."""
        values = self.values.astype(np.float64)
        quantum = max(GRID_QUANTUM, float(np.abs(values).max()) / 32000.0)
        q = np.round(values / quantum).astype(np.int32)
        delta = np.diff(q, axis=2, prepend=0)
        if np.abs(delta).max() > np.iinfo(np.int16).max:
            raise ValueError("grid steps exceed the int16 range of the cache format")
        meta = {"origin": self.origin.tolist(), "spacing": self.spacing,
                "shape": list(self.shape), "quantum": quantum}
        delta = delta.astype(np.int16)
        return meta, delta

    @classmethod
    def from_arrays(cls, meta: dict, delta: np.ndarray) -> SignedDistanceGrid:
        values = np.cumsum(delta.astype(np.int32), axis=2) * meta["quantum"]
        return cls(np.asarray(meta["origin"], dtype=float), float(meta["spacing"]),
                   values.astype(np.float32))

    # -- queries ---------------------------------------------------------------------------------

    def interpolate(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Trilinear signed distance and its gradient at ``points``.

        points : (n, 3) float, metres.
        Returns value (n,) float metres, gradient (n, 3) float (dimensionless, about unit
        length away from the medial axis), and inside_grid (n,) bool; value and gradient are 0
        where inside_grid is False.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        u = (pts - self.origin) / self.spacing
        cell = np.floor(u)
        nx, ny, nz = self.shape
        ok = np.all((cell >= 0) & (cell <= np.array([nx - 2, ny - 2, nz - 2])), axis=1)
        cell = np.where(ok[:, None], cell, 0.0)
        f = np.where(ok[:, None], u - cell, 0.0)
        i = cell.astype(np.intp)
        flat = self.values.reshape(-1)
        base = (i[:, 0] * ny + i[:, 1]) * nz + i[:, 2]
        sx, sy = ny * nz, nz
        c000, c001 = flat[base], flat[base + 1]
        c010, c011 = flat[base + sy], flat[base + sy + 1]
        c100, c101 = flat[base + sx], flat[base + sx + 1]
        c110, c111 = flat[base + sx + sy], flat[base + sx + sy + 1]
        fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
        gx_, gy_, gz_ = 1.0 - fx, 1.0 - fy, 1.0 - fz
        # along z first, then y, then x
        c00 = c000 * gz_ + c001 * fz
        c01 = c010 * gz_ + c011 * fz
        c10 = c100 * gz_ + c101 * fz
        c11 = c110 * gz_ + c111 * fz
        c0 = c00 * gy_ + c01 * fy
        c1 = c10 * gy_ + c11 * fy
        value = c0 * gx_ + c1 * fx
        dx = c1 - c0
        dy = (c01 - c00) * gx_ + (c11 - c10) * fx
        dz = (((c001 - c000) * gy_ + (c011 - c010) * fy) * gx_
              + ((c101 - c100) * gy_ + (c111 - c110) * fy) * fx)
        grad = np.stack([dx, dy, dz], axis=1) / self.spacing
        value = np.where(ok, value, 0.0)
        grad = np.where(ok[:, None], grad, 0.0)
        return value, grad, ok


def grid_key(mesh: trimesh.Trimesh) -> str:
    """Cache key of a mesh's grids: its digest, the grid settings and ``GRID_VERSION``."""
    payload = json.dumps({"mesh": mesh_digest(mesh), "version": GRID_VERSION,
                          "grids": [GRID_SPACING, GRID_MARGIN, FAR_GRID_SPACING, FAR_GRID_MARGIN],
                          "sample": SAMPLE_SPACING}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def save_grids(path: str | os.PathLike, key: str, grids: dict[str, SignedDistanceGrid]) -> None:
    """Write named grids and their cache key to one zip (LZMA; fixed timestamps, so the same
    grids always write the same bytes). The write is atomic (a temporary file, then rename)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    stamp = (1980, 1, 1, 0, 0, 0)
    meta = {"key": key, "version": GRID_VERSION, "grids": {}}
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_LZMA) as zf:
        for name, grid in grids.items():
            meta["grids"][name], delta = grid.to_arrays()
            buffer = io.BytesIO()
            np.save(buffer, delta, allow_pickle=False)
            zf.writestr(zipfile.ZipInfo(f"{name}.npy", stamp), buffer.getvalue(),
                        compress_type=zipfile.ZIP_LZMA)
        zf.writestr(zipfile.ZipInfo("meta.json", stamp), json.dumps(meta, sort_keys=True),
                    compress_type=zipfile.ZIP_LZMA)
    os.replace(tmp, path)


def load_grids(path: str | os.PathLike) -> tuple[str, dict[str, SignedDistanceGrid]]:
    """Read ``save_grids``' file: (key, named grids)."""
    with zipfile.ZipFile(path) as zf:
        meta = json.loads(zf.read("meta.json"))
        grids = {name: SignedDistanceGrid.from_arrays(
                     m, np.load(io.BytesIO(zf.read(f"{name}.npy")), allow_pickle=False))
                 for name, m in meta["grids"].items()}
    return meta["key"], grids


@dataclasses.dataclass(frozen=True)
class SurfaceQuery:
    """Where points stand relative to the surface (see the module docstring's conventions).

    distance : (...) float, metres, unsigned. direction : (..., 3) float, unit, from the point
    toward its closest surface point (inward normal for points on or inside the surface).
    closest : (..., 3) float, metres. inside : (...) bool.
    """

    distance: np.ndarray
    direction: np.ndarray
    closest: np.ndarray
    inside: np.ndarray


class SurfaceDistance:
    """The distance queries of one mesh: the grid where reliable, the mesh query elsewhere.

    mesh : trimesh.Trimesh, metres, watertight. grid : its fine SignedDistanceGrid, or None to
    use ``MeshDistance`` for every query (slower, the reference). far_grid : the coarse grid
    for points outside ``grid`` (optional).
    """

    def __init__(self, mesh: trimesh.Trimesh, grid: SignedDistanceGrid | None = None,
                 far_grid: SignedDistanceGrid | None = None):
        self.mesh = mesh
        self.grid = grid
        self.far_grid = far_grid
        self._exact: MeshDistance | None = None

    @property
    def exact(self) -> MeshDistance:
        if self._exact is None:
            self._exact = MeshDistance(self.mesh)
        return self._exact

    def query(self, points: np.ndarray) -> SurfaceQuery:
        """Distance, direction and closest point of each point.

        points : (..., 3) float, metres, in the mesh's frame.
        Returns a SurfaceQuery with leading shape (...).
        """
        pts = np.asarray(points, dtype=float)
        lead = pts.shape[:-1]
        flat = pts.reshape(-1, 3)
        n = len(flat)
        distance = np.empty(n)
        direction = np.empty((n, 3))
        inside = np.zeros(n, dtype=bool)
        rest = np.arange(n)
        if self.grid is not None:
            value, grad, in_fine = self.grid.interpolate(flat)
            in_grid = in_fine.copy()
            if self.far_grid is not None and not np.all(in_fine):
                out = np.flatnonzero(~in_fine)
                value[out], grad[out], in_grid[out] = self.far_grid.interpolate(flat[out])
            norm = np.linalg.norm(grad, axis=1)
            band = in_fine & (np.abs(value) < EXACT_BAND)
            ok = in_grid & ~band & (norm >= MIN_GRADIENT) & (norm <= MAX_GRADIENT)
            distance[ok] = np.abs(value[ok])
            direction[ok] = -grad[ok] / norm[ok, None]  # inward normal, inside and out
            inside[ok] = value[ok] < 0.0
            # near the surface: exact closest points; the grid's sign where it is unambiguous
            near = np.flatnonzero(band)
            if near.size:
                sign_known = np.abs(value[near]) >= SIGN_BAND
                d, u, ins = self._exact_query(flat[near], near=True,
                                              inside=np.where(sign_known, value[near] < 0.0,
                                                              False), known=sign_known)
                distance[near], direction[near], inside[near] = d, u, ins
            rest = np.flatnonzero(~ok & ~band)
        if rest.size:
            d, u, ins = self._exact_query(flat[rest])
            distance[rest], direction[rest], inside[rest] = d, u, ins
        closest = flat + np.where(inside, -1.0, 1.0)[:, None] * distance[:, None] * direction
        return SurfaceQuery(distance.reshape(lead), direction.reshape(lead + (3,)),
                            closest.reshape(lead + (3,)), inside.reshape(lead))

    def _exact_query(self, points: np.ndarray, near: bool | None = None,
                     inside: np.ndarray | None = None, known: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mesh query of (m, 3) points; ``inside`` where ``known`` is True is trusted, the rest
        get the ray-parity test."""
        closest, dist, face = self.exact.closest(points, near=near)
        if inside is None or known is None:
            inside = inside_mesh(self.mesh.vertices, self.mesh.faces, points)
        else:
            inside = inside.copy()
            todo = ~known
            if np.any(todo):
                inside[todo] = inside_mesh(self.mesh.vertices, self.mesh.faces, points[todo])
        d = closest - points
        touching = dist < 1e-9
        with np.errstate(invalid="ignore", divide="ignore"):
            u = d / np.where(touching, 1.0, dist)[:, None]
        u = np.where(inside[:, None], -u, u)  # inside: toward the surface is outward; flip
        if np.any(touching):
            u[touching] = -np.asarray(self.mesh.face_normals)[face[touching]]
        return dist, u, inside


def user_cache_dir() -> Path:
    """Where grids go when an object's folder cannot be written: ``$GRASPSIM_CACHE_DIR`` or
    ``~/.cache/graspsim``, subfolder ``sdf``."""
    env = os.environ.get("GRASPSIM_CACHE_DIR")
    root = Path(env).expanduser() if env else Path.home() / ".cache" / "graspsim"
    return root / "sdf"


def load_or_build_surface(mesh: trimesh.Trimesh, folder: Path | None, name: str = "mesh"
                          ) -> tuple[SurfaceDistance, bool]:
    """The mesh's SurfaceDistance with its grids from ``folder/sdf.npz`` (or the user cache)
    when the key matches, else built (seconds to a minute) and written there.
    Returns (surface, cached)."""
    key = grid_key(mesh)
    candidates = ([Path(folder) / CACHE_FILE] if folder is not None else []) \
        + [user_cache_dir() / f"{name}-{key}.npz"]
    for path in candidates:
        if path.is_file():
            try:
                stored, grids = load_grids(path)
            except (OSError, ValueError, KeyError, zipfile.BadZipFile):
                continue
            if stored == key:
                return SurfaceDistance(mesh, grids["fine"], grids["far"]), True
    exact = MeshDistance(mesh)
    grids = {"fine": SignedDistanceGrid.from_mesh(mesh, GRID_SPACING, GRID_MARGIN, exact),
             "far": SignedDistanceGrid.from_mesh(mesh, FAR_GRID_SPACING, FAR_GRID_MARGIN, exact)}
    for path in candidates:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            save_grids(path, key, grids)
            break
        except OSError:
            continue
    surface = SurfaceDistance(mesh, grids["fine"], grids["far"])
    surface._exact = exact
    return surface, False


@functools.lru_cache(maxsize=16)
def _object_surface(folder: str, name: str) -> SurfaceDistance:
    from graspsim.assets.objects import read_object

    obj = read_object(Path(folder))
    return load_or_build_surface(obj.mesh, obj.folder, obj.name)[0]


def object_surface(obj) -> SurfaceDistance:
    """The (cached) SurfaceDistance of an ObjectModel, in its object frame."""
    return _object_surface(str(obj.folder), obj.name)
