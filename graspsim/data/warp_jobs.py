"""The generation job on MuJoCo Warp: CPU workers sample and score, the GPU shakes in batches.

:class:`WarpExecutor` stands where :class:`graspsim.data.jobs.LocalExecutor` (or the Dask
executor) stands in :func:`graspsim.data.generate.generate` when ``[shake] backend = "warp"``.
It runs each grasp's "score" stage (sampling, with its C-path closing, and scoring) on the CPU
executor it wraps, in a thread of its own so the CPU keeps scoring while the device shakes; it
gathers the scored grasps of one object and settings into chunks and runs the trials of a chunk
as one Warp batch (:meth:`graspsim.sim.warp_runner.WarpTrialRunner.shake_many`). Each record is
then what :func:`graspsim.data.record.grasp_record` gives on the C path (same seeds: the grasp
is sampled by the same generator, trial i perturbed by ``default_rng([trial_seed, i])``), with
``shake_backend`` "warp" and ``shake_seconds`` the batch's wall time shared by its grasps.

A planned dataset's "shake" tasks (:mod:`graspsim.data.planned`) are batched the same way.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Iterable, Iterator

from graspsim.data.jobs import Task
from graspsim.data.provenance import check_task
from graspsim.errors import GraspsimError

_DONE = object()


def _shakeable(record: dict) -> bool:
    """A scored record whose grasp the C path would shake: untested, or with a non-finite score
    (grasp_record still shakes those and keeps their error)."""
    return record.get("status") == "untested" or (
        record.get("status") == "error"
        and str(record.get("reason", "")).startswith("scoring: non-finite"))


class WarpExecutor:
    """Scores on ``inner`` (a Local or Dask executor), shakes on Warp's ``device`` in chunks of
    ``chunk`` grasps (default: as many as the device's batch holds, from
    :func:`graspsim.sim.warp_batch.sizing`)."""

    def __init__(self, inner, device: str, chunk: int | None = None):
        self.inner = inner
        self.device = device
        self.chunk = chunk
        self.description = f"Warp on {device}, scoring on a {inner.description}"
        self._runners: dict = {}
        self._batch = None
        self.compile_seconds = 0.0

    def __enter__(self) -> WarpExecutor:
        from graspsim.sim.warp_batch import WarpBatch

        self._batch = WarpBatch(self.device)  # WarpUnavailable here, before any grasp runs
        self.inner.__enter__()
        self.description = f"Warp on {self.device}, scoring on a {self.inner.description}"
        return self

    def __exit__(self, *exc) -> None:
        self.inner.__exit__(*exc)

    def provenance(self) -> dict:
        """The backend's versions, device and batch sizing (the manifest's provenance)."""
        from graspsim.sim.warp_batch import versions

        out = versions(self.device)
        if self._batch is not None and self._batch.sizing is not None:
            out["sizing"] = [s.to_dict() for s in self._batch.sizings]  # one per scene
            out["reruns"] = self._batch.reruns
            out["graph_captured"] = self._batch.captured
        out["compile_seconds"] = round(self._batch.compile_seconds, 3) if self._batch else None
        return out

    def _runner(self, task: Task):
        key = (task.object, task.shake, task.hand)
        if key not in self._runners:
            from graspsim.sim import shake_scene
            from graspsim.sim.warp_runner import WarpTrialRunner

            scene = shake_scene(task.object, task.shake.scene, task.hand)
            self._runners[key] = WarpTrialRunner(scene, task.shake, batch=self._batch)
        return self._runners[key]

    def _chunk(self, task: Task) -> int:
        if self.chunk:
            return self.chunk
        worlds = self._batch.scene_sizing(self._runner(task).scene.model).worlds
        return max(1, worlds // max(1, task.trials))

    def run(self, tasks: Iterable[Task]) -> Iterator[dict]:
        """Records of ``tasks`` as they are done: "score" tasks as the CPU executor gives them,
        "full" and "shake" tasks once their chunk has been shaken. A chunk is shaken when it is
        full or when the last of its object's grasps has been scored, so the device shakes one
        object while the pool scores the next (the job's tasks come object by object)."""
        tasks = list(tasks)
        direct = [t for t in tasks if t.stage == "shake"]
        scored = [t.scoring() if t.stage == "full" else t for t in tasks if t.stage != "shake"]
        full = {t.grasp_id: t for t in tasks if t.stage == "full"}
        left: dict[tuple, int] = {}  # full tasks of each chunk key whose scores are to come
        for task in full.values():
            left[self._key(task)] = left.get(self._key(task), 0) + 1
        waiting: dict[tuple, list] = {}
        for task in direct:
            check_task(task.object, task.hand, task.expected)
            yield from self._add(waiting, task, task.untested)
        records: queue.Queue = queue.Queue(maxsize=4096)

        def produce():
            try:
                for record in self.inner.run(scored):
                    records.put(record)
            except BaseException as exc:  # noqa: BLE001 - raised again in the job's thread
                records.put(exc)
            records.put(_DONE)

        producer = threading.Thread(target=produce, daemon=True)
        producer.start()
        while True:
            item = records.get()
            if item is _DONE:
                break
            if isinstance(item, BaseException):
                raise item
            task = full.get(item.get("grasp_id"))
            if task is None:
                yield item  # a "score" task's record
                continue
            key = self._key(task)
            left[key] -= 1
            if _shakeable(item):
                yield from self._add(waiting, task, item)
            else:
                yield item  # a grasp that was not sampled, or whose scoring raised
            if not left[key] and key in waiting:  # the object's last grasp: shake it now
                yield from self._shake(waiting.pop(key))
        for key in list(waiting):
            yield from self._shake(waiting.pop(key))

    @staticmethod
    def _key(task: Task) -> tuple:
        """What the grasps of one batch share: object, shake settings, hand, trials."""
        return (task.object, task.shake, task.hand, task.trials)

    def _add(self, waiting: dict, task: Task, record: dict) -> Iterator[dict]:
        key = self._key(task)
        waiting.setdefault(key, []).append((task, record))
        if len(waiting[key]) >= self._chunk(task):
            yield from self._shake(waiting.pop(key))

    def _shake(self, pending: list) -> Iterator[dict]:
        from graspsim.data.record import record_grasp, shaken_record, tested_record

        task = pending[0][0]
        runner = self._runner(task)
        start = time.perf_counter()
        grasps, seeds, ready = [], [], []
        for t, record in pending:
            try:
                grasps.append(record_grasp(record, t.hand))
            except Exception as exc:  # noqa: BLE001 - one bad record must not end the job
                yield self._error(t, record, exc, 0.0)
                continue
            seeds.append(t.trial_seed)
            ready.append((t, record))
        # the trials are prepared in the CPU pool's processes when it is a local one
        pool = getattr(self.inner, "_pool", None)
        try:
            results = runner.shake_many(grasps, task.trials, seeds, pool=pool) if grasps else []
        except GraspsimError as exc:  # a batch that overflowed past its growth: its grasps fail
            results = [exc] * len(grasps)
        seconds = (time.perf_counter() - start) / max(1, len(ready))
        for (t, record), result in zip(ready, results, strict=True):
            if isinstance(result, BaseException):
                yield self._error(t, record, result, seconds)
            elif t.stage == "shake":
                yield tested_record(record, result, seconds, t.role, t.batch)
            else:
                yield shaken_record(record, result, seconds)

    @staticmethod
    def _error(task: Task, record: dict, exc: BaseException, seconds: float) -> dict:
        if task.stage == "shake":
            from graspsim.data.record import untested_error

            return untested_error(record, exc, seconds, task.role, task.batch)
        return {**record, "status": "error", "reason": f"shaking: {type(exc).__name__}: {exc}",
                "shake_seconds": seconds}
