"""Distances from points (virtual contacts) to an object's surface: closest point, direction.

The two methods are assets of the object (:mod:`graspsim.assets`): exact closest points on the
triangle mesh (:class:`~graspsim.assets.mesh_distance.MeshDistance`, k-d tree candidates, then
Ericson's point-triangle regions) and its signed distance sampled on two grids
(:class:`~graspsim.assets.sdf.SignedDistanceGrid`: 3 mm within 60 mm of the mesh, 12 mm within
250 mm; ``objects/<name>/sdf.npz``, built with the object). This module queries them.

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
from pathlib import Path

import numpy as np
import trimesh

from graspsim.assets.geometry import inside_mesh
from graspsim.assets.mesh_distance import MeshDistance
from graspsim.assets.sdf import SignedDistanceGrid, load_or_build_grids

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
        """The mesh's MeshDistance, built on first use (tens of milliseconds)."""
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


def load_or_build_surface(mesh: trimesh.Trimesh, folder: Path | None, name: str = "mesh"
                          ) -> tuple[SurfaceDistance, bool]:
    """The mesh's SurfaceDistance with its grids from ``folder/sdf.npz`` (or the user cache)
    when their key matches, else built (seconds to a minute) and written there
    (:func:`graspsim.assets.sdf.load_or_build_grids`). Returns (surface, cached)."""
    surface = SurfaceDistance(mesh)
    grids, cached = load_or_build_grids(mesh, folder, name, exact=lambda: surface.exact)
    surface.grid, surface.far_grid = grids["fine"], grids["far"]
    return surface, cached


@functools.lru_cache(maxsize=16)
def _object_surface(folder: str, name: str) -> SurfaceDistance:
    from graspsim.assets.objects import read_object

    obj = read_object(Path(folder))
    return load_or_build_surface(obj.mesh, obj.folder, obj.name)[0]


def object_surface(obj) -> SurfaceDistance:
    """The (cached) SurfaceDistance of an ObjectModel, in its object frame."""
    return _object_surface(str(obj.folder), obj.name)
