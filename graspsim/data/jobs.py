"""Tasks, their seeds, the worker function, and the executors that run them.

A task is one grasp: (object, index). Its randomness depends only on the dataset seed, the
object's *name* and the index, never on the executor, the order, the worker or an earlier run:

- ``object_key = int.from_bytes(sha256(name.encode("utf-8")).digest()[:4], "big")``, a stable
  32-bit key of the object's name (so an object's grasps do not change when objects are added to,
  removed from or reordered in the config's list);
- the grasp is sampled with ``numpy.random.default_rng([seed, object_key, index, 0])``;
- its trials use ``trial_seed = SeedSequence([seed, object_key, index, 1]).generate_state(1)[0]``
  (a uint32), and trial ``i`` of the grasp ``numpy.random.default_rng([trial_seed, i])``
  (:meth:`graspsim.sim.TrialRunner.shake`).

Every worker process keeps, per thread, one (runner, sampler) per object and settings, so a
scene compiles once per process (``shake_scene`` is cached) and the sampler's scratch MjData is
never shared between threads. Trials run with ``nthread=1``: the parallelism is one task per
process, not C threads inside a task.

Executors: :class:`LocalExecutor` (a ``concurrent.futures.ProcessPoolExecutor`` with the
"spawn" start method: MuJoCo's renderers and fork do not mix) and :class:`DaskExecutor` (an
existing ``distributed`` cluster). Both run :func:`run_task` and yield records as they finish,
with a bounded number of tasks in flight.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Iterable, Iterator

import numpy as np

from graspsim.assets.hand_names import DEFAULT_HAND
from graspsim.data.config import GenerateConfig
from graspsim.data.provenance import ProvenanceError, check_task
from graspsim.errors import GraspsimError
from graspsim.sim.config import SamplerConfig, ShakeConfig

#: Environment for worker processes: one BLAS/OpenMP thread each (the parallelism is processes).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def object_key(name: str) -> int:
    """Stable 32-bit key of an object's name (the first 4 bytes of its SHA-256, big-endian)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:4], "big")


def grasp_id(name: str, index: int, width: int = 4) -> str:
    """``"soda_can-0007"``: the object name and the zero-padded index."""
    return f"{name}-{index:0{width}d}"


#: What a task does: "full" (sample, score, shake), "score" (sample and score: an untested
#: record) or "shake" (the trials of an untested record's grasp).
STAGES = ("full", "score", "shake")


@dataclasses.dataclass(frozen=True)
class Task:
    """One grasp to generate (picklable: sent to worker processes and Dask workers).

    ``stage`` is one of :data:`STAGES`; a "shake" task carries the ``untested`` record whose
    grasp it shakes and the planner's ``role`` and ``batch`` for it.
    """

    object: str
    index: int
    grasp_id: str
    seed: int
    trials: int
    sampler: SamplerConfig
    shake: ShakeConfig
    stage: str = "full"
    untested: dict | None = dataclasses.field(default=None, compare=False)
    role: str = ""
    batch: int = -1
    hand: str = DEFAULT_HAND
    #: (object digest, hand digest) of the job's files; the worker refuses the task when its
    #: own differ (:func:`graspsim.data.provenance.check_task`); None: not checked.
    expected: tuple[str, str] | None = dataclasses.field(default=None, compare=False)

    def scoring(self) -> Task:
        """This grasp's "score" task."""
        return dataclasses.replace(self, stage="score")

    def shaking(self, untested: dict, role: str, batch: int) -> Task:
        """The "shake" task of this grasp's untested record."""
        return dataclasses.replace(self, stage="shake", untested=untested, role=role,
                                   batch=batch)

    @property
    def object_key(self) -> int:
        """The seed key of this task's object (:func:`object_key`)."""
        return object_key(self.object)

    @property
    def sample_entropy(self) -> list[int]:
        """Entropy of the sampling generator: [seed, object_key, index, 0]."""
        return [self.seed, self.object_key, self.index, 0]

    @property
    def trial_seed(self) -> int:
        """The grasp's shake seed, a uint32 (see the module docstring)."""
        seq = np.random.SeedSequence([self.seed, self.object_key, self.index, 1])
        return int(seq.generate_state(1, dtype=np.uint32)[0])


def make_tasks(config: GenerateConfig) -> list[Task]:
    """Every task of the job, object by object (config order), index 0, 1, ..."""
    ds = config.dataset
    width = max(4, len(str(ds.grasps_per_object - 1)))
    return [Task(name, i, grasp_id(name, i, width), ds.seed, ds.trials, config.sampler,
                 config.shake, hand=ds.hand)
            for name in ds.objects for i in range(ds.grasps_per_object)]


# -- the worker side -----------------------------------------------------------------------------

_local = threading.local()


def _worker_state(task: Task):
    """(runner, sampler) for the task's object and settings, built once per process thread."""
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    key = (task.object, task.shake, task.sampler, task.hand)
    if key not in cache:
        from graspsim.sim import shake_scene, trial_runner
        from graspsim.sim.sampling import grasp_sampler

        # the config's backend: a Warp runner samples on the C path like the other, and shakes
        # a "full" task's trials as one batch (the Warp executor batches many grasps instead)
        runner = trial_runner(shake_scene(task.object, task.shake.scene, task.hand), task.shake)
        cache[key] = (runner, grasp_sampler(runner, task.sampler))
    return cache[key]


def run_task(task: Task) -> dict:
    """Sample, score and shake one grasp (or only its ``task.stage``); return its record
    (JSON-ready dict, see :mod:`graspsim.data.record`). Never raises for a grasp: a grasp that
    cannot be sampled gives status "unsampled", any other failure status "error" with the
    reason; a "score" task gives status "untested". Raises ProvenanceError, before any grasp
    is run, when this machine's object or hand files differ from the job's."""
    from graspsim.data.record import (
        error_record,
        grasp_record,
        unsampled_record,
        untested_record,
    )
    from graspsim.scoring import score
    from graspsim.sim.sampling import SamplingError

    check_task(task.object, task.hand, task.expected)
    if task.stage == "shake":
        return _shake_untested(task)

    timings = {"sample_seconds": None, "score_seconds": None, "shake_seconds": None}
    start = time.perf_counter()
    try:
        runner, sampler = _worker_state(task)
        sampled = sampler.sample(np.random.default_rng(task.sample_entropy), name=task.grasp_id)
    except SamplingError as exc:
        timings["sample_seconds"] = time.perf_counter() - start
        return unsampled_record(task, str(exc), timings)
    except Exception as exc:  # noqa: BLE001 - one bad grasp must not end the job
        timings["sample_seconds"] = time.perf_counter() - start
        return error_record(task, "sampling", exc, timings)
    t1 = time.perf_counter()
    timings["sample_seconds"] = t1 - start
    try:
        scored = score(sampled.closed)
    except Exception as exc:  # noqa: BLE001
        timings["score_seconds"] = time.perf_counter() - t1
        return error_record(task, "scoring", exc, timings, sampled=sampled, runner=runner)
    t2 = time.perf_counter()
    timings["score_seconds"] = t2 - t1
    if task.stage == "score":
        return untested_record(task, sampled, scored, runner, timings)
    try:
        result = runner.shake(sampled.grasp, task.trials, task.trial_seed, nthread=1,
                              with_closed=False, closing=sampled.closing)
    except Exception as exc:  # noqa: BLE001
        timings["shake_seconds"] = time.perf_counter() - t2
        return error_record(task, "shaking", exc, timings, sampled=sampled, runner=runner,
                            scored=scored)
    timings["shake_seconds"] = time.perf_counter() - t2
    return grasp_record(task, sampled, scored, result, runner, timings)


def _shake_untested(task: Task) -> dict:
    """The trials of an untested record's grasp, exactly as a "full" task would run them (the
    grasp is restored bit for bit, :meth:`graspsim.sim.Grasp.restored`)."""
    from graspsim.data.record import record_grasp, tested_record, untested_error

    record = task.untested
    start = time.perf_counter()
    try:
        runner, _ = _worker_state(task)
        grasp = record_grasp(record, task.hand)
        result = runner.shake(grasp, task.trials, task.trial_seed, nthread=1,
                              with_closed=False)
    except Exception as exc:  # noqa: BLE001 - one bad grasp must not end the job
        return untested_error(record, exc, time.perf_counter() - start, task.role, task.batch)
    return tested_record(record, result, time.perf_counter() - start, task.role, task.batch)


def _watch_parent(parent: int) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)  # the job was killed (even kill -9): do not run on as an orphan
        time.sleep(1.0)


def init_worker(parent: int) -> None:
    """Pool worker start: leave Ctrl-C to the job, exit when the job (process ``parent``) dies
    (also for :mod:`graspsim.physical.job`'s pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


# -- executors -----------------------------------------------------------------------------------


class WorkerDied(GraspsimError, RuntimeError):
    """A worker process or Dask worker died while running grasps (the job stops; resume it)."""


class LocalExecutor:
    """A pool of ``workers`` spawned processes on this machine (default: one per core)."""

    def __init__(self, workers: int | None = None):
        workers = workers or os.cpu_count() or 1
        if workers < 1:
            raise GraspsimError(f"--workers must be at least 1, got {workers}")
        self.workers = workers
        self.description = f"local pool of {workers} process{'es' if workers > 1 else ''}"
        self._pool = None

    def __enter__(self) -> LocalExecutor:
        for key, value in WORKER_ENV.items():
            os.environ.setdefault(key, value)  # inherited by the spawned workers
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
            initializer=init_worker, initargs=(os.getpid(),))
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is not None:  # interrupted: do not wait for the grasps in flight
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=exc[0] is None, cancel_futures=True)

    def run(self, tasks: Iterable[Task]) -> Iterator[dict]:
        """Records of ``tasks`` in the order they finish."""
        pending = iter(tasks)
        window = 2 * self.workers
        running = set()
        for task in pending:
            running.add(self._pool.submit(run_task, task))
            if len(running) >= window:
                break
        while running:
            done, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for future in done:
                for task in pending:
                    running.add(self._pool.submit(run_task, task))
                    break
                try:
                    record = future.result()
                except cf.process.BrokenProcessPool as exc:
                    raise WorkerDied(
                        f"a worker process died ({exc}): out of memory, or a crash in native "
                        "code; the grasps done are saved, run the same command again to resume "
                        "(with fewer --workers if memory ran out)") from None
                yield record


class DaskExecutor:
    """An existing Dask ``distributed`` cluster, by its scheduler's address.

    Start one with ``dask scheduler`` and, on each machine, ``dask worker tcp://HOST:8786
    --nworkers N --nthreads 1`` (one single-threaded process per core; the workers need this
    graspsim, its objects and the same package versions).
    """

    def __init__(self, scheduler: str, connect_timeout: float = 30.0):
        self.scheduler = scheduler
        self.connect_timeout = connect_timeout
        self.description = f"Dask cluster at {scheduler}"
        self._client = None

    def __enter__(self) -> DaskExecutor:
        try:
            from distributed import Client
        except ImportError as exc:
            raise GraspsimError("--scheduler needs Dask's distributed scheduler, graspsim's "
                                "'cluster' extra: pip install 'graspsim[cluster]'") from exc
        try:
            self._client = Client(self.scheduler, timeout=self.connect_timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise GraspsimError(
                f"cannot reach the Dask scheduler at {self.scheduler!r} ({exc}); start one with "
                "'dask scheduler' and workers with 'dask worker tcp://HOST:8786 --nthreads 1'"
            ) from None
        threads = sum(self._client.nthreads().values())
        self.workers = threads
        self.description = f"Dask cluster at {self.scheduler} ({threads} worker threads)"
        return self

    def __exit__(self, *exc) -> None:
        if self._client is not None:
            self._client.close()

    def run(self, tasks: Iterable[Task]) -> Iterator[dict]:
        """The records of ``tasks`` as the cluster finishes them (a bounded window in flight);
        WorkerDied when a task's future fails."""
        from distributed import as_completed

        pending = iter(tasks)
        window = max(16, 2 * sum(self._client.nthreads().values()))
        futures = as_completed()
        for task in pending:
            futures.add(self._client.submit(run_task, task, pure=False))
            if futures.count() >= window:
                break
        for future in futures:
            for task in pending:
                futures.add(self._client.submit(run_task, task, pure=False))
                break
            try:
                record = future.result()
            except ProvenanceError:
                raise  # the worker's files differ from the job's: its message says the fix
            except Exception as exc:  # noqa: BLE001 - run_task raises only ProvenanceError
                raise WorkerDied(
                    f"a Dask worker failed ({type(exc).__name__}: {exc}); the grasps done are "
                    "saved, run the same command again to resume") from None
            future.release()
            yield record
