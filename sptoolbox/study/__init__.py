"""Studies of the reduced design: O(eps) gap sweeps (Theorem 2), Q scale (Theorem 3), exploration length, and
the failure-mode atlas of the slow-state learner (band against record length, :func:`atlas`).

Every sweep runs its learning tasks on any :class:`concurrent.futures.Executor`: serially by default, on local
processes (``open_executor(workers=N)``) or on a Dask cluster (``open_executor(scheduler=ADDRESS)``, i.e.
``dask.distributed.Client(ADDRESS).get_executor()``). Tasks are seeded one by one, so the rows are the same on
every executor. Results are tidy rows (CSV always, a pandas DataFrame when pandas is installed) with log-log slopes
and their confidence intervals. Nothing heavy is imported until a sweep runs. See docs/gap.md.
"""

from ._atlas import ATLAS_CLASSES as ATLAS_CLASSES
from ._atlas import DEFAULT_BAND_RATIOS as DEFAULT_BAND_RATIOS
from ._atlas import DEFAULT_RECORD_FRACTIONS as DEFAULT_RECORD_FRACTIONS
from ._atlas import AtlasFloor as AtlasFloor
from ._atlas import AtlasResult as AtlasResult
from ._atlas import atlas as atlas
from ._atlas import atlas_floor as atlas_floor
from ._atlas import classify_run as classify_run
from ._executors import SerialExecutor as SerialExecutor
from ._executors import StudyError as StudyError
from ._executors import describe_executor as describe_executor
from ._executors import open_executor as open_executor
from ._executors import run_tasks as run_tasks
from ._slopes import Slope as Slope
from ._slopes import loglog_slope as loglog_slope
from ._sweep import EPS_COLUMNS as EPS_COLUMNS
from ._sweep import SLOPE_COLUMNS as SLOPE_COLUMNS
from ._sweep import SweepResult as SweepResult
from ._sweep import eps_sweep as eps_sweep
from ._sweep import exploration_length_sweep as exploration_length_sweep
from ._sweep import q_scale_sweep as q_scale_sweep
from ._sweep import with_z_weight as with_z_weight
from ._table import json_ready as json_ready
from ._table import rows_to_csv as rows_to_csv
from ._table import rows_to_frame as rows_to_frame
from ._table import write_csv as write_csv

__all__ = [
    "ATLAS_CLASSES",
    "AtlasFloor",
    "AtlasResult",
    "DEFAULT_BAND_RATIOS",
    "DEFAULT_RECORD_FRACTIONS",
    "EPS_COLUMNS",
    "SLOPE_COLUMNS",
    "SerialExecutor",
    "Slope",
    "StudyError",
    "SweepResult",
    "atlas",
    "atlas_floor",
    "classify_run",
    "describe_executor",
    "eps_sweep",
    "exploration_length_sweep",
    "json_ready",
    "loglog_slope",
    "open_executor",
    "q_scale_sweep",
    "rows_to_csv",
    "rows_to_frame",
    "run_tasks",
    "with_z_weight",
    "write_csv",
]
