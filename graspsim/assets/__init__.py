"""What MuJoCo simulates: the object library and the Barrett hand."""

from graspsim.assets.hand import (
    FINGER_CLOSE,
    BarrettHand,
    HandConfiguration,
    WristSingularityError,
)
from graspsim.assets.hand import load_model as load_hand
from graspsim.assets.kinematics import HandKinematics, VirtualContacts
from graspsim.assets.objects import ObjectModel, build_user_mesh
from graspsim.assets.objects import build as build_object
from graspsim.assets.objects import load as load_object

__all__ = [
    "FINGER_CLOSE",
    "BarrettHand",
    "HandConfiguration",
    "HandKinematics",
    "VirtualContacts",
    "WristSingularityError",
    "load_hand",
    "ObjectModel",
    "build_object",
    "build_user_mesh",
    "load_object",
]
