"""Numbers from a grasp: friction cones and wrench spaces, GraspIt! energies, the thesis metrics.

Array-level and MuJoCo-free: ``quality`` (cones, wrench spaces, epsilon, volume), ``energy``
(GraspIt!'s four planner energies) and ``metrics`` (the eleven metrics of the thesis' Table 3.1).
Inputs are SI (metres, radians); see each module's docstring for conventions.
"""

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

__all__ = [
    "NO_FORCE_CLOSURE",
    "WrenchSpaceQuality",
    "autograsp_quality_energy",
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
    "guided_potential_quality_energy",
    "l1_wrench_space",
    "linf_wrench_space",
    "max_radius",
    "parallel_symmetry",
    "perpendicular_symmetry",
    "potential_quality_energy",
    "potential_quality_scale",
    "skewness",
    "tangent_basis",
    "volume_enclosed",
    "wrench_space_quality",
    "wrench_volume_metric",
]
