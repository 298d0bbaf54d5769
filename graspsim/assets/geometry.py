"""Point-in-solid queries for meshes and convex hulls, vectorised with numpy.

``trimesh.Trimesh.contains`` takes about a minute for 30,000 points on the coil (measured: 54 s
on a 4,800-triangle helix of 12 mm wire, 5 turns, 80 mm across). :func:`inside_mesh` casts one
vertical ray per point too, but tests it only against the triangles binned in the point's cell of
an xy grid, so it runs in well under a second.
"""

from __future__ import annotations

import numpy as np

#: Sideways offset (m) of every ray, in x and y, irrational-looking so that no mesh built from
#: round numbers has an edge through it; z unchanged.
RAY_NUDGE = np.array([3.1415926e-10, 2.7182818e-10, 0.0])


def inside_mesh(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray,
                cells: int = 64) -> np.ndarray:
    """(n,) bool: which ``points`` lie inside the closed triangle mesh.

    vertices : (v, 3) float, metres; faces : (f, 3) int; points : (n, 3) float, metres.
    Counts crossings of the ray from each point towards +z (odd = inside). Triangles are binned by
    their xy bounding boxes into a ``cells`` x ``cells`` grid so that each point is tested only
    against the triangles over it. A ray through a vertex or along an edge would be miscounted,
    so every ray is moved sideways by :data:`RAY_NUDGE` (under a nanometre): points that regular
    geometry puts exactly on an edge's projection (a lathe's axis, a grid) are then counted right;
    only points within a nanometre of the surface may be classified either way.
    """
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]  # (f, 3, 3)
    # symbolic-perturbation stand-in: nudge the rays off exact vertices and edges (a point on a
    # lathe's axis, a regular grid aligned with a mesh's edges) by a fixed sub-nanometre offset
    points = np.asarray(points, dtype=float).reshape(-1, 3) + RAY_NUDGE
    lo = tri[..., :2].min(axis=(0, 1))
    size = np.maximum(tri[..., :2].max(axis=(0, 1)) - lo, 1e-12)

    def cell_of(xy: np.ndarray) -> np.ndarray:
        return np.clip(((xy - lo) / size * cells).astype(int), 0, cells - 1)

    # triangle -> the grid cells its xy bounding box covers, as (cell id, triangle) pairs
    c0, c1 = cell_of(tri[..., :2].min(axis=1)), cell_of(tri[..., :2].max(axis=1))
    span = c1 - c0 + 1
    counts = span[:, 0] * span[:, 1]
    tri_idx = np.repeat(np.arange(len(tri)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    ix = c0[tri_idx, 0] + offset % span[tri_idx, 0]
    iy = c0[tri_idx, 1] + offset // span[tri_idx, 0]
    cell_id = ix * cells + iy
    order = np.argsort(cell_id, kind="stable")
    cell_sorted, tri_sorted = cell_id[order], tri_idx[order]
    starts = np.searchsorted(cell_sorted, np.arange(cells * cells), side="left")
    ends = np.searchsorted(cell_sorted, np.arange(cells * cells), side="right")

    # point -> candidate triangles of its cell, as (point, triangle) pairs
    pc = cell_of(points[:, :2])
    pid = pc[:, 0] * cells + pc[:, 1]
    n_cand = ends[pid] - starts[pid]
    pt_idx = np.repeat(np.arange(len(points)), n_cand)
    pos = np.arange(n_cand.sum()) - np.repeat(np.cumsum(n_cand) - n_cand, n_cand)
    cand = tri_sorted[starts[pid][pt_idx] + pos]

    # 2-D point-in-triangle by edge signs (half-open rule), then the crossing's height
    t = tri[cand]
    p = points[pt_idx]
    a, b, c = t[:, 0], t[:, 1], t[:, 2]

    def edge(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (v[:, 0] - u[:, 0]) * (p[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (p[:, 0] - u[:, 0])

    w0, w1, w2 = edge(b, c), edge(c, a), edge(a, b)
    area = w0 + w1 + w2
    hit = ((w0 > 0) & (w1 > 0) & (w2 > 0)) | ((w0 < 0) & (w1 < 0) & (w2 < 0))
    hit &= area != 0
    z = (w0 * a[:, 2] + w1 * b[:, 2] + w2 * c[:, 2]) / np.where(area == 0, 1.0, area)
    hit &= z > p[:, 2]
    crossings = np.bincount(pt_idx[hit], minlength=len(points))
    return crossings % 2 == 1


def hull_halfspaces(hull_vertices: np.ndarray) -> np.ndarray:
    """(k, 4) float: facet planes [nx, ny, nz, d] of the convex hull, n.x + d <= 0 inside."""
    from scipy.spatial import ConvexHull

    return ConvexHull(np.asarray(hull_vertices, dtype=float)).equations


def inside_hulls(hulls: list[np.ndarray], points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """(n,) bool: which ``points`` ((n, 3), metres) lie inside at least one convex hull.

    hulls : list of (m_i, 3) float arrays, the vertices of each convex part, metres.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    inside = np.zeros(len(points), dtype=bool)
    for verts in hulls:
        eq = hull_halfspaces(verts)
        inside |= np.all(points @ eq[:, :3].T + eq[:, 3] <= tol, axis=1)
    return inside


def decomposition_fidelity(vertices: np.ndarray, faces: np.ndarray, hulls: list[np.ndarray],
                           n_points: int = 40_000, seed: int = 0) -> dict[str, float]:
    """How well convex ``hulls`` cover a closed mesh, from points sampled in their common box.

    Returns ``inside_covered`` (fraction of points inside the mesh that lie inside some hull),
    ``outside_extra`` (fraction of points inside the hulls that lie outside the mesh), and the
    sample counts behind them. Uniform samples in the bounding box of mesh and hulls, seeded.
    """
    rng = np.random.default_rng(seed)
    allv = np.concatenate([np.asarray(vertices)] + [np.asarray(h) for h in hulls])
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    pts = rng.uniform(lo, hi, size=(n_points, 3))
    in_mesh = inside_mesh(vertices, faces, pts)
    in_hull = inside_hulls(hulls, pts)
    n_mesh, n_hull = int(in_mesh.sum()), int(in_hull.sum())
    return {
        "inside_covered": float((in_mesh & in_hull).sum() / max(n_mesh, 1)),
        "outside_extra": float((in_hull & ~in_mesh).sum() / max(n_hull, 1)),
        "points_in_mesh": n_mesh,
        "points_in_hulls": n_hull,
    }
