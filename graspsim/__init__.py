"""graspsim: grasp labels from simulated grasp-and-shake trials and GraspIt!-style energies.

The package is laid out as a one-way pipeline (see README):

- ``graspsim.assets``   what MuJoCo simulates: objects (meshes, CoACD, MJCF, distance grids), hands
- ``graspsim.sim``      grasps, the shake scene, open-loop trials and their outcomes
- ``graspsim.scoring``  GraspIt!-style energies, wrench-space quality, the eleven metrics
- ``graspsim.learn``    the thesis' kd-tree, classifiers and precision filter (no MuJoCo)

The most used names are importable from here (``graspsim.shake``, ``graspsim.Grasp``); they are
loaded on first use so that ``import graspsim.learn`` never loads MuJoCo.
"""

import importlib
import os

__version__ = "0.1.0"

# Offscreen rendering on a machine without a display: EGL (Mesa's software renderer where there
# is no GPU). Set MUJOCO_GL=osmesa or glfw yourself to choose another backend.
os.environ.setdefault("MUJOCO_GL", "egl")

_LAZY = {
    "Grasp": "graspsim.sim",
    "ShakeConfig": "graspsim.sim",
    "shake": "graspsim.sim",
    "close_grasp": "graspsim.sim",
    "reference_grasp": "graspsim.sim",
    "reference_grasps": "graspsim.sim",
    "score": "graspsim.scoring",
}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'graspsim' has no attribute {name!r}")
