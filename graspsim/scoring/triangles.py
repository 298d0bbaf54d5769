"""Point-triangle geometry for the surface distances: exact closest points and surface lattices."""

from __future__ import annotations

import numpy as np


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
