"""A grasp: which object, where the palm goes in the object's frame, and the hand's pre-shape.

The hand pose is the hand's palm frame (the Barrett's, ``graspsim.assets.hand``, unless the grasp
names another hand: origin at the palm face's centre, +z the approach direction) expressed in the
object's frame (the frame of its mesh and
``model.xml``). A grasp serialises to JSON::

    {"object": "soda_can", "position": [x, y, z], "quaternion": [w, x, y, z],
     "spread": 0.0, "preshape": [0, 0, 0], "name": "...", "description": "...", "expect": "hold"}

Reference grasps, chosen as a person would, ship in ``objects/<name>/grasps.json``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from graspsim.assets.barrett import FINGER_CLOSE, SPREAD_LIMIT
from graspsim.assets.hand_names import DEFAULT_HAND, is_default_hand
from graspsim.errors import GraspsimError, refuse_unknown_keys
from graspsim.rotations import mat_to_quat, quat_to_mat

#: A quaternion whose norm is further than this from 1 is refused rather than normalised.
QUAT_TOLERANCE = 1e-3
#: A Barrett grasp's spread (rad) and pre-shape (finger commands, rad: 0 open .. FINGER_CLOSE).
SPREAD_RANGE = SPREAD_LIMIT
PRESHAPE_RANGE = (0.0, FINGER_CLOSE)
EXPECTATIONS = ("hold", "fail")


class GraspError(GraspsimError, ValueError):
    """A grasp that cannot be run: bad numbers, unknown object, or a pose inside the object."""


def _vector(value, n: int, field: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise GraspError(f"grasp {field} must be {n} numbers, got {value!r}") from exc
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise GraspError(f"grasp {field} must be {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclasses.dataclass(frozen=True)
class Grasp:
    """A grasp of ``object``.

    position : (3,) metres, the palm origin in the object frame
    quaternion : (4,) w x y z, the palm frame's orientation in the object frame (unit; a norm
        within 1e-3 of 1 is normalised, anything else refused)
    spread : rad, 0..pi (0: F1 and F2 side by side opposite F3; pi/3: three fingers 120 deg apart)
    preshape : (3,) rad, finger closure of F1, F2, F3 before closing (0 = open), 0..2.5
    name, description : for people; expect : "hold" or "fail" for reference grasps, else None
    hand : the hand (``graspsim hand list``), "barrett" by default and then left out of the
        JSON. Another hand's grasp gives one pre-shape value per finger in that hand's range
        (HandSpec.preshape_range: the parallel-jaw gripper's is each pad's travel from open, m,
        0..0.04) and a spread in its spread range (0 for a hand without spread).
    """

    object: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    spread: float = 0.0
    preshape: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    description: str = ""
    expect: str | None = None
    hand: str = DEFAULT_HAND

    def __post_init__(self):
        if not isinstance(self.object, str) or not self.object:
            raise GraspError("grasp object must be an object name such as 'soda_can'")
        set_ = object.__setattr__
        set_(self, "position", _vector(self.position, 3, "position"))
        quat = np.asarray(_vector(self.quaternion, 4, "quaternion"))
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > QUAT_TOLERANCE:
            raise GraspError(
                f"grasp quaternion {list(self.quaternion)} has norm {norm:.6g}, not 1: give a unit "
                "quaternion (w, x, y, z), e.g. [1, 0, 0, 0] for the object's own axes")
        set_(self, "quaternion", tuple(float(v) for v in quat / norm))
        spread = _vector([self.spread], 1, "spread")[0]
        spread, preshape = self._check_hand(spread)
        set_(self, "spread", spread)
        set_(self, "preshape", preshape)
        if self.expect is not None and self.expect not in EXPECTATIONS:
            raise GraspError(f"grasp expect must be 'hold', 'fail' or absent, got {self.expect!r}")

    def _check_hand(self, spread: float) -> tuple[float, tuple[float, ...]]:
        """The spread and pre-shape checked against the grasp's hand's ranges (its spec)."""
        from graspsim.assets.hands import UnknownHandError, get_hand

        try:
            spec = get_hand(self.hand)
        except UnknownHandError as exc:
            raise GraspError(f"grasp hand: {exc}") from exc
        low, high = spec.spread_range
        if not low <= spread <= high:
            span = f"{low:g}..{'pi' if high == math.pi else f'{high:g}'}"
            raise GraspError(f"grasp spread {spread} rad is outside {span} for hand "
                             f"{spec.name!r}" + (" (it has no spread: give 0)" if high == low
                                                 else ""))
        preshape = _vector(self.preshape, len(spec.fingers), "preshape")
        low, high = spec.preshape_range
        if not all(low <= v <= high for v in preshape):
            raise GraspError(f"grasp preshape {list(preshape)} must lie in {low}..{high} per "
                             f"finger for hand {spec.name!r}")
        return spread, preshape

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) the palm frame in the object frame, metres."""
        pose = np.eye(4)
        pose[:3, :3] = quat_to_mat(self.quaternion)
        pose[:3, 3] = self.position
        return pose

    @classmethod
    def from_pose(cls, object: str, pose, **kwargs) -> Grasp:
        """A grasp from a (4, 4) palm pose in the object frame."""
        pose = np.asarray(pose, dtype=float)
        return cls(object, tuple(pose[:3, 3]), tuple(mat_to_quat(pose[:3, :3])), **kwargs)

    @classmethod
    def restored(cls, object_name: str, position, quaternion, spread: float, preshape,
                 name: str = "", hand: str = DEFAULT_HAND) -> Grasp:
        """A grasp as a dataset record stores it, its quaternion kept bit for bit.

        The record's quaternion was normalised when the grasp was made; normalising it again
        can move its last bit (1.6% of random unit quaternions), which a shake trial's chaos
        amplifies, so a record's trials would not be re-run exactly. The usual checks apply, and
        a quaternion further than 1e-12 from unit norm is refused (it was not normalised here).
        """
        grasp = cls(object_name, position, quaternion, spread, preshape, name=name, hand=hand)
        exact = tuple(float(v) for v in quaternion)
        if abs(float(np.linalg.norm(exact)) - 1.0) > 1e-12:
            raise GraspError(f"grasp quaternion {list(exact)} is not a stored unit quaternion")
        object.__setattr__(grasp, "quaternion", exact)
        return grasp

    def to_dict(self) -> dict:
        """The grasp's JSON object (the module docstring's; ``hand`` only when not the default
        hand, :func:`graspsim.assets.hands.is_default_hand`)."""
        out = dataclasses.asdict(self)
        out["position"], out["quaternion"] = list(self.position), list(self.quaternion)
        out["preshape"] = list(self.preshape)
        if is_default_hand(self.hand):  # its grasps' JSON and rows stay as they were
            del out["hand"]
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Grasp:
        """A grasp from its JSON object; unknown keys are refused by name."""
        if not isinstance(data, dict):
            raise GraspError(f"a grasp must be a JSON object, got {type(data).__name__}")
        refuse_unknown_keys(data, cls, "grasp key(s)", GraspError)
        missing = [k for k in ("object", "position", "quaternion") if k not in data]
        if missing:
            raise GraspError(f"grasp is missing {missing}")
        return cls(**data)

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> Grasp:
        """A grasp from JSON text (GraspError when it is not valid JSON)."""
        try:
            return cls.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise GraspError(f"grasp is not valid JSON: {exc}") from exc


def load_grasp(path: str | Path) -> Grasp:
    """Read one grasp from a JSON file."""
    path = Path(path)
    if not path.is_file():
        raise GraspError(f"{path}: no such grasp file")
    return Grasp.from_json(path.read_text())


def check_grasp(grasp: Grasp):
    """Check a grasp against its object; return the object model.

    Refuses an unknown object (UnknownObjectError) and a palm origin inside the object's mesh.
    """
    import trimesh

    from graspsim.assets.objects import load

    model = load(grasp.object)
    # exact signed distance (positive inside): robust for a point on a symmetry axis, where a
    # ray test would graze vertices
    depth = trimesh.proximity.signed_distance(model.mesh, np.asarray(grasp.position)[None])[0]
    if depth > 0:
        where = [round(float(v), 4) for v in grasp.position]
        raise GraspError(
            f"grasp {grasp.name or ''} puts the palm at {where} m, "
            f"inside {grasp.object}: move it outside the object along -z of the palm (the "
            "approach direction points into the object)")
    return model


def reference_grasps(object_name: str, hand: str = DEFAULT_HAND) -> list[Grasp]:
    """The reference grasps of ``hand`` shipped in the object's folder (its spec's
    ``reference_grasps_file``: ``objects/<name>/grasps.json`` for the Barrett,
    ``grasps_<hand>.json`` for another hand)."""
    from graspsim.assets.hands import UnknownHandError, get_hand
    from graspsim.assets.objects import load

    try:
        file = get_hand(hand).reference_grasps_file
    except UnknownHandError:  # said below as the file it would be: the hand has none here
        file = f"grasps_{hand}.json"
    path = load(object_name).folder / file
    if not path.is_file():
        raise GraspError(f"{object_name} has no reference grasps for hand {hand!r} ({path} is "
                         "missing)")
    data = json.loads(path.read_text())
    extra = {} if is_default_hand(hand) else {"hand": hand}
    return [Grasp.from_dict({"object": object_name, **g, **extra}) for g in data["grasps"]]


def reference_grasp(object_name: str, name: str, hand: str = DEFAULT_HAND) -> Grasp:
    """One reference grasp by name (of ``hand``); the error lists the names there are."""
    grasps = reference_grasps(object_name, hand)
    for g in grasps:
        if g.name == name:
            return g
    names = ", ".join(g.name for g in grasps)
    raise GraspError(f"{object_name} has no reference grasp {name!r}: it has {names}")
