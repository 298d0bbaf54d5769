"""Numbers from a grasp: friction cones and wrench spaces, GraspIt! energies, the thesis metrics.

Array-level and MuJoCo-free: ``quality`` (cones, wrench spaces, epsilon, volume), ``energy``
(GraspIt!'s four planner energies) and ``metrics`` (the eleven metrics of the thesis' Table 3.1).
Integration with the objects, the hand and the simulator: ``distance`` (virtual contact -> object
surface: the object's signed-distance grids, ``graspsim.assets.sdf``, and exact mesh queries),
``batch`` (energies of n hand states from the numpy kinematics, no rollouts) and ``score``
(``graspsim.score``: close the hand, then energies, epsilon, volume and the eleven metrics).
Inputs are SI (metres, radians); see each module's docstring for conventions.

The names below are loaded on first use (:mod:`graspsim.lazy`), so that importing the
MuJoCo-free core (``import graspsim.scoring.quality``) loads neither MuJoCo nor the simulator.
"""

from graspsim.lazy import lazy_package

__all__ = lazy_package(__name__, {
    "graspsim.scoring.batch": (
        "BATCH_ENERGIES", "ScoringError", "VirtualContactState", "batch_energies",
        "sample_hand_states", "virtual_contact_state"),
    "graspsim.scoring.distance": ("SurfaceDistance", "SurfaceQuery", "object_surface"),
    "graspsim.assets.mesh_distance": ("MeshDistance", "closest_points_on_triangles"),
    "graspsim.assets.sdf": ("SignedDistanceGrid",),
    "graspsim.scoring.energy": (
        "autograsp_quality_energy", "contact_energy", "contact_energy_terms", "contact_offsets",
        "grasp_energies", "guided_potential_quality_energy", "potential_quality_energy",
        "potential_quality_scale"),
    "graspsim.scoring.metrics": (
        "epsilon_metric", "equilateralness", "finger_extension", "finger_limit",
        "finger_spread", "grasp_metrics", "grasp_volume", "parallel_symmetry",
        "perpendicular_symmetry", "skewness", "volume_enclosed", "wrench_volume_metric"),
    "graspsim.scoring.quality": (
        "NO_FORCE_CLOSURE", "WrenchSpaceQuality", "contact_wrenches", "friction_cone",
        "grasp_quality", "grasp_wrench_space", "l1_wrench_space", "linf_wrench_space",
        "max_radius", "tangent_basis", "wrench_space_quality"),
    "graspsim.scoring.score": ("GraspNotClosedError", "GraspScore", "score", "score_closed"),
})
