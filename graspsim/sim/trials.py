"""The public entry points of a grasp's trials: :func:`shake`, :func:`close_grasp`, and
:func:`trial_runner`, the runner of a config's backend (``[shake] backend``): MuJoCo's C library
(:class:`graspsim.sim.rollout.TrialRunner`) or MuJoCo Warp
(:class:`graspsim.sim.warp_runner.WarpTrialRunner`). Above both, so neither imports the other's
caller."""

from __future__ import annotations

from graspsim.sim.closed import ClosedGrasp
from graspsim.sim.config import ShakeConfig
from graspsim.sim.grasp import Grasp, check_grasp
from graspsim.sim.rollout import ShakeResult, TrialRunner
from graspsim.sim.scene import ShakeScene, shake_scene
from graspsim.sim.warp_runner import WarpTrialRunner


def trial_runner(scene: ShakeScene, config: ShakeConfig) -> TrialRunner:
    """The runner of ``config.backend``: a TrialRunner, or a WarpTrialRunner for "warp" (which
    imports warp only when its first trials run)."""
    if config.backend == "warp":
        return WarpTrialRunner(scene, config)
    return TrialRunner(scene, config)


def shake(grasp: Grasp, trials: int = 10, seed: int = 0, config: ShakeConfig | None = None,
          nthread: int | None = None) -> ShakeResult:
    """Run ``trials`` perturbed grasp-and-shake trials of ``grasp`` (on ``config.backend``).

    Returns per-trial outcomes and diagnostics, the success rate over valid trials, the label
    (rate >= config.success_threshold), and the nominal closed-hand state. The same seed gives
    the same outcomes. Raises GraspError / UnknownObjectError for a grasp that cannot be run.
    """
    config = config or ShakeConfig()
    check_grasp(grasp)
    scene = shake_scene(grasp.object, config.scene, grasp.hand)
    return trial_runner(scene, config).shake(grasp, trials, seed, nthread)


def close_grasp(grasp: Grasp, config: ShakeConfig | None = None) -> ClosedGrasp | None:
    """Only approach and close the nominal grasp (as a trial does) and return the closed state;
    None when the grasp's start is invalid or the closing was unstable."""
    config = config or ShakeConfig()
    check_grasp(grasp)
    runner = TrialRunner(shake_scene(grasp.object, config.scene, grasp.hand), config)
    return runner.close(grasp, runner.nominal_trial(grasp))
