"""The equivalence path of the pinned outputs: what must still hold where the environment
differs from the pins' (another CPU, another MuJoCo, numpy or BLAS) and bits cannot be expected.

A simulated trial is chaotic: a difference in the last bit of one contact force grows into
another trajectory within a second of shaking, so on another CPU the same grasp and seed give
another (equally valid) draw of its trials. What does not go through such dynamics is compared
within tight tolerances; what does, statistically:

============================  ======================================================  =========
quantity                      why it is stable                                       tolerance
============================  ======================================================  =========
objects' derived physics      mass properties and fidelity are sums over the mesh     rel 1e-7
  and ``model.xml``           (the file must be what the builder writes, exactly)
scores of fixed closed        distance grids, qhull and 6x6 linear algebra on a       rel 1e-7,
  states                      stored state: 2e-13 measured under numpy without AVX2   abs 1e-10
                              and OpenBLAS's Sandybridge kernels
learning records              seeded splits and fits on a fixed synthetic table       rel 1e-7,
                              (equal bits measured under those kernels)               abs 1e-10
quasi-static contacts         bisections in 0.09% steps of a load that holds or       rel 1%
  (``graspsim validate``,     slips: equal under MuJoCo 4.1 and 4.2; a 10% change of
  pinches at each object's    a friction coefficient or a gripping force moves them
  friction)                   10%
per-grasp labels of the       each grasp's trials are new draws of the same chance    see below
  pinned grasps, reshaken     of holding
base rate of the              the sampler's grasps may themselves change (its          see below
  regenerated datasets        closings are simulated)
============================  ======================================================  =========

Labels: for each grasp, its chance of holding is estimated from both runs' trials pooled; two
independent runs of that chance disagree on its label with probability ``q = 2 P(L) (1 -
P(L))`` (``P(L)``: the chance that a run meets the success rule). The disagreements may exceed
their expectation ``sum q`` by at most three standard deviations (``sqrt(sum q (1 - q))``)
plus one, and the labelled successes of the two runs may differ by at most three standard
deviations of their difference (``sqrt(sum q)``) plus one. Base rate of a regenerated
dataset: within three standard errors of two independent samples of its size, plus one grasp.
"""

from __future__ import annotations

import math

OBJECT_RTOL = 1e-7
SCORE_RTOL, SCORE_ATOL = 1e-7, 1e-10
LEARNING_RTOL, LEARNING_ATOL = 1e-7, 1e-10
STATIC_RTOL = 0.01
#: Standard deviations allowed in the statistical comparisons.
SIGMAS = 3.0


def close_differences(before, after, rtol: float, atol: float = 0.0, path: str = "",
                      out: list | None = None, limit: int = 20) -> list[str]:
    """Paths where two JSON values differ beyond ``|a - b| <= atol + rtol * max(|a|, |b|)``
    for numbers (booleans, strings, None and lengths exactly), at most ``limit``."""
    out = [] if out is None else out
    if len(out) >= limit:
        return out
    if isinstance(before, dict) and isinstance(after, dict):
        for key in sorted(set(before) | set(after)):
            if key not in before or key not in after:
                out.append(f"{path}.{key}: only {'after' if key in after else 'before'}")
            else:
                close_differences(before[key], after[key], rtol, atol, f"{path}.{key}", out,
                                  limit)
    elif isinstance(before, list) and isinstance(after, list):
        if len(before) != len(after):
            out.append(f"{path}: {len(before)} items before, {len(after)} after")
        else:
            for i, (a, b) in enumerate(zip(before, after, strict=True)):
                close_differences(a, b, rtol, atol, f"{path}[{i}]", out, limit)
    elif _number(before) and _number(after):
        if abs(before - after) > atol + rtol * max(abs(before), abs(after)):
            out.append(f"{path}: before {before!r}, after {after!r}")
    elif before != after or type(before) is not type(after):
        out.append(f"{path}: before {before!r}, after {after!r}")
    return out


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _label_chance(p: float, n: int, threshold: float) -> float:
    """P(at least ceil(threshold * n) of n trials hold) for a grasp that holds with chance p."""
    need = math.ceil(threshold * n - 1e-9)
    return sum(math.comb(n, k) * p ** k * (1 - p) ** (n - k) for k in range(need, n + 1))


def _label(statuses: list[str], threshold: float) -> bool | None:
    valid = [s for s in statuses if s in ("success", "failure")]
    if not valid:
        return None
    return sum(s == "success" for s in valid) / len(valid) >= threshold - 1e-9


def label_agreement(before: list[dict], after: list[dict], threshold: float) -> dict:
    """Compare the trials of the same grasps in two runs (``{grasp_id, trial_status}`` each):
    ``disagreements`` and their allowed ``max_disagreements``, the labelled successes of each
    run and their allowed difference, and ``ok``."""
    runs = {r["grasp_id"]: r["trial_status"] for r in after}
    disagree, q_sum, q_var, successes = 0, 0.0, 0.0, [0, 0]
    grasps = 0
    for row in before:
        statuses = runs.get(row["grasp_id"])
        if statuses is None:
            continue
        a, b = _label(row["trial_status"], threshold), _label(statuses, threshold)
        if a is None or b is None:
            continue
        grasps += 1
        valid = [s for s in row["trial_status"] + statuses if s in ("success", "failure")]
        p = sum(s == "success" for s in valid) / len(valid)
        n = round(len(valid) / 2)
        chance = _label_chance(p, max(n, 1), threshold)
        q = 2.0 * chance * (1.0 - chance)
        q_sum, q_var = q_sum + q, q_var + q * (1.0 - q)
        disagree += a != b
        successes[0] += a
        successes[1] += b
    max_disagree = q_sum + SIGMAS * math.sqrt(q_var) + 1.0
    max_gap = SIGMAS * math.sqrt(q_sum) + 1.0
    return {"grasps": grasps, "missing": len(before) - grasps, "disagreements": disagree,
            "expected_disagreements": round(q_sum, 3),
            "max_disagreements": round(max_disagree, 3), "successes": successes,
            "max_success_gap": round(max_gap, 3),
            "ok": grasps == len(before) and disagree <= max_disagree
            and abs(successes[0] - successes[1]) <= max_gap}


def base_rate_agreement(before: list[dict], after: list[dict]) -> dict:
    """The base rates (share of labelled rows that are successes) of two datasets of the same
    config, and whether they differ by at most three standard errors of two independent samples
    of their size, plus one grasp."""
    def labels(rows):
        return [r["label"] for r in rows if r.get("label") is not None]

    a, b = labels(before), labels(after)
    if not a or not b:
        return {"ok": False, "reason": "a dataset has no labelled grasp"}
    p = (sum(a) + sum(b)) / (len(a) + len(b))
    se = math.sqrt(p * (1 - p) * (1 / len(a) + 1 / len(b)))
    gap = abs(sum(a) / len(a) - sum(b) / len(b))
    bound = SIGMAS * se + 1.0 / min(len(a), len(b))
    return {"base_rate": [sum(a) / len(a), sum(b) / len(b)], "gap": gap, "max_gap": bound,
            "ok": gap <= bound}
