"""Exact closest points on a triangle mesh: the point-triangle geometry and ``MeshDistance``.

``MeshDistance``
    Closest points on the triangle mesh itself. Surface samples (a barycentric lattice of every
    triangle, at most 2 mm apart, and a 8 mm one for far queries) in a k-d tree give each query a
    few candidate triangles; the exact point-triangle closest point (Ericson's regions,
    vectorised) over those candidates gives the answer. It misses the true closest triangle
    only when none of that triangle's samples is among the query's k nearest. Against
    ``trimesh.proximity.closest_point`` on 3,000 random points within 60 mm of each of the nine
    objects, 99 to 100% of the distances agree to 1e-12 m and the rest are off by at most
    0.33 mm; at 5,500 (pitcher) to 77,000 (cereal box) points per second it is 1.5 to 36 times
    faster than trimesh's per-point search, but far slower than the grids.

It is the reference the signed-distance grids (:mod:`graspsim.assets.sdf`) are sampled from, and
the exact query that :class:`graspsim.scoring.distance.SurfaceDistance` falls back to near the
surface. Pure numpy and scipy, no MuJoCo.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

#: Surface-sample spacing of MeshDistance (fine, near queries) and of its far tree, metres.
SAMPLE_SPACING = 0.002
FAR_SAMPLE_SPACING = 0.008
#: Queries farther than this from the coarse samples use the far tree.
NEAR_DISTANCE = 0.015
#: Candidate samples per query (near, far).
NEAR_CANDIDATES = 8
FAR_CANDIDATES = 8
_CHUNK = 65536


def closest_points_on_triangles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Closest point of each triangle to its point (Ericson, Real-Time Collision Detection 5.1.5).

    points : (m, 3) float, metres. triangles : (m, 3, 3) float, metres, vertices a b c.
    Returns (m, 3) float, metres. Degenerate (zero-area) triangles return a point on them.
    """
    p = np.asarray(points, dtype=float)
    tri = np.asarray(triangles, dtype=float)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v_in, w_in = vb / denom, vc / denom
        v_ab = d1 / (d1 - d3)
        w_ac = d2 / (d2 - d6)
        w_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    # (v, w) with closest = a + v ab + w ac, region by region (Ericson's order of tests)
    conds = [
        (d1 <= 0) & (d2 <= 0),                                  # vertex a
        (d3 >= 0) & (d4 <= d3),                                 # vertex b
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),                      # edge ab
        (d6 >= 0) & (d5 <= d6),                                 # vertex c
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),                      # edge ac
        (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0),        # edge bc
    ]
    v = np.select(conds, [0.0, 1.0, v_ab, 0.0, 0.0, 1.0 - w_bc], v_in)
    w = np.select(conds, [0.0, 0.0, 0.0, 1.0, w_ac, w_bc], w_in)
    bad = ~(np.isfinite(v) & np.isfinite(w))
    if np.any(bad):  # degenerate triangle: fall back to its vertex nearest p
        dv = np.stack([np.linalg.norm(p - a, axis=1), np.linalg.norm(p - b, axis=1),
                       np.linalg.norm(p - c, axis=1)], axis=1)
        best = dv.argmin(axis=1)
        v = np.where(bad, best == 1, v)
        w = np.where(bad, best == 2, w)
    return a + v[:, None] * ab + w[:, None] * ac


def surface_lattice(triangles: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic surface samples: a barycentric lattice on every triangle.

    A triangle whose longest edge is L gets m = ceil(L / spacing) divisions per edge, so no
    sample is farther than ``spacing`` from its neighbours; vertices and edges are included.
    triangles : (f, 3, 3) float, metres. spacing : float, metres.
    Returns points (s, 3) float, metres, and the face index (s,) int of each.
    """
    tri = np.asarray(triangles, dtype=float)
    longest = np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2).max(axis=1)
    divisions = np.maximum(1, np.ceil(longest / spacing).astype(int))
    points, faces = [], []
    for m in np.unique(divisions):
        sel = np.flatnonzero(divisions == m)
        i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
        keep = i + j <= m
        u, v = i[keep] / m, j[keep] / m
        bary = np.stack([1.0 - u - v, u, v], axis=1)
        points.append(np.einsum("qk,fkd->fqd", bary, tri[sel]).reshape(-1, 3))
        faces.append(np.repeat(sel, len(bary)))
    return np.concatenate(points), np.concatenate(faces)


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
