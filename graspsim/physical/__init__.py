"""Physical grasp trials: real robots' outcomes to hold the simulation against.

A physical trial is one grasp executed on a real robot, with what the robot observed: whether
the object was lifted, and how much of a stability trajectory it stayed held through. This stage
sits beside :mod:`graspsim.data` (which makes simulated grasp records): it reads published
physical trials into one documented table, in graspsim's units and frames, so that the same
grasps can be re-simulated and their simulated labels compared with the real outcomes.

- :mod:`~graspsim.physical.table`: the physical-trial table (columns, units, format),
  :func:`write_trials` and :func:`read_trials`;
- :mod:`~graspsim.physical.graspa`: :func:`read_graspa` (the GRASPA 1.0 benchmark's Panda
  grasps on YCB objects) and :func:`read_csv_trials` (a plain CSV);
- :mod:`~graspsim.physical.frames`: :func:`convention_report`, which checks which point and axes
  of the hand a pose places by asking, for each candidate convention, how often the object lies
  between the open fingers.

Nothing here loads MuJoCo (numpy, pyarrow and trimesh only).
"""

from graspsim.physical.frames import board_check, convention_report
from graspsim.physical.graspa import YCB_MASSES, read_csv_trials, read_graspa, read_masses
from graspsim.physical.table import (
    COLUMNS,
    FORMAT,
    FORMAT_VERSION,
    UNITS,
    PhysicalTrialError,
    check_trials,
    read_trials,
    trials_schema,
    write_trials,
)

__all__ = [
    "COLUMNS",
    "FORMAT",
    "FORMAT_VERSION",
    "PhysicalTrialError",
    "UNITS",
    "YCB_MASSES",
    "board_check",
    "check_trials",
    "convention_report",
    "read_csv_trials",
    "read_graspa",
    "read_masses",
    "read_trials",
    "trials_schema",
    "write_trials",
]
