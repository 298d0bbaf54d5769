"""The nine thesis objects, modelled procedurally as watertight triangle meshes in metres.

Every object is built in its *design frame*: z up, the object standing (or lying) as it would on a
table, the origin on the table plane under the object's middle. Sizes follow household objects; each
object's README in ``objects/<name>/`` gives the numbers and where they come from.

Each builder returns a :class:`trimesh.Trimesh` that is watertight and has positive volume. Booleans
go through trimesh with the ``manifold`` engine (manifold3d), which keeps results watertight.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh

MM = 1e-3  # the design numbers below are in millimetres, converted here once


def lathe(profile_mm: list[tuple[float, float]], sections: int = 48) -> trimesh.Trimesh:
    """Revolve an (r, z) profile about the z axis.

    profile_mm : list of (r, z) in millimetres, from the axis at the bottom to the axis at the top,
        counter-clockwise in the (r, z) half-plane; the first and last points have r = 0.
    """
    pts = np.asarray(profile_mm, dtype=float) * MM
    if pts[0, 0] != 0.0 or pts[-1, 0] != 0.0:
        raise ValueError("a lathe profile must start and end on the axis (r = 0)")
    mesh = trimesh.creation.revolve(pts, sections=sections)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def rounded_box(size_mm: tuple[float, float, float], radius_mm: float) -> trimesh.Trimesh:
    """A box of outer size ``size_mm`` (x, y, z), edges and corners rounded by ``radius_mm``.

    Built as the convex hull of eight corner spheres, so it is convex and watertight; its base
    lies on z = 0.
    """
    half = np.asarray(size_mm, dtype=float) * MM / 2.0 - radius_mm * MM
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=radius_mm * MM)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    points = np.concatenate([sphere.vertices + c for c in corners])
    mesh = trimesh.convex.convex_hull(points)
    mesh.apply_translation([0.0, 0.0, size_mm[2] * MM / 2.0])
    return mesh


def rounded_bar(size_mm: tuple[float, float, float], radius_mm: float,
                segments: int = 8) -> trimesh.Trimesh:
    """A bar along x of outer size ``size_mm`` whose four long edges are rounded by ``radius_mm``.

    The cross-section is a rounded rectangle of ``4 * segments`` points, extruded with flat ends:
    convex, watertight, and exactly representable by one hull of ``8 * segments`` vertices.
    The base lies on z = 0.
    """
    sx, sy, sz = (v * MM for v in size_mm)
    r = radius_mm * MM
    cy, cz = sy / 2 - r, sz / 2 - r
    section = []
    for k, (ky, kz) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        for t in np.linspace(0.0, np.pi / 2, segments) + k * np.pi / 2:
            section.append((ky * cy + r * np.cos(t), kz * cz + r * np.sin(t)))
    section = np.asarray(section)
    ends = [np.column_stack([np.full(len(section), x), section]) for x in (-sx / 2, sx / 2)]
    mesh = trimesh.convex.convex_hull(np.concatenate(ends))
    mesh.apply_translation([0.0, 0.0, sz / 2])
    return mesh


def tube(path: np.ndarray, radius: float, ring: int = 14) -> trimesh.Trimesh:
    """A round tube of ``radius`` (metres) swept along ``path`` ((n, 3) metres), with flat end caps.

    Frames are carried along the path by parallel transport (no twist), so the surface is smooth;
    the result is closed by construction (ring quads plus two fans).
    """
    path = np.asarray(path, dtype=float)
    n = len(path)
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    # initial normal: any vector perpendicular to the first tangent
    seed = np.array([0.0, 0.0, 1.0]) if abs(tangents[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.cross(tangents[0], seed)
    normal /= np.linalg.norm(normal)
    normals = np.empty_like(path)
    for i in range(n):
        if i:
            normal = normal - tangents[i] * np.dot(normal, tangents[i])
            normal /= np.linalg.norm(normal)
        normals[i] = normal
    binormals = np.cross(tangents, normals)
    angles = 2.0 * np.pi * np.arange(ring) / ring
    circle = np.cos(angles)[None, :, None] * normals[:, None, :] + np.sin(angles)[None, :, None] * (
        binormals[:, None, :]
    )
    rings = path[:, None, :] + radius * circle  # (n, ring, 3)
    vertices = np.concatenate([rings.reshape(-1, 3), path[[0, -1]]])
    start, end = n * ring, n * ring + 1
    faces = []
    for i in range(n - 1):
        for j in range(ring):
            a, b = i * ring + j, i * ring + (j + 1) % ring
            c, d = a + ring, b + ring
            faces += [[a, b, d], [a, d, c]]
    for j in range(ring):
        faces.append([start, (j + 1) % ring, j])
        faces.append([end, (n - 1) * ring + j, (n - 1) * ring + (j + 1) % ring])
    mesh = trimesh.Trimesh(vertices, np.asarray(faces), process=True)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def union(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Boolean union with manifold3d; the result is checked to be watertight."""
    out = trimesh.boolean.union(meshes, engine="manifold")
    if not out.is_watertight:
        raise RuntimeError("boolean union produced a mesh that is not watertight")
    return out


# --- the nine objects -------------------------------------------------------------------------


def cd_case() -> trimesh.Trimesh:
    """Jewel case, 142 x 125 x 10 mm, lying flat; edges rounded by 1.5 mm."""
    return rounded_box((142.0, 125.0, 10.0), 1.5)


def cereal_box() -> trimesh.Trimesh:
    """Cereal box, 190 wide x 70 deep x 270 mm tall, standing."""
    box = trimesh.creation.box(extents=np.array([190.0, 70.0, 270.0]) * MM)
    box.apply_translation([0.0, 0.0, 0.135])
    return box


def coil() -> trimesh.Trimesh:
    """Helical coil of 12 mm round wire, 80 mm outer diameter, 5 turns, 110 mm long, standing.

    The helix radius is (80 - 12) / 2 = 34 mm; the wire centre rises from 6 mm to 104 mm, a pitch
    of 19.6 mm, leaving a 7.6 mm gap between turns.
    """
    turns, per_turn = 5, 32
    t = np.linspace(0.0, turns * 2.0 * np.pi, turns * per_turn + 1)
    r, z0, z1 = 34.0 * MM, 6.0 * MM, 104.0 * MM
    path = np.stack([r * np.cos(t), r * np.sin(t), z0 + (z1 - z0) * t / t[-1]], axis=1)
    return tube(path, 6.0 * MM, ring=14)


def pitcher() -> trimesh.Trimesh:
    """Lidded pitcher: tapered round body 120 mm at the base, 98 mm at the lid, 200 mm tall,
    a pouring spout at +x and a closed handle loop at -x (a hole about 25 x 70 mm)."""
    body = lathe(
        [(0, 0), (56, 0), (60, 4), (58, 150), (52, 196), (49, 200), (0, 200)], sections=64
    )
    # spout: a cone lying along +x at the top of the body, its tip 24 mm beyond the rim
    spout = trimesh.creation.cone(radius=16 * MM, height=40 * MM, sections=24)
    spout.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    spout.apply_translation([38 * MM, 0.0, 184 * MM])
    # handle: a D-shaped loop of 9 mm wire, both ends buried in the body wall at -x
    s = np.linspace(0.0, 1.0, 40)
    x = -(50.0 + 42.0 * np.sin(np.pi * s)) * MM
    z = (170.0 - 110.0 * s) * MM
    handle = tube(np.stack([x, np.zeros_like(s), z], axis=1), 9.0 * MM, ring=12)
    return union([body, spout, handle])


def remote() -> trimesh.Trimesh:
    """TV remote: a 180 x 50 x 22 mm bar lying flat, its long edges rounded by 8 mm."""
    return rounded_bar((180.0, 50.0, 22.0), 8.0)


def soap_dispenser() -> trimesh.Trimesh:
    """Soap dispenser: oval bottle 75 x 50 x 140 mm, then a 45 mm pump (collar, stem, head) whose
    head carries a 30 mm nozzle pointing +x."""
    bottle = lathe([(0, 0), (34, 0), (37.5, 6), (37.5, 122), (26, 140), (0, 140)], sections=64)
    bottle.apply_scale([1.0, 50.0 / 75.0, 1.0])  # round 75 mm -> oval 75 x 50 mm
    collar = trimesh.creation.cylinder(radius=14 * MM, height=14 * MM, sections=32)
    collar.apply_translation([0.0, 0.0, 146 * MM])
    stem = trimesh.creation.cylinder(radius=5 * MM, height=18 * MM, sections=24)
    stem.apply_translation([0.0, 0.0, 160 * MM])
    head = trimesh.creation.cylinder(radius=13 * MM, height=16 * MM, sections=32)
    head.apply_translation([0.0, 0.0, 177 * MM])
    nozzle = trimesh.creation.cylinder(radius=4.5 * MM, height=30 * MM, sections=20)
    nozzle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    nozzle.apply_translation([22 * MM, 0.0, 180 * MM])
    return union([bottle, collar, stem, head, nozzle])


def soda_can() -> trimesh.Trimesh:
    """12 oz can: 66 mm body, 122 mm tall, the domed base's 50 mm standing ring, the necked top
    and the lid's raised 54 mm rim around a lid recessed by 3 mm."""
    return lathe(
        [
            (0, 4), (23, 4), (25, 0), (27, 0), (33, 9), (33, 108), (28.5, 117),
            (27.5, 122), (26, 122), (25.5, 119), (0, 119),
        ],
        sections=64,
    )


def water_bottle() -> trimesh.Trimesh:
    """500 ml bottle: 65 mm body to 140 mm, shoulder to a 26 mm neck, 30 mm cap, 210 mm tall."""
    return lathe(
        [
            (0, 0), (30, 0), (32.5, 3), (32.5, 140), (28, 156), (18, 170), (13, 176),
            (13, 186), (15, 186), (15, 210), (0, 210),
        ],
        sections=64,
    )


def martini_glass() -> trimesh.Trimesh:
    """Martini glass: 80 mm foot, 9 mm stem 90 mm long, conical bowl 115 mm across, 75 mm deep.

    The bowl is modelled solid (as if full): its outside, the surface a hand touches, is the
    glass's; a 2 mm shell would need many more convex parts for the same grasps.
    """
    return lathe(
        [
            (0, 0), (40, 0), (40, 3), (30, 5), (4.5, 8), (4.5, 94), (8, 96),
            (57.5, 169), (56, 170), (0, 170),
        ],
        sections=64,
    )


#: name -> builder, in the thesis' order.
BUILDERS: dict[str, Callable[[], trimesh.Trimesh]] = {
    "cd_case": cd_case,
    "cereal_box": cereal_box,
    "coil": coil,
    "pitcher": pitcher,
    "remote": remote,
    "soap_dispenser": soap_dispenser,
    "soda_can": soda_can,
    "water_bottle": water_bottle,
    "martini_glass": martini_glass,
}
