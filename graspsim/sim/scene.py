"""The grasp-and-shake scene: a hand (the Barrett unless another is named, graspsim.assets.hands),
one object resting on a table, and the sensors that the trial's outcome is read from. Composed
with dm_control.mjcf, compiled once per object, setting and hand, reused for every trial.

World frame = table frame: the table top is z = 0, the object rests at its resting pose
(``ObjectModel.resting_pos/quat``), raised by its riser's height where it is presented on one
(``ObjectModel.riser``: a box post centred under its centre of mass), so a grasp's palm pose in
the world is ``T_world_object @ grasp.pose``. The table and the riser are the geoms of one static
body, ``support``.

Sensors (one row of ``sensordata`` per step, read by :mod:`graspsim.sim.outcome`):

- ``object_in_palm_pos`` / ``object_in_palm_quat``: the object's centre of mass and inertial
  frame in the palm frame (slip is measured there);
- ``object_pos``: the object frame's origin in the world; ``palm_pos``: the palm's;
- ``hand_object``: contacts between the hand (palm subtree) and the object: count, min distance;
- ``link_<body>``: contacts of each hand link body with the object: count;
- ``object_table``: contacts between the object and the support (table or riser): count;
- ``any_contact``: every contact in the scene: count, min distance (deepest penetration).
"""

from __future__ import annotations

import copy
import dataclasses
import functools

import mujoco
import numpy as np
from dm_control import mjcf

from graspsim.assets.hands import DEFAULT_HAND, HandSpec, get_hand
from graspsim.assets.objects import ObjectModel
from graspsim.assets.objects import load as load_object
from graspsim.errors import ConfigError, check_field_types
from graspsim.rotations import quat_to_mat

TABLE_HALF_SIZE = (0.5, 0.5, 0.02)  # metres: a 1 m x 1 m table, 4 cm thick, top at z = 0


INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


@dataclasses.dataclass(frozen=True)
class SceneSettings:
    """Physics options of the shake scene.

    timestep : s. 2 ms, the hand's design step (models/barrett/README.md).
    impratio : ratio of frictional to normal constraint impedance; 100 is the hand's tuned value
        (a held 0.5 kg box creeps 0.08 mm/s at 100, 0.76 mm/s at 10).
    noslip_iterations : MuJoCo's post-solver slip removal; 0 (off) by default: it costs about
        2x and the elliptic cone with impratio 100 already holds objects.
    integrator : "Euler" (actuator damping explicit): with "implicitfast" a held object lags its
        accelerating hand and marginal grasps' labels depend on the time step
        (models/barrett/README.md, log 9; ``graspsim validate``'s lag checks).
    """

    timestep: float = 0.002
    impratio: float = 100.0
    noslip_iterations: int = 0
    integrator: str = "Euler"
    cone: str = "elliptic"
    table_friction: float = 0.5

    def __post_init__(self):
        check_field_types(self, "[shake.scene]")
        if not 0.0 < self.timestep <= 0.1:
            raise ConfigError(f"[shake.scene] timestep: {self.timestep!r} s must lie in (0, 0.1] "
                              "(the hand's design step is 0.002)")
        if self.impratio < 1.0:
            raise ConfigError(f"[shake.scene] impratio: {self.impratio!r} must be >= 1 "
                              "(MuJoCo's default is 1; the shake scene's 100)")
        if self.noslip_iterations < 0 or self.table_friction <= 0:
            raise ConfigError("[shake.scene] noslip_iterations must be >= 0 and table_friction "
                              "> 0")
        if self.integrator.lower() not in INTEGRATORS or self.cone.lower() not in CONES:
            raise ConfigError(f"[shake.scene] integrator must be one of {sorted(INTEGRATORS)} "
                              f"and cone one of {sorted(CONES)}, got {self.integrator!r} / "
                              f"{self.cone!r}")

    def apply(self, opt) -> None:
        """Set these options on a compiled model's ``opt`` (an ``MjOption``), so that rigs
        built outside the shake scene (``graspsim validate``) step with the scene's physics."""
        opt.timestep = self.timestep
        opt.impratio = self.impratio
        opt.noslip_iterations = self.noslip_iterations
        opt.integrator = INTEGRATORS[self.integrator.lower()]
        opt.cone = CONES[self.cone.lower()]


@dataclasses.dataclass(frozen=True)
class SensorSlice:
    """Where a sensor's values lie in ``data.sensordata``: start ``adr``, ``dim`` values."""

    adr: int
    dim: int


class ShakeScene:
    """A compiled scene of the hand and one object. Build with :func:`shake_scene` (cached).

    model : the compiled MjModel; do not edit it, take :meth:`model_copy` per grasp.
    hand_spec : the hand's HandSpec; hand : its hand class bound to ``model`` (prefix
        "<hand name>/", e.g. "barrett/"); :meth:`bind_hand` binds it to a model copy.
    object : the ObjectModel; object_body : id of its body; object_qpos : slice of its free
        joint's qpos (7: position, quaternion w x y z); object_geoms : its collision geom ids.
    sensors : name -> SensorSlice into data.sensordata.
    """

    def __init__(self, model: mujoco.MjModel, obj: ObjectModel, settings: SceneSettings,
                 hand: HandSpec | None = None):
        self.model = model
        self.settings = settings
        self.object = obj
        self.hand_spec = hand or get_hand(DEFAULT_HAND)
        self.hand = self.bind_hand(model)
        self.object_body = model.body(f"{obj.name}/{obj.name}").id
        free = model.body(f"{obj.name}/").id
        joint = int(model.body_jntadr[free])
        adr = int(model.jnt_qposadr[joint])
        self.object_qpos = slice(adr, adr + 7)
        self.object_dof = slice(int(model.jnt_dofadr[joint]), int(model.jnt_dofadr[joint]) + 6)
        self.object_geoms = np.array([g for g in range(model.ngeom)
                                      if model.geom_bodyid[g] == self.object_body
                                      and model.geom_contype[g]])
        self.table_geom = model.geom("table").id
        support = model.body("support").id
        #: the table's and the riser's geoms: what the object rests on, what fingers must spare
        self.support_geoms = frozenset(g for g in range(model.ngeom)
                                       if model.geom_bodyid[g] == support)
        self.hand_geoms = np.array(self.hand.geom_ids)
        self.sensors = {
            model.sensor(i).name: SensorSlice(int(model.sensor_adr[i]), int(model.sensor_dim[i]))
            for i in range(model.nsensor)
        }
        self.link_bodies = self.hand_spec.link_bodies

    def bind_hand(self, model: mujoco.MjModel):
        """The scene's hand class bound to ``model`` (the scene's model or a copy of it)."""
        return self.hand_spec.hand_class(model, prefix=f"{self.hand_spec.name}/")

    @property
    def object_pose(self) -> np.ndarray:
        """(4, 4) the object's resting pose in the world (its pose at qpos0)."""
        pose = np.eye(4)
        pose[:3, :3] = quat_to_mat(self.model.qpos0[self.object_qpos][3:])
        pose[:3, 3] = self.model.qpos0[self.object_qpos][:3]
        return pose

    def palm_pose(self, grasp_pose: np.ndarray) -> np.ndarray:
        """(4, 4) world pose of a palm pose given in the object frame (at the resting pose)."""
        return self.object_pose @ np.asarray(grasp_pose, dtype=float)

    def model_copy(self) -> mujoco.MjModel:
        """A private copy of the compiled model (for a grasp's wrist mount and perturbations)."""
        return copy.copy(self.model)

    def sensor(self, sensordata: np.ndarray, name: str) -> np.ndarray:
        """The columns of sensor ``name`` in ``sensordata`` (..., nsensordata)."""
        s = self.sensors[name]
        return sensordata[..., s.adr:s.adr + s.dim]


def compose(obj: ObjectModel, settings: SceneSettings,
            hand: HandSpec | None = None) -> mjcf.RootElement:
    """The scene as a dm_control MJCF model (not compiled), with ``hand`` (the Barrett if None)."""
    hand = hand or get_hand(DEFAULT_HAND)
    arena = mjcf.RootElement(model=f"shake_{obj.name}")
    arena.visual.__getattr__("global").offwidth = 1280
    arena.visual.__getattr__("global").offheight = 960
    arena.worldbody.add("light", name="top", pos=[0, 0, 1.5], dir=[0, 0, -1], directional=True)
    arena.worldbody.add("light", name="side", pos=[0.8, -0.8, 1.0], dir=[-1, 1, -1],
                        diffuse=[0.3, 0.3, 0.3])
    support = arena.worldbody.add("body", name="support")
    support.add("geom", name="table", type="box", size=list(TABLE_HALF_SIZE),
                pos=[0, 0, -TABLE_HALF_SIZE[2]], rgba=[0.55, 0.45, 0.35, 1],
                friction=[settings.table_friction, 0.005, 0.0001])
    lift = 0.0
    if obj.riser is not None:
        lift = float(obj.riser[2])
        rot = quat_to_mat(obj.resting_quat)
        com = rot @ obj.com + obj.resting_pos
        support.add("geom", name="riser", type="box", size=list(np.asarray(obj.riser) / 2),
                    pos=[com[0], com[1], lift / 2], rgba=[0.45, 0.45, 0.5, 1],
                    friction=[settings.table_friction, 0.005, 0.0001])
    obj_mjcf = mjcf.from_path(str(obj.mjcf))
    frame = arena.worldbody.attach(obj_mjcf)
    frame.pos = list(np.asarray(obj.resting_pos) + [0.0, 0.0, lift])
    frame.quat = list(obj.resting_quat)
    frame.add("freejoint")
    mount = arena.worldbody.add("site", name="hand_mount", pos=[0, 0, 0.5])
    hand_mjcf = mjcf.from_path(str(hand.mjcf))
    hand_mjcf.model = hand.name  # the prefix of its names in the scene: "<hand name>/"
    mount.attach(hand_mjcf)
    # after attaching: the hand's <option> merged into the arena's, the settings override it
    arena.option.timestep = settings.timestep
    arena.option.impratio = settings.impratio
    arena.option.integrator = settings.integrator
    arena.option.cone = settings.cone
    arena.option.noslip_iterations = settings.noslip_iterations

    body = obj_mjcf.find("body", obj.name)
    palm = hand_mjcf.find("body", "palm")
    add = arena.sensor.add
    # "body" is the inertial frame: slip is measured at the object's centre of mass
    add("framepos", name="object_in_palm_pos", objtype="body", objname=body,
        reftype="xbody", refname=palm)
    add("framequat", name="object_in_palm_quat", objtype="body", objname=body,
        reftype="xbody", refname=palm)
    add("framepos", name="object_pos", objtype="xbody", objname=body)
    add("framepos", name="palm_pos", objtype="xbody", objname=palm)
    add("contact", name="hand_object", subtree1=palm, body2=body, data="found dist",
        reduce="mindist")
    for link in hand.link_bodies:
        add("contact", name=f"link_{link}", body1=hand_mjcf.find("body", link), body2=body,
            data="found", reduce="mindist")
    add("contact", name="object_table", body1=support, body2=body, data="found",
        reduce="mindist")
    add("contact", name="any_contact", data="found dist", reduce="mindist")
    return arena


def compile_scene(arena: mjcf.RootElement) -> mujoco.MjModel:
    """Compile a dm_control scene with MuJoCo directly (no dm_control Physics, no renderer)."""
    return mujoco.MjModel.from_xml_string(arena.to_xml_string(), arena.get_assets())


@functools.lru_cache(maxsize=32)
def _cached_scene(folder: str, settings: SceneSettings, hand_name: str) -> ShakeScene:
    obj = load_object(folder)
    hand = get_hand(hand_name)
    return ShakeScene(compile_scene(compose(obj, settings, hand)), obj, settings, hand)


def shake_scene(object_name: str, settings: SceneSettings | None = None,
                hand: str = DEFAULT_HAND) -> ShakeScene:
    """The compiled scene for an object (name or built folder) and a hand (name, ``graspsim
    hand list``), cached per object, settings and hand."""
    obj = load_object(object_name)
    return _cached_scene(str(obj.folder), settings or SceneSettings(), hand)
