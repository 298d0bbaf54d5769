"""Which point and axes of the hand a physical trial's hand pose places: the frame-convention
check.

GRASPA stores each grasp as a 4x4 transform of its "Panda Hand" end effector in the board frame,
without saying which point of the hand it places. The gripper model GRASPA ships
(``panda_gripper/panda_gripper_8_contacts.xml``, Simox, millimetres) has the hand root
``gripper_root`` at the flange, the tcp ``panda_tcp`` (and ``panda_gcp``) at z = 105 mm, and two
prismatic fingers at y = +-40 mm, z = 58.4 mm, closing along -+y by 0..40 mm each. Each finger
carries four contact cubes (``iv_8contacts/finger_1_000N_collision.iv``: 6.5 x 15 x 6.5 mm at
x = +-5.75 mm, z = 39.25 and 50.75 mm above the finger's origin, reaching 15 mm outward from the
finger's inner face), so in the hand-root frame the open pads span x in +-9 mm, z in
94.4..112.4 mm and |y| in 40..55 mm; the space between them (:data:`BETWEEN_BOX`) is where a
grasped object must be when the fingers close.

:data:`CONVENTIONS` are the candidate readings of a stored pose P (``hand_pos``, ``hand_quat``):
P is the tcp (``tcp``), the hand root (``root``), either with the approach axis flipped (a 180
degree turn about x: ``tcp_flipped``, ``root_flipped``), the tcp with the closing axis along P's
x instead of y (``tcp_closing_x``), or the object's pose in the tcp frame, Simox's own
``Grasp`` convention (``object_in_tcp``). For each reading and each trial the object's mesh,
placed at its pose, is tested against the open hand (:func:`hand_checks`):

- ``between``: the object lies between the open fingers: a surface point of the mesh (its
  vertices and 20,000 seeded surface samples) lies inside :data:`BETWEEN_BOX`, or the middle of
  a closing segment (the line through a pad pair's contact centres, or through the tcp, between
  y = -40 and +40 mm) is inside the object, or a closing segment crosses the mesh;
- ``pad_in_board``: a corner of a finger pad is below the board (world z < 0);
- ``pad_in_object``: a pad contact centre is inside the mesh (behind the outward normal of the
  nearest surface point; approximate near sharp edges);
- ``hand_in_board``: the hand root or a finger's origin is below the board;
- ``clear``: between, and no pad inside the object: the open hand straddles the object and can
  close on it (a reading that turns the closing axis puts the pads into a long object, which
  then fills the space between them too).

:func:`convention_report` gives each share over the grasped trials (the robot lifted the
object, so it was between the fingers) and over all, and chooses the convention with the largest
share of clear grasped trials among those that put the hand into the board in at most
:data:`MAX_HAND_IN_BOARD` of the trials (a reading that drives the hand through the board is not
how the robot moved). :func:`board_check` checks the world frame first: z up, the
board's surface at z = 0 (each object's placed mesh rests with its lowest point near z = 0).

On GRASPA's 335 grasps (layouts 0 and 1, 248 grasped) the board frame is z up with every
object's lowest point 1.2 to 3.7 mm below z = 0, and the poses place the tcp: the object is
between the open fingers in 96.8% of the grasped trials (93.5% clear) and the hand is never below
the board. Read as the hand root the share is 12.9%; with the approach flipped 97.6%, but with
the hand below the board in 67% of the trials; with the closing axis along x 96.8%, but with a
pad inside the object in 69% (24.6% clear); as Simox's object-in-tcp 2%. Under the tcp reading
a pad corner reaches below the board in 20% of the trials (down to 18.5 mm: the planners'
targets on flat objects, banana, hammer, tennis ball; the real fingers stop on the board).
"""

from __future__ import annotations

import math

import numpy as np

from graspsim.physical.table import PhysicalTrialError
from graspsim.rotations import quat_to_mat

#: The hand the check models (GRASPA's Franka Panda hand), by graspsim name.
PANDA_HAND = "parallel_jaw"
#: tcp above the hand root, m (panda_tcp).
TCP_OFFSET = 0.105
#: Open fingers' inner faces at y = +-FINGER_Y, m; their origins at z = FINGER_BASE_Z.
FINGER_Y, FINGER_BASE_Z = 0.040, 0.0584
#: Pad contact cubes: centres' x and z (hand-root frame, m), half size in x and z, depth in y.
PAD_X = (-0.00575, 0.00575)
PAD_Z = (FINGER_BASE_Z + 0.03925, FINGER_BASE_Z + 0.05075)
PAD_HALF, PAD_DEPTH = 0.00325, 0.015
#: The space between the open pads, hand-root frame, m: (low corner, high corner).
BETWEEN_BOX = (np.array([PAD_X[0] - PAD_HALF, -FINGER_Y, PAD_Z[0] - PAD_HALF]),
               np.array([PAD_X[1] + PAD_HALF, FINGER_Y, PAD_Z[1] + PAD_HALF]))
#: The closing lines tested (x, z) in the hand-root frame: the four pad pairs and the tcp.
CLOSING_LINES = np.array([(x, z) for x in PAD_X for z in PAD_Z] + [(0.0, TCP_OFFSET)])
#: Surface samples per mesh besides its vertices (seeded: the check is deterministic).
SURFACE_SAMPLES = 20_000
#: Largest share of trials a chosen convention may put the hand root or a finger into the board.
MAX_HAND_IN_BOARD = 0.05
#: How far below z = 0 an object's placed mesh may reach and the board still count as z = 0, m.
BOARD_TOLERANCE = 0.005


def _pose(pos, rot) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, pos
    return m


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


_TO_ROOT = _pose((0, 0, -TCP_OFFSET), np.eye(3))
#: name -> (what the stored pose P is taken to be, P's offset to the hand root, or None for
#: object_in_tcp, where the hand root is O P^-1 T(-tcp) for the object's pose O).
CONVENTIONS: dict[str, tuple[str, np.ndarray | None]] = {
    "tcp": ("P is the tcp (panda_tcp), hand axes as stored", _TO_ROOT),
    "root": ("P is the hand root (gripper_root); the tcp is 105 mm along its z", np.eye(4)),
    "tcp_flipped": ("P is the tcp with the approach axis flipped (180 deg about x)",
                    _pose((0, 0, 0), _rot_x(math.pi)) @ _TO_ROOT),
    "root_flipped": ("P is the hand root with the approach axis flipped (180 deg about x)",
                     _pose((0, 0, 0), _rot_x(math.pi))),
    "tcp_closing_x": ("P is the tcp with the closing axis along P's x (90 deg about z)",
                      _pose((0, 0, 0), _rot_z(math.pi / 2)) @ _TO_ROOT),
    "object_in_tcp": ("P is the object's pose in the tcp frame (Simox's Grasp convention)", None),
}


def _rows(rows) -> list[dict]:
    return rows.to_pylist() if hasattr(rows, "to_pylist") else list(rows)


class _Mesh:
    """A mesh's surface points (with outward normals) and triangles in its own frame, with
    their search trees."""

    def __init__(self, path: str):
        import trimesh
        from scipy.spatial import cKDTree

        try:
            mesh = trimesh.load(path, force="mesh")
        except (OSError, ValueError) as exc:
            raise PhysicalTrialError(f"{path}: trimesh cannot read the mesh ({exc})") from None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise PhysicalTrialError(f"{path}: holds no triangle mesh")
        samples, faces = trimesh.sample.sample_surface(mesh, SURFACE_SAMPLES, seed=0)
        self.vertices = np.asarray(mesh.vertices, dtype=float)
        self.points = np.vstack([self.vertices, samples])
        self.normals = np.vstack([mesh.vertex_normals, mesh.face_normals[faces]])
        self.point_tree = cKDTree(self.points)
        self.triangles = self.vertices[np.asarray(mesh.faces)]
        self.centroids = self.triangles.mean(axis=1)
        self.centroid_tree = cKDTree(self.centroids)
        self.reach = float(np.linalg.norm(self.triangles - self.centroids[:, None], axis=2).max())

    def inside(self, points: np.ndarray) -> np.ndarray:
        """Whether each point (N, 3) is inside: behind the outward normal of the nearest
        surface point (approximate near sharp edges and for badly wound meshes)."""
        _, nearest = self.point_tree.query(points)
        return np.einsum("ij,ij->i", points - self.points[nearest], self.normals[nearest]) < 0


def _mesh(path: str, cache: dict) -> _Mesh:
    if path not in cache:
        cache[path] = _Mesh(path)
    return cache[path]


def _crossings(triangles: np.ndarray, lines: np.ndarray) -> list[np.ndarray]:
    """Per line (x, z), the y of each crossing of the lines along y with the triangles."""
    a, b, c = (triangles[:, i] for i in range(3))
    v0, v1 = (b - a)[:, [0, 2]], (c - a)[:, [0, 2]]
    det = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    ok = np.abs(det) > 1e-18  # a triangle seen edge-on along y is never crossed
    det = np.where(ok, det, 1.0)
    out = []
    for x, z in lines:
        v2 = np.array([x, z]) - a[:, [0, 2]]
        u = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / det
        v = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / det
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
        out.append(a[hit, 1] + u[hit] * (b - a)[hit, 1] + v[hit] * (c - a)[hit, 1])
    return out


def _pad_corners() -> np.ndarray:
    corners = []
    for side in (1, -1):
        for dx in (BETWEEN_BOX[0][0], BETWEEN_BOX[1][0]):
            for y in (FINGER_Y, FINGER_Y + PAD_DEPTH):
                for dz in (BETWEEN_BOX[0][2], BETWEEN_BOX[1][2]):
                    corners.append((dx, side * y, dz))
    return np.array(corners)


_PAD_CORNERS = _pad_corners()
_HAND_POINTS = np.array([(0, 0, 0), (0, FINGER_Y, FINGER_BASE_Z), (0, -FINGER_Y, FINGER_BASE_Z)])
#: The closing segments' middles (y = 0), hand-root frame.
_MIDDLES = np.array([(x, 0.0, z) for x, z in CLOSING_LINES])
_PAD_CENTRES = np.array([(x, side * (FINGER_Y + PAD_DEPTH / 2), z)
                         for side in (1, -1) for x in PAD_X for z in PAD_Z])
#: Balls along the closing axis that cover BETWEEN_BOX (hand-root frame), and their radius.
_BALL_STEP = 0.01
_BALLS = np.array([(0.0, y, (PAD_Z[0] + PAD_Z[1]) / 2)
                   for y in np.arange(-FINGER_Y, FINGER_Y + _BALL_STEP / 2, _BALL_STEP)])
_BALL_RADIUS = float(np.linalg.norm([BETWEEN_BOX[1][0], _BALL_STEP / 2,
                                     (BETWEEN_BOX[1][2] - BETWEEN_BOX[0][2]) / 2]))


def _near(tree, centres: np.ndarray, radius: float) -> np.ndarray:
    """Indices of the tree's points within ``radius`` of any of ``centres`` (some repeated)."""
    found = tree.query_ball_point(centres, radius, return_sorted=False)
    return np.concatenate([np.asarray(f, dtype=np.intp) for f in found])


def hand_root_pose(row: dict, convention: str) -> np.ndarray:
    """The hand root's 4x4 world pose (m) of a trial's stored hand pose, read by ``convention``
    (a key of :data:`CONVENTIONS`)."""
    if convention not in CONVENTIONS:
        raise PhysicalTrialError(f"unknown frame convention {convention!r}: known are "
                                 f"{list(CONVENTIONS)}")
    stored = _pose(row["hand_pos"], quat_to_mat(row["hand_quat"]))
    offset = CONVENTIONS[convention][1]
    if offset is None:
        obj = _pose(row["object_pos"], quat_to_mat(row["object_quat"]))
        return obj @ np.linalg.inv(stored) @ _TO_ROOT
    return stored @ offset


def hand_checks(row: dict, convention: str, mesh: _Mesh | None = None) -> dict:
    """The open hand against the object and the board for one trial under ``convention``:
    ``between``, ``clear``, ``pad_in_board``, ``pad_in_object`` and ``hand_in_board`` (bools;
    see the module docstring) and ``lowest_pad_z`` (m, the lowest pad corner's world z)."""
    mesh = mesh or _Mesh(row["mesh"])
    hand = hand_root_pose(row, convention)
    obj = _pose(row["object_pos"], quat_to_mat(row["object_quat"]))
    to_hand = np.linalg.inv(hand) @ obj  # object frame -> hand-root frame
    to_object = np.linalg.inv(to_hand)
    # the box between the pads, covered by balls along the closing axis, in the object frame
    balls = _BALLS @ to_object[:3, :3].T + to_object[:3, 3]
    near = _near(mesh.point_tree, balls, _BALL_RADIUS)
    points = mesh.points[near] @ to_hand[:3, :3].T + to_hand[:3, 3]
    between = bool(np.all((points >= BETWEEN_BOX[0]) & (points <= BETWEEN_BOX[1]), axis=1).any())
    if not between:  # the object may fill the space (no surface inside it) ...
        middles = _MIDDLES @ to_object[:3, :3].T + to_object[:3, 3]
        between = bool(mesh.inside(middles).any())
    if not between:  # ... or be a coarse mesh with no surface point inside: the segments
        close = _near(mesh.centroid_tree, balls, _BALL_RADIUS + mesh.reach)
        triangles = mesh.triangles[close] @ to_hand[:3, :3].T + to_hand[:3, 3]
        between = any(bool(np.any(np.abs(ys) < FINGER_Y))
                      for ys in _crossings(triangles, CLOSING_LINES))
    pads = _PAD_CENTRES @ to_object[:3, :3].T + to_object[:3, 3]
    world_z = lambda p: p @ hand[2, :3] + hand[2, 3]  # noqa: E731
    lowest = float(world_z(_PAD_CORNERS).min())
    in_object = bool(mesh.inside(pads).any())
    return {"between": between, "clear": between and not in_object,
            "pad_in_board": lowest < 0, "lowest_pad_z": lowest, "pad_in_object": in_object,
            "hand_in_board": bool(np.any(world_z(_HAND_POINTS) < 0))}


def board_check(rows, meshes: dict | None = None) -> dict:
    """Whether the world frame is the board's, z up with its surface at z = 0: per placed object
    (layout and object) the lowest and highest z of its mesh's vertices, m; ``z_up`` when every
    object rests within :data:`BOARD_TOLERANCE` of z = 0 and rises above it. meshes : a cache,
    mesh path -> loaded mesh, shared with other checks."""
    meshes = {} if meshes is None else meshes
    placed = {}
    for row in _rows(rows):
        key = (str(row["layout"]), row["object"], tuple(row["object_pos"]),
               tuple(row["object_quat"]))
        if key in placed:
            continue
        z = _mesh(row["mesh"], meshes).vertices @ quat_to_mat(row["object_quat"])[2] \
            + row["object_pos"][2]
        placed[key] = {"layout": key[0], "object": key[1], "min_z": float(z.min()),
                       "max_z": float(z.max())}
    entries = list(placed.values())
    lowest = [e["min_z"] for e in entries]
    return {
        "objects": entries,
        "min_z_range": [min(lowest), max(lowest)] if lowest else None,
        "max_abs_min_z": max((abs(v) for v in lowest), default=None),
        "z_up": bool(entries) and all(abs(e["min_z"]) <= BOARD_TOLERANCE and e["max_z"] > 0
                                      for e in entries),
        "tolerance": BOARD_TOLERANCE,
    }


def convention_report(rows, conventions=tuple(CONVENTIONS)) -> dict:
    """Per frame convention, how often the object lies between the open fingers (and the hand
    meets the board or the object), and the convention the trials follow.

    rows : physical-trial rows (dicts or a pyarrow Table); only the Panda hand's
    (:data:`PANDA_HAND`) are checked, the others are counted as skipped. Returns a dict:
    ``conventions`` (name -> ``description``, ``between_grasped``, ``between_success``,
    ``between_not_grasped``, ``between_all``, ``clear_grasped``, ``clear_all``,
    ``pad_in_board``, ``pad_in_object``,
    ``hand_in_board``: shares, the last three over all checked trials; ``lowest_pad_z``: the
    lowest pad corner over the trials, m), ``chosen`` (the rule of the module docstring),
    ``claimed`` (the rows' ``hand_frame`` values) and ``agrees`` (the chosen convention is the
    claimed one), the counts, and ``board`` (:func:`board_check`).
    """
    all_rows = _rows(rows)
    checked = [r for r in all_rows if r["hand"] == PANDA_HAND]
    meshes: dict[str, _Mesh] = {}
    results: dict[str, dict] = {}
    grasped = np.array([bool(r["grasped"]) for r in checked])
    success = np.array([bool(r["physical_success"]) for r in checked])
    for name in conventions:
        flags = [hand_checks(row, name, _mesh(row["mesh"], meshes)) for row in checked]

        def share(key, mask=None, flags=flags):
            values = np.array([f[key] for f in flags], dtype=bool)
            values = values if mask is None else values[mask]
            return float(values.mean()) if values.size else None

        results[name] = {
            "description": CONVENTIONS[name][0],
            "between_grasped": share("between", grasped),
            "between_success": share("between", success),
            "between_not_grasped": share("between", ~grasped),
            "between_all": share("between"),
            "clear_grasped": share("clear", grasped),
            "clear_all": share("clear"),
            "pad_in_board": share("pad_in_board"),
            "pad_in_object": share("pad_in_object"),
            "hand_in_board": share("hand_in_board"),
            "lowest_pad_z": min((f["lowest_pad_z"] for f in flags), default=None),
        }
    possible = [n for n in conventions if (results[n]["hand_in_board"] or 0) <= MAX_HAND_IN_BOARD]
    ranked = sorted(possible or list(conventions),
                    key=lambda n: -(results[n]["clear_grasped"] or 0.0))
    chosen = ranked[0] if checked else None
    claimed = sorted({r["hand_frame"] for r in checked})
    return {
        "rows": len(all_rows), "checked": len(checked), "skipped": len(all_rows) - len(checked),
        "grasped": int(grasped.sum()), "physical_successes": int(success.sum()),
        "board": board_check(checked, meshes) if checked else None,
        "conventions": results, "chosen": chosen, "claimed": claimed,
        "agrees": chosen is not None and claimed == [chosen],
        "rule": f"largest clear_grasped among the conventions with hand_in_board <= "
                f"{MAX_HAND_IN_BOARD}",
    }


def pose_cases(rows) -> dict[str, dict]:
    """Per trial id, :func:`hand_checks` under the convention its ``hand_frame`` names (the
    recorded poses as the replay reads them): which trials put a pad in the board or in the
    object, or have no object between the fingers."""
    cache: dict = {}
    return {r["trial_id"]: hand_checks(r, r.get("hand_frame") or "tcp", _mesh(r["mesh"], cache))
            for r in _rows(rows)}
