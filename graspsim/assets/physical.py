"""Physical properties of a rigid object from its watertight mesh: inertia, principal axes,
extents along them, r_max, and its resting pose on a table."""

from __future__ import annotations

import numpy as np
import trimesh

from graspsim.rotations import rotation_between


def inertia_about_com(mesh: trimesh.Trimesh, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """(com (3,), inertia (3, 3)) of a uniform solid of ``mass`` kg filling ``mesh``.

    com in metres in the mesh frame; inertia in kg m^2 about the centre of mass, mesh axes.
    """
    density = mass / mesh.volume
    com = np.asarray(mesh.center_mass, dtype=float)
    inertia = np.asarray(mesh.moment_inertia, dtype=float) * density  # trimesh: unit density
    return com, inertia


def principal_axes(mesh: trimesh.Trimesh, inertia: np.ndarray, com: np.ndarray,
                   rel_tol: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Principal axes of inertia, ordered by the mesh's extent along them (longest first).

    Returns (axes (3, 3), rows e1 e2 e3, a right-handed orthonormal frame; extents (3,) metres).
    Where two or three moments are equal within ``rel_tol`` (a can's cross-section, a cube) the
    eigenvectors are not unique; the mesh frame's axes, projected into that eigenspace, are used so
    the answer is deterministic. Each axis's largest component is made positive, then e3 = e1 x e2.
    """
    values, vectors = np.linalg.eigh(inertia)
    vectors = vectors.T  # rows
    scale = max(abs(values).max(), 1e-30)
    groups: list[list[int]] = []
    for i in range(3):
        for g in groups:
            if abs(values[i] - values[g[0]]) <= rel_tol * scale:
                g.append(i)
                break
        else:
            groups.append([i])
    for g in groups:
        if len(g) == 1:
            continue
        basis = vectors[g]  # rows spanning the degenerate eigenspace
        proj = np.eye(3) @ basis.T @ basis  # mesh axes projected into it
        order = np.argsort(-np.linalg.norm(proj, axis=1))
        chosen = []
        for k in order:
            v = proj[k] - sum(np.dot(proj[k], c) * c for c in chosen)
            if np.linalg.norm(v) > 1e-6:
                chosen.append(v / np.linalg.norm(v))
            if len(chosen) == len(g):
                break
        vectors[g] = np.asarray(chosen)
    for i in range(3):
        if vectors[i][np.argmax(abs(vectors[i]))] < 0:
            vectors[i] = -vectors[i]
    local = (np.asarray(mesh.vertices) - com) @ vectors.T
    extents = local.max(axis=0) - local.min(axis=0)
    order = np.argsort(-extents, kind="stable")
    axes, extents = vectors[order], extents[order]
    axes[2] = np.cross(axes[0], axes[1])
    return axes, extents


def r_max(mesh: trimesh.Trimesh, com: np.ndarray) -> float:
    """Largest distance (metres) from the com to a mesh vertex: GraspIt!'s torque scale."""
    return float(np.linalg.norm(np.asarray(mesh.vertices) - com, axis=1).max())


def resting_pose(points: np.ndarray, com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The stable resting pose on a table (z = 0) nearest to the design orientation.

    points : (n, 3) float, metres: the collision geometry's vertices (the convex parts), since they
        are what touches the table in simulation. com : (3,) centre of mass, metres.
    A face of their convex hull is a stable support when the centre of mass projects inside it.
    Of the stable faces, the one whose outward normal is closest to -z (the design frame's "down")
    is chosen; the rotation is the smallest that turns it to face down, and the object is lifted
    so that its lowest point touches z = 0 with the centre of mass above the origin.

    Returns (pos (3,) metres, quat (4,) w x y z): the object frame's pose in the table frame.
    """
    hull = trimesh.convex.convex_hull(np.asarray(points, dtype=float))
    groups = [list(f) for f in hull.facets]
    in_facet = set(int(i) for f in hull.facets for i in f)
    groups += [[i] for i in range(len(hull.faces)) if i not in in_facet]
    down = np.array([0.0, 0.0, -1.0])
    best, best_dot = None, -np.inf
    for faces in groups:
        n = hull.face_normals[faces[0]]
        tri = hull.triangles[faces]  # (k, 3, 3)
        # project the com onto the face plane and test it against each triangle (barycentric)
        p = com - np.dot(com - tri[0, 0], n) * n
        stable = False
        for a, b, c in tri:
            v0, v1, v2 = c - a, b - a, p - a
            d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
            d20, d21 = v2 @ v0, v2 @ v1
            den = d00 * d11 - d01 * d01
            if den <= 0:
                continue
            u = (d11 * d20 - d01 * d21) / den
            v = (d00 * d21 - d01 * d20) / den
            if u >= -1e-9 and v >= -1e-9 and u + v <= 1 + 1e-9:
                stable = True
                break
        if stable and float(n @ down) > best_dot:
            best, best_dot = n, float(n @ down)
    if best is None:  # no face holds the com (cannot happen for a closed hull): keep the design
        best = down
    rot = rotation_between(best, down)
    moved = np.asarray(points) @ rot.T
    c = rot @ com
    pos = np.array([-c[0], -c[1], -moved[:, 2].min()])
    quat = trimesh.transformations.quaternion_from_matrix(np.block([[rot, np.zeros((3, 1))],
                                                                    [np.zeros((1, 3)), 1.0]]))
    if quat[0] < 0:
        quat = -quat
    return pos, quat
