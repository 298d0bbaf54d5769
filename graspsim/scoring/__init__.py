"""Numbers from a grasp: friction cones and wrench spaces, GraspIt! energies, the thesis metrics.

Array-level and MuJoCo-free: ``quality`` (cones, wrench spaces, epsilon, volume), ``energy``
(GraspIt!'s four planner energies) and ``metrics`` (the eleven metrics of the thesis' Table 3.1).
Integration with the objects, the hand and the simulator: ``distance`` (virtual contact -> object
surface: a cached signed-distance grid and exact mesh queries), ``batch`` (energies of n hand
states from the numpy kinematics, no rollouts) and ``score`` (``graspsim.score``: close the hand,
then energies, epsilon, volume and the eleven metrics). Inputs are SI (metres, radians); see each
module's docstring for conventions.
"""

from graspsim.scoring.batch import (
    BATCH_ENERGIES,
    ScoringError,
    VirtualContactState,
    batch_energies,
    sample_hand_states,
    virtual_contact_state,
)
from graspsim.scoring.distance import (
    MeshDistance,
    SignedDistanceGrid,
    SurfaceDistance,
    SurfaceQuery,
    closest_points_on_triangles,
    object_surface,
)
from graspsim.scoring.energy import (
    autograsp_quality_energy,
    contact_energy,
    contact_energy_terms,
    contact_offsets,
    grasp_energies,
    guided_potential_quality_energy,
    potential_quality_energy,
    potential_quality_scale,
)
from graspsim.scoring.metrics import (
    epsilon_metric,
    equilateralness,
    finger_extension,
    finger_limit,
    finger_spread,
    grasp_metrics,
    grasp_volume,
    parallel_symmetry,
    perpendicular_symmetry,
    skewness,
    volume_enclosed,
    wrench_volume_metric,
)
from graspsim.scoring.quality import (
    NO_FORCE_CLOSURE,
    WrenchSpaceQuality,
    contact_wrenches,
    friction_cone,
    grasp_quality,
    grasp_wrench_space,
    l1_wrench_space,
    linf_wrench_space,
    max_radius,
    tangent_basis,
    wrench_space_quality,
)
from graspsim.scoring.score import (
    GraspNotClosedError,
    GraspScore,
    score,
    score_closed,
)

__all__ = [
    "BATCH_ENERGIES",
    "NO_FORCE_CLOSURE",
    "autograsp_quality_energy",
    "batch_energies",
    "closest_points_on_triangles",
    "contact_energy",
    "contact_energy_terms",
    "contact_offsets",
    "contact_wrenches",
    "epsilon_metric",
    "equilateralness",
    "finger_extension",
    "finger_limit",
    "finger_spread",
    "friction_cone",
    "grasp_energies",
    "grasp_metrics",
    "grasp_quality",
    "grasp_volume",
    "grasp_wrench_space",
    "GraspNotClosedError",
    "GraspScore",
    "guided_potential_quality_energy",
    "l1_wrench_space",
    "linf_wrench_space",
    "max_radius",
    "MeshDistance",
    "object_surface",
    "parallel_symmetry",
    "perpendicular_symmetry",
    "potential_quality_energy",
    "potential_quality_scale",
    "sample_hand_states",
    "score",
    "score_closed",
    "ScoringError",
    "SignedDistanceGrid",
    "skewness",
    "SurfaceDistance",
    "SurfaceQuery",
    "tangent_basis",
    "virtual_contact_state",
    "VirtualContactState",
    "volume_enclosed",
    "wrench_space_quality",
    "wrench_volume_metric",
    "WrenchSpaceQuality",
]
