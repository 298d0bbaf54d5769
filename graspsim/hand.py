"""The Barrett hand's public face: ``graspsim.hand.BarrettHand.load()``.

See :mod:`graspsim.assets.hand` (model, commands, virtual contacts) and
:mod:`graspsim.assets.kinematics` (batched numpy forward kinematics).
"""

from graspsim.assets.hand import (
    FINGER_CLOSE,
    FINGERTIP_FORCE_N,
    BarrettHand,
    HandConfiguration,
    WristSingularityError,
    hand_info,
    load_model,
)
from graspsim.assets.kinematics import HandKinematics, VirtualContacts

__all__ = [
    "FINGER_CLOSE",
    "FINGERTIP_FORCE_N",
    "BarrettHand",
    "HandConfiguration",
    "HandKinematics",
    "VirtualContacts",
    "WristSingularityError",
    "hand_info",
    "load_model",
]
