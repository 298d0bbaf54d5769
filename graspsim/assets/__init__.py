"""What MuJoCo simulates: the object library and the Barrett hand.

The names below are loaded on first use (:mod:`graspsim.lazy`), so that the MuJoCo-free
modules (the object meshes, ``geometry``, ``mesh_distance``, ``sdf``, ``barrett``) can be
imported without loading MuJoCo.
"""

from graspsim.lazy import lazy_package

__all__ = lazy_package(__name__, {
    "graspsim.assets.hand": ("FINGER_CLOSE", "BarrettHand", "HandConfiguration",
                             "WristSingularityError", ("load_hand", "load_model")),
    "graspsim.assets.kinematics": ("HandKinematics", "VirtualContacts"),
    "graspsim.assets.objects": ("ObjectModel", ("build_object", "build"), "build_user_mesh",
                                ("load_object", "load")),
})
