"""The thesis' own numbers (Unrath 2014, chapter 4 and Appendix A) and its findings, checked.

The numbers are typed from the thesis: Table 4.1 (mean number of test points predicted), Table
A.1 (mean precision / recall at the prediction cutoff 0.5), both at binSize=30, energy=30, over
100 splits of 522 grasps, and the seconds per split of section 4 ("a GP takes 1.07 sec per split,
versus LR's .171 sec").

The findings are the thesis' claims that our data can confirm or contradict. Each check is a
rule on numbers; :func:`check_findings` applies it to our experiment, :func:`thesis_findings` to
the thesis' own tables (every rule holds there, which is how the rules were chosen):

1. ``filtering_raises_precision``: every classifier's mean precision at the highest precision
   cutoff (0.9 when the grid has it) is above its unfiltered mean precision ("All three
   classifiers benefit from the kd-tree filtering strategy, usually with a 5-6% gain in precision
   at a precision-filtering cutoff of 0.9"). The gain is in percentage points of precision; the
   thesis' Table A.1 gives +4.6 (GP), +5.7 (LR) and +6.1 (local LR). With per-split numbers the
   paired gain's standard error is reported as well.
2. ``predicted_falls``: every classifier's mean number of predicted test points does not rise
   from one cutoff to the next (no filtering, 0.5, ..., 0.9) and is lower at the highest cutoff
   than unfiltered (Table 4.1: 172 -> 72-92).
3. ``gp_equals_lr_above_local``: averaged over the rows of Table A.1 (no filtering and every
   cutoff), the global GP's and global LR's mean precisions differ by less than
   :data:`ABOUT_EQUAL` (2 percentage points) and both are above the local LR's ("the global GP
   generally has the highest precision ..., with the global LR only slightly lower. Local LR
   performs disappointingly").
4. ``lr_faster_than_gp``: the global LR's mean fit-and-predict seconds per split are below the
   global GP's (1.07 s vs 0.171 s in the thesis).

An outcome is ``"holds"``, ``"does not hold"`` or ``"undetermined"`` (a number the rule needs is
undefined, e.g. precision when nothing was predicted positive in any split, or a classifier is
missing from the grid).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.config import (  # noqa: F401 (the thesis' settings, re-exported)
    THESIS_BIN_SIZE,
    THESIS_CUTOFFS,
    THESIS_ENERGY_THRESHOLD,
    THESIS_ENERGY_THRESHOLDS,
    THESIS_N_SPLITS,
)

#: The thesis' dataset: 522 human-selected grasps.
THESIS_N_GRASPS = 522
#: The classifiers of Tables 4.1 and A.1, in their column order.
THESIS_CLASSIFIERS: tuple[str, ...] = tuple(CLASSIFIER_LABELS)

#: Table 4.1: number of overall prediction points (mean over splits), binSize=30, energy=30.
THESIS_TABLE_4_1: dict[float | None, dict[str, float]] = {
    None: {"global_gp": 172.0, "global_lr": 172.0, "local_lr": 172.0},
    0.5: {"global_gp": 146.11, "global_lr": 161.7, "local_lr": 138.95},
    0.6: {"global_gp": 135.4, "global_lr": 151.73, "local_lr": 125.91},
    0.7: {"global_gp": 125.25, "global_lr": 137.05, "local_lr": 109.7},
    0.8: {"global_gp": 113.05, "global_lr": 113.03, "local_lr": 95.8},
    0.9: {"global_gp": 91.69, "global_lr": 72.84, "local_lr": 72.03},
}

#: Table A.1: (precision, recall) at the prediction cutoff 0.5, binSize=30, energy=30.
THESIS_TABLE_A_1: dict[float | None, dict[str, tuple[float, float]]] = {
    None: {"global_gp": (0.8348, 0.6372), "global_lr": (0.8367, 0.6382),
           "local_lr": (0.7892, 0.5630)},
    0.5: {"global_gp": (0.8556, 0.5838), "global_lr": (0.8492, 0.5765),
          "local_lr": (0.8088, 0.5070)},
    0.6: {"global_gp": (0.8854, 0.5590), "global_lr": (0.8560, 0.5444),
          "local_lr": (0.8180, 0.4634)},
    0.7: {"global_gp": (0.8676, 0.5103), "global_lr": (0.8656, 0.4983),
          "local_lr": (0.8336, 0.4000)},
    0.8: {"global_gp": (0.8782, 0.4672), "global_lr": (0.8845, 0.4395),
          "local_lr": (0.8471, 0.3538)},
    0.9: {"global_gp": (0.8804, 0.3780), "global_lr": (0.8934, 0.3729),
          "local_lr": (0.8500, 0.2690)},
}

#: Seconds per split (section 4); the thesis gives none for the local LR.
THESIS_SECONDS_PER_SPLIT: dict[str, float] = {"global_gp": 1.07, "global_lr": 0.171}

#: The gain the thesis reports at a precision cutoff of 0.9, in precision (0.05-0.06).
THESIS_GAIN_AT_0_9 = (0.05, 0.06)

#: Largest row-averaged precision difference of two classifiers called "about equal".
ABOUT_EQUAL = 0.02

HOLDS, DOES_NOT_HOLD, UNDETERMINED = "holds", "does not hold", "undetermined"
OUTCOMES = (HOLDS, DOES_NOT_HOLD, UNDETERMINED)


@dataclass(frozen=True)
class FindingNumbers:
    """The numbers the findings need, at one (bin size, energy threshold).

    precision : cutoff -> classifier -> mean precision over splits (NaN undefined)
    predicted : cutoff -> classifier -> mean number of predicted test points
    seconds : classifier -> mean fit-and-predict seconds per split (may be empty)
    precision_splits : cutoff -> classifier -> (s,) per-split precision (NaN undefined), optional
    cutoffs : the cutoffs in order, None (no filtering) first
    """

    precision: Mapping
    predicted: Mapping
    seconds: Mapping = field(default_factory=dict)
    precision_splits: Mapping | None = None
    cutoffs: tuple = THESIS_CUTOFFS


@dataclass(frozen=True)
class Finding:
    """One finding of the thesis and whether it holds on the numbers given.

    key : identifier (``filtering_raises_precision``, ...)
    claim : the finding in words
    thesis : what the thesis reported
    outcome : "holds", "does not hold" or "undetermined"
    evidence : the numbers behind the outcome, in words
    numbers : the same numbers, JSON-ready
    """

    key: str
    claim: str
    thesis: str
    outcome: str
    evidence: str
    numbers: dict

    def to_dict(self) -> dict:
        return {"key": self.key, "claim": self.claim, "thesis": self.thesis,
                "outcome": self.outcome, "evidence": self.evidence, "numbers": self.numbers}


def _finite(value) -> bool:
    return value is not None and isinstance(value, int | float) and math.isfinite(value)


def _pp(value: float) -> str:
    return f"{100 * value:+.1f} pp" if _finite(value) else "undefined"


def _f(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}f}" if _finite(value) else "undefined"


def _classifiers(numbers: FindingNumbers) -> list[str]:
    first = numbers.cutoffs[0]
    return [c for c in THESIS_CLASSIFIERS if c in numbers.precision.get(first, {})]


def _filtered_cutoff(numbers: FindingNumbers):
    filtered = [c for c in numbers.cutoffs if c is not None]
    if not filtered:
        return None
    return 0.9 if any(abs(c - 0.9) < 1e-9 for c in filtered) else max(filtered)


def filtering_raises_precision(numbers: FindingNumbers) -> Finding:
    """Finding 1: precision at the highest cutoff is above unfiltered, for every classifier."""
    claim = "Precision filtering raises precision (no filtering -> cutoff 0.9)"
    thesis = ("all three classifiers gain, 'usually with a 5-6% gain in precision at a "
              "precision-filtering cutoff of 0.9' (Table A.1: GP +4.6, LR +5.7, local LR "
              "+6.1 pp)")
    top = _filtered_cutoff(numbers)
    classifiers = _classifiers(numbers)
    if top is None or None not in numbers.precision or not classifiers:
        return Finding("filtering_raises_precision", claim, thesis, UNDETERMINED,
                       "the experiment has no unfiltered row or no filtered cutoff", {})
    per = {}
    parts = []
    for c in classifiers:
        before = float(numbers.precision[None][c])
        after = float(numbers.precision[top][c])
        gain = after - before
        entry = {"unfiltered": before, "filtered": after, "gain": gain}
        text = f"{CLASSIFIER_LABELS[c]} {_f(before)} -> {_f(after)} ("
        text += _pp(gain) if _finite(gain) else "gain undefined"
        if numbers.precision_splits is not None:
            a = np.asarray(numbers.precision_splits[None][c], dtype=float)
            b = np.asarray(numbers.precision_splits[top][c], dtype=float)
            paired = (b - a)[np.isfinite(a) & np.isfinite(b)]
            if len(paired) > 1:
                se = float(paired.std(ddof=1) / math.sqrt(len(paired)))
                entry.update(paired_gain_mean=float(paired.mean()), paired_gain_se=se,
                             paired_splits=len(paired))
                text += f", paired over {len(paired)} splits {_pp(float(paired.mean()))} ± "
                text += f"{100 * se:.1f} (s.e.)"
                if abs(float(paired.mean())) <= 2 * se:
                    text += ", within 2 s.e. of no change"
        parts.append(text + ")")
        per[c] = entry
    gains = [per[c]["gain"] for c in classifiers]
    if not all(_finite(g) for g in gains):
        outcome = UNDETERMINED
    elif all(g > 0 for g in gains):
        outcome = HOLDS
    else:
        outcome = DOES_NOT_HOLD
    raised = sum(1 for g in gains if _finite(g) and g > 0)
    evidence = (f"mean precision, no filtering -> cutoff {top:g}: " + "; ".join(parts)
                + f". {raised} of {len(classifiers)} classifiers gain; the thesis saw 5-6 pp.")
    return Finding("filtering_raises_precision", claim, thesis, outcome, evidence,
                   {"cutoff": top, "classifiers": per, "thesis_gain": list(THESIS_GAIN_AT_0_9)})


def predicted_falls(numbers: FindingNumbers) -> Finding:
    """Finding 2: the number of predicted points never rises with the cutoff and falls overall."""
    claim = "The number of predicted test points falls as the precision cutoff rises"
    thesis = ("Table 4.1: 172 unfiltered -> 91.69 (GP), 72.84 (LR), 72.03 (local LR) at 0.9, "
              "falling at every step")
    classifiers = _classifiers(numbers)
    cutoffs = list(numbers.cutoffs)
    if len(cutoffs) < 2 or not classifiers:
        return Finding("predicted_falls", claim, thesis, UNDETERMINED,
                       "the experiment has fewer than two cutoffs", {})
    per, parts, ok = {}, [], []
    for c in classifiers:
        series = [float(numbers.predicted[k][c]) for k in cutoffs]
        finite = all(_finite(v) for v in series)
        steps = zip(series[:-1], series[1:], strict=True)
        never_rises = finite and all(b <= a + 1e-9 for a, b in steps)
        falls = finite and series[-1] < series[0]
        per[c] = {"predicted": series, "never_rises": never_rises, "falls": falls,
                  "kept_fraction": series[-1] / series[0] if finite and series[0] else None}
        ok.append(never_rises and falls if finite else None)
        parts.append(f"{CLASSIFIER_LABELS[c]} " + " -> ".join(f"{v:.1f}" for v in series))
    if any(v is None for v in ok):
        outcome = UNDETERMINED
    else:
        outcome = HOLDS if all(ok) else DOES_NOT_HOLD
    labels = ", ".join("none" if k is None else f"{k:g}" for k in cutoffs)
    evidence = f"mean predicted test points at cutoffs {labels}: " + "; ".join(parts) + "."
    return Finding("predicted_falls", claim, thesis, outcome, evidence,
                   {"cutoffs": cutoffs, "classifiers": per})


def gp_equals_lr_above_local(numbers: FindingNumbers) -> Finding:
    """Finding 3: row-averaged precision of GP and LR within ABOUT_EQUAL, both above local LR."""
    claim = "Global GP is about equal to global LR, and both are above local LR in precision"
    thesis = ("'the global GP generally has the highest precision ..., with the global LR only "
              "slightly lower. Local LR performs disappointingly' (Table A.1 row means: GP "
              "0.8670, LR 0.8642, local LR 0.8245)")
    needed = ("global_gp", "global_lr", "local_lr")
    if not all(c in _classifiers(numbers) for c in needed):
        return Finding("gp_equals_lr_above_local", claim, thesis, UNDETERMINED,
                       "the experiment lacks one of the three classifiers", {})
    means = {}
    rows_defined = {}
    for c in needed:
        values = np.array([float(numbers.precision[k][c]) for k in numbers.cutoffs])
        rows_defined[c] = int(np.isfinite(values).sum())
        means[c] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
    # Compare on the rows where all three are defined, so that one classifier's missing row
    # does not shift its average.
    table = np.array([[float(numbers.precision[k][c]) for c in needed] for k in numbers.cutoffs])
    common = np.isfinite(table).all(axis=1)
    if not common.any():
        return Finding("gp_equals_lr_above_local", claim, thesis, UNDETERMINED,
                       "precision is undefined in every row for some classifier",
                       {"row_means": means})
    gp, lr, local = table[common].mean(axis=0)
    difference = float(gp - lr)
    equal = abs(difference) < ABOUT_EQUAL
    above = bool(gp > local and lr > local)
    outcome = HOLDS if equal and above else DOES_NOT_HOLD
    rows_above = {
        c: int(sum(1 for row in table[common] if row[needed.index(c)] > row[2]))
        for c in ("global_gp", "global_lr")
    }
    evidence = (
        f"mean precision over {int(common.sum())} row(s) of Table A.1: GP {gp:.4f}, LR "
        f"{lr:.4f}, local LR {local:.4f}; GP - LR = {_pp(difference)} "
        f"({'within' if equal else 'beyond'} ±{100 * ABOUT_EQUAL:.0f} pp); "
        f"GP - local LR = {_pp(float(gp - local))}, LR - local LR = {_pp(float(lr - local))}; "
        f"GP above local LR in {rows_above['global_gp']} row(s), LR in "
        f"{rows_above['global_lr']}."
    )
    return Finding("gp_equals_lr_above_local", claim, thesis, outcome, evidence, {
        "row_means": {"global_gp": float(gp), "global_lr": float(lr), "local_lr": float(local)},
        "rows_compared": int(common.sum()), "gp_minus_lr": difference,
        "about_equal_tolerance": ABOUT_EQUAL, "rows_above_local": rows_above,
        "rows_defined": rows_defined,
    })


def lr_faster_than_gp(numbers: FindingNumbers) -> Finding:
    """Finding 4: global LR's seconds per split are below the global GP's."""
    claim = "Logistic regression is faster than the Gaussian process"
    gp_s, lr_s = THESIS_SECONDS_PER_SPLIT["global_gp"], THESIS_SECONDS_PER_SPLIT["global_lr"]
    thesis = (f"GP {gp_s:g} s per split vs LR {lr_s:g} s ({gp_s / lr_s:.1f}x), on 1/3 of "
              f"{THESIS_N_GRASPS} grasps")
    gp = numbers.seconds.get("global_gp")
    lr = numbers.seconds.get("global_lr")
    if not (_finite(gp) and _finite(lr)):
        return Finding("lr_faster_than_gp", claim, thesis, UNDETERMINED,
                       "no timing of both global classifiers", {})
    ratio = gp / lr if lr > 0 else float("inf")
    outcome = HOLDS if lr < gp else DOES_NOT_HOLD
    evidence = (f"mean fit-and-predict seconds per split: GP {gp:.4f} s, LR {lr:.4f} s "
                f"(GP/LR = {ratio:.1f}x; the thesis: 6.3x)")
    return Finding("lr_faster_than_gp", claim, thesis, outcome, evidence,
                   {"global_gp_seconds": float(gp), "global_lr_seconds": float(lr),
                    "ratio": float(ratio), "thesis": dict(THESIS_SECONDS_PER_SPLIT)})


FINDINGS = (filtering_raises_precision, predicted_falls, gp_equals_lr_above_local,
            lr_faster_than_gp)


def findings_from_numbers(numbers: FindingNumbers) -> list[Finding]:
    """Every finding, checked on ``numbers``."""
    return [check(numbers) for check in FINDINGS]


def thesis_numbers() -> FindingNumbers:
    """The thesis' Tables 4.1 and A.1 and its timings as :class:`FindingNumbers`."""
    return FindingNumbers(
        precision={k: {c: v[0] for c, v in row.items()} for k, row in THESIS_TABLE_A_1.items()},
        predicted=THESIS_TABLE_4_1,
        seconds=THESIS_SECONDS_PER_SPLIT,
        cutoffs=THESIS_CUTOFFS,
    )


def thesis_findings() -> list[Finding]:
    """The findings checked on the thesis' own numbers (all hold)."""
    return findings_from_numbers(thesis_numbers())


def sorted_cutoffs(cutoffs) -> tuple:
    """Precision cutoffs in the tables' order: no filtering (None) first, then ascending."""
    return tuple(sorted(cutoffs, key=lambda k: -1.0 if k is None else k))


def result_numbers(result, bin_size: int | None = None,
                   energy_threshold: float | None = None) -> FindingNumbers:
    """:class:`FindingNumbers` of an :class:`~graspsim.learn.ExperimentResult` at one setting
    (default: the config's table setting, the thesis' 30 / 30 when in the grid)."""
    cfg = result.config
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)
    precision, predicted, splits = {}, {}, {}
    for cutoff in cfg.precision_cutoffs:
        precision[cutoff], predicted[cutoff], splits[cutoff] = {}, {}, {}
        for c in cfg.classifiers:
            m = result.split_metrics(c, bin_size, energy_threshold, cutoff)
            p = np.asarray(m["precision"], dtype=float)
            splits[cutoff][c] = p
            precision[cutoff][c] = float(np.nanmean(p)) if np.isfinite(p).any() else float("nan")
            predicted[cutoff][c] = float(np.mean(m["predicted"]))
    seconds = {c: result.seconds_per_split(c, energy_threshold) for c in cfg.classifiers}
    cutoffs = sorted_cutoffs(cfg.precision_cutoffs)
    return FindingNumbers(precision=precision, predicted=predicted, seconds=seconds,
                          precision_splits=splits, cutoffs=cutoffs)


def check_findings(result, bin_size: int | None = None,
                   energy_threshold: float | None = None) -> list[Finding]:
    """Every finding, checked on an experiment's result at one setting."""
    return findings_from_numbers(result_numbers(result, bin_size, energy_threshold))
