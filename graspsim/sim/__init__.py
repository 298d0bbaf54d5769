"""MuJoCo in motion: grasps, the shake scene, open-loop trials and their outcomes."""

from graspsim.sim.closed import ClosedGrasp
from graspsim.sim.config import ShakeConfig
from graspsim.sim.grasp import (
    Grasp,
    GraspError,
    check_grasp,
    load_grasp,
    reference_grasp,
    reference_grasps,
)
from graspsim.sim.outcome import TrialOutcome
from graspsim.sim.rollout import ShakeResult, TrialRunner
from graspsim.sim.scene import SceneSettings, ShakeScene, shake_scene
from graspsim.sim.trials import close_grasp, shake, trial_runner

__all__ = [
    "ClosedGrasp",
    "Grasp",
    "GraspError",
    "SceneSettings",
    "ShakeConfig",
    "ShakeResult",
    "ShakeScene",
    "TrialOutcome",
    "TrialRunner",
    "check_grasp",
    "close_grasp",
    "load_grasp",
    "reference_grasp",
    "reference_grasps",
    "shake",
    "shake_scene",
    "trial_runner",
]
