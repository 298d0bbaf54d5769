"""The generation job: every pending grasp of a config, on a local pool or a Dask cluster, into a
resumable dataset directory (:mod:`graspsim.data.dataset`)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from graspsim.data.config import GenerateConfig
from graspsim.data.dataset import DatasetStore
from graspsim.data.jobs import DaskExecutor, LocalExecutor
from graspsim.data.planned import run_plan
from graspsim.data.progress import Progress
from graspsim.data.summary import summarize

#: Seconds between rebuilds of the Parquet shards while the job runs.
CHECKPOINT_SECONDS = 60.0


@dataclasses.dataclass
class GenerateResult:
    """What a run did: ``summary`` (see :func:`graspsim.data.summary.summarize`) plus this run's
    counts and wall time."""

    out: Path
    summary: dict
    total: int
    resumed: int
    new: int
    seconds: float
    executor: str
    complete: bool
    warnings: list[str]
    plan: dict | None = None

    def to_dict(self) -> dict:
        """The result as JSON-ready data (what ``graspsim generate --json`` prints)."""
        return {"out": str(self.out), "total": self.total, "resumed": self.resumed,
                "new": self.new, "seconds": round(self.seconds, 3),
                "grasps_per_s": round(self.new / self.seconds, 4) if self.seconds > 0 else None,
                "executor": self.executor, "complete": self.complete,
                "warnings": self.warnings, **self.summary,
                **({"plan": self.plan} if self.plan is not None else {})}


def generate(config: GenerateConfig, out: str | Path, *, workers: int | None = None,
             scheduler: str | None = None, overwrite: bool = False,
             config_source: str | None = None, progress: bool = True,
             stream=None, checkpoint_seconds: float = CHECKPOINT_SECONDS) -> GenerateResult:
    """Generate (or resume) the dataset of ``config`` in ``out``.

    workers : local worker processes (default: one per core); ignored with ``scheduler``.
    scheduler : address of a Dask scheduler (``tcp://HOST:8786``) to run the grasps instead.
    overwrite : delete a dataset of another config in ``out`` instead of refusing.
    progress : draw the progress line on ``stream`` (default stderr).

    Raises DatasetDirError (a GraspsimError) for an output directory it may not write.
    KeyboardInterrupt stops the job after saving what is done (rerun to resume).

    With ``[shake] backend = "warp"`` the pool (or cluster) samples and scores and MuJoCo Warp
    shakes in batches (:class:`graspsim.data.warp_jobs.WarpExecutor`); the manifest's
    provenance then records mujoco-warp's and warp's versions, the device and the batch sizing
    (``provenance.shake_backend``).

    With ``[plan] tests`` every grasp is scored and only the grasps the test planner picks are
    shaken (:mod:`graspsim.data.planned`); ``new`` then counts the grasps scored by this run.
    """
    start = time.perf_counter()
    config.check_known()  # a config built in code: its names against the registries first
    if config.shake.backend == "warp":  # no extra or no GPU: say so before writing anything
        from graspsim.sim.warp_batch import load

        load(config.shake.warp_device)
    planned = config.plan.enabled
    with DatasetStore.open(out, config, overwrite=overwrite,
                           config_source=config_source) as store:
        pending = store.pending()
        if planned:
            pending = [task.scoring() for task in pending]
        resumed = len(store.records)
        bar = Progress(len(store.tasks), resumed, stream=stream, enabled=progress,
                       label="score" if planned else "generate")
        for warning in store.warnings:
            bar.note(f"graspsim: warning: {warning}")
        executor = DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)
        if config.shake.backend == "warp":  # the CPU pool scores, Warp shakes in batches
            from graspsim.data.warp_jobs import WarpExecutor

            executor = WarpExecutor(executor, config.shake.warp_device)
        description = executor.description
        plan = None
        try:
            if pending or (planned and not store.complete):
                with executor:
                    description = executor.description
                    bar.note(f"generate: {len(pending)} grasps to "
                             + ("score" if planned else "do")
                             + (f", {resumed} done before" if resumed else "")
                             + f", on a {description}")
                    bar.start()
                    for record in executor.run(pending):
                        store.add(record)
                        bar.update(record)
                        store.maybe_compact(checkpoint_seconds)
                    bar.close()
                    if planned:
                        plan = run_plan(
                            store, executor,
                            lambda total, done: Progress(total, done, stream=stream,
                                                         enabled=progress, label="shake"),
                            config.plan, config.dataset.seed, checkpoint_seconds)
                    if hasattr(executor, "provenance"):  # the Warp executor's versions, device
                        store.manifest.setdefault("provenance", {})["shake_backend"] = \
                            executor.provenance()
        finally:
            bar.close()
            summary = summarize(store.records.values(), config.dataset.objects)
            store.finish(summary, plan)
        seconds = time.perf_counter() - start
        return GenerateResult(Path(out), summary, len(store.tasks), resumed,
                              len(store.records) - resumed, seconds, description,
                              store.complete, list(store.warnings), store.manifest.get("plan"))
