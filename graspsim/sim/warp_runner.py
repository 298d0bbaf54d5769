"""The labelled trials on MuJoCo Warp: :class:`WarpTrialRunner` (``[shake] backend = "warp"``).

It is a :class:`graspsim.sim.rollout.TrialRunner` in everything but who steps the labelled
trials: each trial is prepared exactly as on the C path (the same perturbation, model copy,
start state and open-loop controls, ``TrialRunner.prepare``), run as one world of a Warp batch
(:class:`graspsim.sim.warp_batch.WarpBatch`), and judged by the same outcome rule
(:func:`graspsim.sim.outcome.judge_trial`) with the same phase reasons and the same
unstable-physics checks. A trial that failed at the lift is judged on its record up to the end of
the lift, as the C path (which stops it there) judges it. The batch runs every step of every
world; only the judging is cut.

:meth:`WarpTrialRunner.shake_many` runs the trials of many grasps of one object as one batch:
the generation job's Warp executor (:mod:`graspsim.data.warp_jobs`) calls it per chunk.
Sampling, the nominal closing that the scores read, ``nominal_trial`` and the closed state stay on
MuJoCo's C library (inherited methods): they are one trial's work per grasp, not ten.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from graspsim.errors import GraspsimError
from graspsim.sim.config import ShakeConfig
from graspsim.sim.grasp import Grasp
from graspsim.sim.outcome import TrialOutcome, judge_trial
from graspsim.sim.rollout import PreparedTrial, ShakeResult, TrialRunner, rate_and_label
from graspsim.sim.scene import ShakeScene
from graspsim.sim.trajectory import perturbation


class WarpTrialRunner(TrialRunner):
    """A TrialRunner whose labelled trials run as the worlds of Warp batches.

    ``batch``: the :class:`graspsim.sim.warp_batch.WarpBatch` to run on (default: one on
    ``config.warp_device``, made at the first run, so building a runner never imports warp)."""

    backend = "warp"

    def __init__(self, scene: ShakeScene, config: ShakeConfig, batch=None):
        super().__init__(scene, config)
        self._batch = batch

    @property
    def batch(self):
        """The Warp batch the trials run on (WarpUnavailable, with the fix, when it cannot)."""
        if self._batch is None:
            from graspsim.sim.warp_batch import WarpBatch

            self._batch = WarpBatch(self.config.warp_device)
        return self._batch

    def run(self, prepared: list[PreparedTrial], nthread: int = 1) -> list[TrialOutcome]:
        """Run the valid trials as worlds of Warp batches; judge every trial as
        :meth:`TrialRunner.run` does (``nthread`` is not used)."""
        outcomes: list[TrialOutcome | None] = [None] * len(prepared)
        runnable = []
        for i, p in enumerate(prepared):
            if p.invalid:
                outcomes[i] = TrialOutcome("invalid", p.invalid, perturbation=p.perturbation)
            else:
                runnable.append(i)
        records = self.batch.run([prepared[i] for i in runnable], self.line.steps,
                                 cut=self.line.stop("lift"))
        for i, out in zip(runnable, self.judge([prepared[i] for i in runnable], records),
                          strict=True):
            outcomes[i] = out
        return outcomes

    def judge(self, trials: list, records: list) -> list[TrialOutcome]:
        """The outcomes of valid ``trials`` (PreparedTrial or PreparedWorld) from their batch
        records (BatchRecord), by the C path's rule: a trial that failed at the lift is judged
        on its record up to there, and on what MuJoCo Warp flagged up to there
        (``warnings_at_cut``), as the C path never steps it further."""
        split = self.line.stop("lift")
        outcomes = []
        for trial, rec in zip(trials, records, strict=True):
            stamps, sensors, warnings = rec.time, rec.sensordata, rec.warnings
            if self._failed_at_lift(sensors[split - 1]):  # the C path stops such a trial here
                stamps, sensors = stamps[:split], sensors[:split]
                warnings = rec.warnings_at_cut
            out = judge_trial(self.scene.sensor, stamps, sensors, trial.palm_positions,
                              self.rest_height, self.line, self.config, warnings,
                              self.scene.link_bodies)
            out.perturbation = trial.perturbation
            outcomes.append(out)
        return outcomes

    def shake_many(self, grasps: list[Grasp], trials: int, seeds: list[int],
                   pool=None) -> list:
        """The trials of every grasp (trial i of grasp g perturbed by ``default_rng([seeds[g],
        i])``, as :meth:`TrialRunner.shake`) run together; per grasp its ShakeResult (no closed
        state; the nominal trial, on the C path, where ``[shake] nominal_trial`` asks for it)
        or the PreparationError that preparing it raised. ``seconds`` is the
        batch's wall time shared equally by its grasps.

        ``pool``: a ``concurrent.futures`` executor of processes to prepare the grasps' trials
        in (:func:`prepare_worlds`; about 8 ms of the host's time per trial, the batch's
        largest host cost), else they are prepared here."""
        start = time.perf_counter()
        jobs = [(grasp.object, self.config, grasp.hand, grasp, trials, seed)  # pickled as is
                for grasp, seed in zip(grasps, seeds, strict=True)]
        prepared = list(pool.map(prepare_task, jobs, chunksize=max(1, len(jobs) // 64))) \
            if pool is not None else [_prepared_or_error(self, g, trials, seed)
                                      for g, seed in zip(grasps, seeds, strict=True)]
        worlds, spans, nominals = [], [], []
        for item in prepared:
            if isinstance(item, BaseException):
                spans.append(item)
                nominals.append(None)
                continue
            spans.append((len(worlds), len(worlds) + len(item.worlds)))
            worlds += item.worlds
            nominals.append(item.nominal)
        runnable = [w for w in worlds if not w.invalid]
        records = iter(self.batch.run([w.world for w in runnable], self.line.steps,
                                      base=self.scene.model, cut=self.line.stop("lift")))
        judged = iter(self.judge(runnable, [next(records) for _ in runnable]))
        outcomes = [TrialOutcome("invalid", w.invalid, perturbation=w.perturbation)
                    if w.invalid else next(judged) for w in worlds]
        seconds = (time.perf_counter() - start) / max(1, len(grasps))
        results = []
        for grasp, seed, span, nominal in zip(grasps, seeds, spans, nominals, strict=True):
            if isinstance(span, BaseException):
                results.append(span)
                continue
            mine = outcomes[span[0]:span[1]]
            rate, label = rate_and_label(mine, self.config.success_threshold)
            results.append(ShakeResult(grasp, mine, rate, label, None, seed, self.config,
                                       seconds, nominal, self.backend))
        return results


@dataclasses.dataclass
class PreparedGrasp:
    """A grasp's trials prepared for a batch (:func:`prepare_worlds`), and its nominal trial's
    outcome where ``[shake] nominal_trial`` asks for one (run on MuJoCo's C library, as
    :meth:`TrialRunner.shake` runs it)."""

    worlds: list
    nominal: TrialOutcome | None = None


class PreparationError(GraspsimError):
    """What preparing a grasp's trials raised, as a message that any process can unpickle."""


@dataclasses.dataclass
class PreparedWorld:
    """A trial prepared for a batch (:func:`prepare_worlds`): its :class:`World` (None when
    invalid), and what judging it needs: the commanded palm positions, the perturbation record,
    the reason it cannot run (``invalid``)."""

    world: object
    palm_positions: np.ndarray | None
    perturbation: dict
    invalid: str = ""


def prepare_worlds(runner: TrialRunner, grasp: Grasp, trials: int, seed: int
                   ) -> PreparedGrasp:
    """The ``trials`` of ``grasp`` as :meth:`TrialRunner.prepare` prepares them (trial i
    perturbed by ``default_rng([seed, i])``), each as a World of ``runner.scene.model``:
    float32 controls (what MuJoCo Warp steps with) and the model fields its copy changed; with
    ``[shake] nominal_trial``, the nominal trial run on the C path."""
    from graspsim.sim.warp_batch import World, model_changes

    model, hand, palm = runner.grasp_model(grasp)
    out = []
    for i in range(trials):
        p = runner.prepare(grasp, model, hand, palm,
                           perturbation(np.random.default_rng([seed, i]), runner.config))
        world = None if p.invalid else World(
            p.state, p.ctrl.astype(np.float32),
            model_changes(runner.scene.model, p.model))
        out.append(PreparedWorld(world, p.palm_positions, p.perturbation, p.invalid))
    nominal = runner.run_nominal(runner.prepare(grasp, model, hand, palm, None)) \
        if runner.config.nominal_trial else None
    return PreparedGrasp(out, nominal)


def _prepared_or_error(runner: TrialRunner, grasp: Grasp, trials: int, seed: int):
    """:func:`prepare_worlds`, or the PreparationError that says what it raised (one bad grasp
    must not end the batch)."""
    try:
        return prepare_worlds(runner, grasp, trials, seed)
    except Exception as exc:  # noqa: BLE001 - reported per grasp
        return PreparationError(f"{type(exc).__name__}: {exc}")


_PREPARERS: dict = {}


def prepare_task(job: tuple):
    """A worker process's :func:`prepare_worlds` of one grasp (object, config, hand, Grasp,
    trials, seed), on a scene compiled once per process; the exception instead of
    raising it (one bad grasp must not end the batch)."""
    from graspsim.sim.scene import shake_scene

    name, config, hand, grasp, trials, seed = job
    try:
        key = (name, config, hand)
        if key not in _PREPARERS:
            _PREPARERS[key] = TrialRunner(shake_scene(name, config.scene, hand), config)
    except Exception as exc:  # noqa: BLE001 - returned to the batch, reported per grasp
        return PreparationError(f"{type(exc).__name__}: {exc}")
    return _prepared_or_error(_PREPARERS[key], grasp, trials, seed)
