"""The Barrett hand's named numbers, importable without MuJoCo (the metrics use them): its
fingers, its joint limits and its full-closing finger command, as ``models/barrett/barrett.xml``
sets them (tests/test_hand.py checks the limits against the compiled model). The limits' sources
(models/barrett/README.md, log 2): proximal 0..2.44 rad and distal 0..0.84 rad (140 and 48 deg) as
in the public Barrett URDFs (jhu-lcsr bhand_model, RobotnikAutomation barrett_hand_common,
dexsuite dex-urdf); the spread 0..pi as in GraspIt!'s ``models/robots/Barrett/Barrett.xml``.
"""

from __future__ import annotations

import math

from graspsim.paths import MODELS_DIR

#: The hand's model folder and its MJCF (the hand alone, attachable with dm_control.mjcf).
BARRETT_DIR = MODELS_DIR / "barrett"
BARRETT_XML = BARRETT_DIR / "barrett.xml"

#: The fingers: F1 and F2 on the spread knuckles, F3 the thumb.
FINGERS: tuple[str, ...] = ("f1", "f2", "f3")

#: Joint limits, rad: the spread (both knuckles), each finger's proximal and distal joint.
SPREAD_LIMIT: tuple[float, float] = (0.0, math.pi)
PROXIMAL_LIMIT: tuple[float, float] = (0.0, 2.44)
DISTAL_LIMIT: tuple[float, float] = (0.0, 0.84)
#: Finger command that closes a finger fully with full squeeze (the top of its ctrlrange).
FINGER_CLOSE = 2.5
