"""Dataset generation: plausible grasps, scored and shaken, into a resumable Parquet dataset.

- :mod:`~graspsim.data.config`: the job's TOML config (``[dataset]``, ``[sampler]``,
  ``[shake]``), every key checked;
- :mod:`~graspsim.data.jobs`: one task per grasp, its seeds, the worker function, the local
  process pool and the Dask executor;
- :mod:`~graspsim.data.record`: the record of a grasp, its columns and units;
- :mod:`~graspsim.data.dataset`: the output directory (manifest, journal, shards), resume;
- :mod:`~graspsim.data.provenance`: the objects, hand and machine a dataset was made from;
- :mod:`~graspsim.data.generate`: the job itself; :mod:`~graspsim.data.export`: flat CSV.

``generate(load_config("experiments/quick.toml"), "runs/quick", workers=2)`` is
``graspsim generate``; ``read_dataset(DIR)`` reads the result back as a pyarrow Table.
"""

from graspsim.data.config import DatasetSettings, GenerateConfig, PlanSettings, load_config
from graspsim.data.dataset import DatasetDirError, read_dataset, read_manifest
from graspsim.data.export import export_csv, flat_table
from graspsim.data.generate import GenerateResult, generate
from graspsim.data.jobs import Task, make_tasks, object_key, run_task
from graspsim.data.record import COLUMNS, TIMING_COLUMNS, UNITS, check_table, schema

__all__ = [
    "COLUMNS",
    "DatasetDirError",
    "DatasetSettings",
    "GenerateConfig",
    "GenerateResult",
    "PlanSettings",
    "TIMING_COLUMNS",
    "Task",
    "UNITS",
    "check_table",
    "export_csv",
    "flat_table",
    "generate",
    "load_config",
    "make_tasks",
    "object_key",
    "read_dataset",
    "read_manifest",
    "run_task",
    "schema",
]
