"""Benchmark: what a label costs under a shake protocol, and whether it is the same label.

On a fixed, seeded set of sampled grasps over all nine objects (``--per-object`` each, sampled
once with the reference protocol's scene, as ``graspsim generate`` samples them), it shakes
every grasp under:

- the reference protocol ``--reference-seeds`` times (3), with other trial seeds each: the
  mean agreement of its pairs of runs is the noise floor, the share of grasps whose label
  survives a rerun with other perturbations; no protocol can be expected to agree with the
  reference better than the reference agrees with itself;
- the fast protocol ``--fast-seeds`` times (2), with seeds of its own: ``label_agreement`` is
  the mean agreement over every (fast run, reference run) pair (a grasp without a valid trial
  in either run of a pair is left out of that pair and counted in ``n_unlabelled``).

One pair of runs agrees on a share that varies by about 0.02 from seed to seed on 150-200
grasps (the binomial error of a 0.95 share), as much as the target's tolerance; the means over
pairs are what the target compares.

``speedup`` is the reference's CPU seconds of shake trials per labelled grasp (the mean over its
runs) over the fast one's (the same), each trial loop timed with ``time.process_time`` in the
worker that ran it, the tasks of all runs interleaved (grasp by grasp) so that the shared
machine's load weighs on both protocols alike; sampling and scoring are timed beside it, not in
it. Each lever of the fast protocol is also timed on its own on a subset of the grasps
(``--lever-grasps`` per object): the 3 ms step, the shorter phases, the fewer trials. Runs
use both cores (one worker process each, one MuJoCo thread). Prints one JSON line; the
agreement target is ``label_agreement >= noise_floor_agreement - 0.02`` at ``speedup >= 5``.

    .venv/bin/python experiments/benchmarks/label_cost.py [--per-object 24] [--workers 2]
        [--reference reference] [--fast fast[,short,...]] [--reference-seeds 3] [--fast-seeds 2]

``--fast`` may name several presets: the first is the one the top-level figures (and the
levers) are about, each of them is compared with the same reference runs under
``"protocols"`` (speedup, agreement and its pairs, base rates).

``"resampled"`` estimates the same two expectations from all the trials instead of from the
fixed pairs of runs. A grasp's trials are independent draws (trial i of seed s is perturbed by
``default_rng([s, i])``), so the reference runs' valid trials pooled (30) and a protocol's
pooled (10 for two runs of five) are exchangeable: the chance that a run of ``n`` of them is
labelled a success is the hypergeometric chance that ``n`` of the pool, drawn at random without
replacement, hold ``>= 0.8 n`` (unbiased for the binomial chance of a fresh run), and the
chance that two disjoint reference runs agree, or a protocol's run and an independent reference
run, follows (:func:`resampled_agreements`). They average over every way of forming the runs,
so they are less noisy than the pairs; ``gap_se`` is the bootstrap error over grasps of
``noise_floor_agreement - label_agreement``, the number the target compares with 0.02.
``trials_only_agreement`` splits that gap: a run of the protocol's trial count drawn from the
reference's own pool, against a disjoint reference run, is what the fewer trials (and their
0.8 rule) cost with the reference's physics; the rest of the gap is the protocol's physics.
``per_object`` gives the resampled floor and agreement of each object (24 grasps each by
default: a coarse view, about +-0.04).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import multiprocessing
import os
import time

import numpy as np
from scipy.stats import hypergeom

OBJECTS = ("cd_case", "cereal_box", "coil", "pitcher", "remote", "soap_dispenser", "soda_can",
           "water_bottle", "martini_glass")
_RUNNERS: dict = {}


def _runner(name: str, shake: dict):
    from graspsim.sim import ShakeConfig, TrialRunner, shake_scene

    key = (name, json.dumps(shake, sort_keys=True))
    if key not in _RUNNERS:
        config = ShakeConfig.from_dict(shake)
        _RUNNERS[key] = TrialRunner(shake_scene(name, config.scene), config)
    return _RUNNERS[key]


def sample_task(args) -> dict:
    """Sample grasp ``index`` of ``name`` as the generator does, then score it."""
    name, index, seed, shake = args
    from graspsim.data.jobs import object_key
    from graspsim.scoring import score
    from graspsim.sim.sampling import GraspSampler, SamplerConfig

    runner = _runner(name, shake)
    start = time.process_time()
    sampled = GraspSampler(runner, SamplerConfig()).sample(
        np.random.default_rng([seed, object_key(name), index, 0]), name=f"{name}-{index}")
    sampled_s = time.process_time() - start
    start = time.process_time()
    score(sampled.closed)
    return {"grasp": sampled.grasp.to_dict(), "sample_s": sampled_s,
            "score_s": time.process_time() - start}


def shake_task(args) -> tuple:
    """(success rate, label, CPU seconds, successes of the valid trials) of one grasp under a
    protocol."""
    grasp, shake, trials, seed = args
    from graspsim.sim import Grasp

    grasp = Grasp.from_dict(grasp)
    runner = _runner(grasp.object, shake)
    start = time.process_time()
    result = runner.shake(grasp, trials=trials, seed=seed, nthread=1, with_closed=False)
    return (result.success_rate, result.label, time.process_time() - start,
            [t.success for t in result.trials if t.valid])


def _held_chance(pool_size: int, held: int, n: int) -> float:
    """Chance that n trials drawn without replacement from a pool of ``pool_size`` valid trials,
    ``held`` of which held, are labelled a success (at least 0.8 n held)."""
    need = math.ceil(0.8 * n - 1e-9)
    return float(hypergeom.sf(need - 1, pool_size, held, n))


def _disjoint_agreement(pool_size: int, held: int, n: int, m: int | None = None) -> float:
    """Chance that two disjoint runs drawn from the pool, of n and of m trials (m = n by
    default), get the same label."""
    m = n if m is None else m
    need_n, need_m = math.ceil(0.8 * n - 1e-9), math.ceil(0.8 * m - 1e-9)
    total = 0.0
    for first in range(min(n, held) + 1):
        p_first = hypergeom.pmf(first, pool_size, held, n)
        if p_first == 0.0:
            continue
        second = hypergeom.sf(need_m - 1, pool_size - n, held - first, m)
        total += p_first * (second if first >= need_n else 1.0 - second)
    return float(total)


def resampled_agreements(refs: list, fasts: list, ref_trials: int, fast_trials: int,
                         rng: np.random.Generator, n_boot: int = 2000,
                         objects: list | None = None) -> dict:
    """The module docstring's resampled noise floor and agreement over the grasps whose pooled
    reference trials fill two runs and whose pooled protocol trials fill one.

    ``trials_only_agreement``: the chance that a run of ``fast_trials`` drawn from the
    reference's own pool agrees with a disjoint reference run: what the protocol's trial count
    and its rule (at least 0.8 of them) would cost with the reference's physics, so that
    ``floor - trials_only`` is the part of the gap the trial count explains and
    ``trials_only - agreement`` the part its physics does. ``objects`` (one name per grasp)
    adds the floor and agreement of each object (``per_object``)."""
    floor, agree, alone, names = [], [], [], []
    for k in range(len(refs[0])):
        ref_pool = [x for run in refs for x in run[k][3]]
        fast_pool = [x for run in fasts for x in run[k][3]]
        if len(ref_pool) < 2 * ref_trials or len(fast_pool) < fast_trials:
            continue
        size, held = len(ref_pool), sum(ref_pool)
        u_ref = _held_chance(size, held, ref_trials)
        u_fast = _held_chance(len(fast_pool), sum(fast_pool), fast_trials)
        floor.append(_disjoint_agreement(size, held, ref_trials))
        agree.append(u_ref * u_fast + (1.0 - u_ref) * (1.0 - u_fast))
        alone.append(_disjoint_agreement(size, held, fast_trials, ref_trials)
                     if size >= ref_trials + fast_trials else np.nan)
        names.append(objects[k] if objects is not None else None)
    floor, agree, alone = np.array(floor), np.array(agree), np.array(alone)
    boot = rng.integers(0, len(floor), (n_boot, len(floor)))
    gaps = floor[boot].mean(axis=1) - agree[boot].mean(axis=1)
    out = {"noise_floor_agreement": round(float(floor.mean()), 4),
           "label_agreement": round(float(agree.mean()), 4),
           "gap": round(float(floor.mean() - agree.mean()), 4),
           "gap_se": round(float(gaps.std()), 4), "n_grasps": int(len(floor)),
           "trials_only_agreement": round(float(np.nanmean(alone)), 4)}
    if objects is not None:
        names = np.array(names, dtype=object)
        out["per_object"] = {}
        for name in dict.fromkeys(names):
            mask = names == name
            out["per_object"][name] = {
                "noise_floor_agreement": round(float(floor[mask].mean()), 4),
                "label_agreement": round(float(agree[mask].mean()), 4),
                "n_grasps": int(mask.sum())}
    return out


def agreement(a: list, b: list) -> tuple[float, int]:
    pairs = [(x[1], y[1]) for x, y in zip(a, b, strict=True)
             if x[1] is not None and y[1] is not None]
    return (sum(p == q for p, q in pairs) / len(pairs) if pairs else float("nan"),
            len(a) - len(pairs))


def base(runs: list) -> float | None:
    """Share of labelled grasps whose label is success."""
    labels = [r[1] for r in runs if r[1] is not None]
    return round(float(np.mean(labels)), 4) if labels else None


def per_label(runs: list) -> float:
    """CPU seconds of shake trials per labelled grasp."""
    labelled = [r for r in runs if r[1] is not None]
    return sum(r[2] for r in runs) / max(1, len(labelled))


def main() -> None:
    from graspsim.sim.config import preset_trials, preset_values

    parser = argparse.ArgumentParser()
    parser.add_argument("--per-object", type=int, default=24)
    parser.add_argument("--lever-grasps", type=int, default=4)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--reference", default="reference")
    parser.add_argument("--fast", default="fast",
                        help="preset(s) to compare with the reference, comma-separated")
    parser.add_argument("--seed", type=int, default=0, help="the grasp set's seed")
    parser.add_argument("--reference-seeds", type=int, default=3)
    parser.add_argument("--fast-seeds", type=int, default=2)
    args = parser.parse_args()
    if args.reference_seeds < 2 or args.fast_seeds < 1:
        parser.error("--reference-seeds must be >= 2 (a noise floor needs a pair) and "
                     "--fast-seeds >= 1")
    start = time.perf_counter()
    reference = {"preset": args.reference}
    names = [n.strip() for n in args.fast.split(",") if n.strip()]
    fast, fast_trials = {"preset": names[0]}, preset_trials(names[0])
    ref_trials = preset_trials(args.reference)
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(args.workers, mp_context=context) as pool:
        tasks = [(name, i, args.seed, reference) for name in OBJECTS
                 for i in range(args.per_object)]
        sampled = list(pool.map(sample_task, tasks))
        grasps = [s["grasp"] for s in sampled]

        def runs(specs, chosen):
            """Shake ``chosen`` under every (shake, trials, seed) of ``specs``, the tasks of all
            runs interleaved so that a change of the machine's load hits every run alike."""
            tasks = [(g, *spec) for g in chosen for spec in specs]
            done = list(pool.map(shake_task, tasks, chunksize=2))
            return [done[k::len(specs)] for k in range(len(specs))]

        specs = ([(reference, ref_trials, 1000 * (k + 1)) for k in range(args.reference_seeds)]
                 + [({"preset": name}, preset_trials(name), 100_000 + 1000 * k)
                    for name in names for k in range(args.fast_seeds)])
        shaken = runs(specs, grasps)
        refs = shaken[:args.reference_seeds]
        per_protocol = {name: shaken[args.reference_seeds + i * args.fast_seeds:
                                     args.reference_seeds + (i + 1) * args.fast_seeds]
                        for i, name in enumerate(names)}
        fasts = per_protocol[names[0]]
        subset = [g for k, g in enumerate(grasps) if k % args.per_object < args.lever_grasps]
        fast_values = preset_values(names[0])
        shorter = {k: v for k, v in fast_values.items() if k != "scene"}
        levers = {
            "reference": (reference, ref_trials),
            "step_only": ({"preset": args.reference, "scene": fast_values.get("scene", {})},
                          ref_trials),
            "phases_only": ({"preset": args.reference, **shorter}, ref_trials),
            "trials_only": (reference, fast_trials),
            "all": (fast, fast_trials),
        }
        lever_runs = runs([(shake, trials, 1000) for shake, trials in levers.values()], subset)
        lever_cost = {name: per_label(r) for name, r in zip(levers, lever_runs, strict=True)}
    floors = [agreement(a, b)[0] for i, a in enumerate(refs) for b in refs[i + 1:]]
    pairs = [agreement(f, r) for f in fasts for r in refs]
    floor = float(np.mean(floors))
    agree = float(np.mean([p[0] for p in pairs]))
    cost_ref = float(np.mean([per_label(r) for r in refs]))
    cost_fast = float(np.mean([per_label(f) for f in fasts]))
    protocols = {}
    for name, shaken_runs in per_protocol.items():
        pairs_p = [agreement(f, r) for f in shaken_runs for r in refs]
        cost = float(np.mean([per_label(f) for f in shaken_runs]))
        protocols[name] = {
            "trials": preset_trials(name), "speedup": round(cost_ref / cost, 3),
            "label_agreement": round(float(np.mean([q[0] for q in pairs_p])), 4),
            "label_agreement_pairs": [round(q[0], 4) for q in pairs_p],
            "base_rate": [base(f) for f in shaken_runs],
            "shake_cpu_s_per_label": round(cost, 4),
            "resampled": resampled_agreements(refs, shaken_runs, ref_trials,
                                              preset_trials(name), np.random.default_rng(0),
                                              objects=[g["object"] for g in grasps])}
    print(json.dumps({
        "benchmark": "label_cost", "reference": args.reference, "fast": names[0],
        "n_grasps": len(grasps), "objects": len(OBJECTS),
        "trials": {"reference": ref_trials, "fast": fast_trials},
        "speedup": round(cost_ref / cost_fast, 3),
        "label_agreement": round(agree, 4),
        "label_agreement_pairs": [round(p[0], 4) for p in pairs],
        "noise_floor_agreement": round(floor, 4),
        "noise_floor_pairs": [round(f, 4) for f in floors],
        "target_met": bool(agree >= floor - 0.02 and cost_ref / cost_fast >= 5),
        "resampled": protocols[names[0]]["resampled"],
        "n_unlabelled": max(p[1] for p in pairs),
        "base_rate": {"reference": [base(r) for r in refs], "fast": [base(f) for f in fasts]},
        "shake_cpu_s_per_label": {"reference": round(cost_ref, 4), "fast": round(cost_fast, 4),
                                  "reference_runs": [round(per_label(r), 4) for r in refs],
                                  "fast_runs": [round(per_label(f), 4) for f in fasts]},
        "levers_cpu_s_per_label": {k: round(v, 4) for k, v in lever_cost.items()},
        "levers_speedup": {k: round(lever_cost["reference"] / v, 3)
                           for k, v in lever_cost.items()},
        "lever_grasps": len(subset),
        "sample_cpu_s_per_grasp": round(float(np.mean([s["sample_s"] for s in sampled])), 4),
        "score_cpu_s_per_grasp": round(float(np.mean([s["score_s"] for s in sampled])), 4),
        "protocols": protocols,
        "workers": args.workers, "wall_seconds": round(time.perf_counter() - start, 1),
        "cpu_count": os.cpu_count(), "load_average": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
