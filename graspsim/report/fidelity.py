"""The ground truth's fidelity: how the dataset's labels compare with the anchors we have.

``graspsim reproduce`` writes a fidelity section into ``report.md`` (:func:`fidelity_markdown`)
from :func:`summarize` and :func:`write_fidelity`:

- per-object base rates (success rate >= 0.8) and the shares of intermediate (0 < rate < 1) and
  zero success rates, beside the anchors (:data:`ANCHORS`): the same lab's physical replication
  of the thesis (72 grasps of the nine objects, 8 trials: 44% at >= 0.8, about a quarter in
  between), the targets of the fidelity issue (:data:`TARGETS`), and the earlier ``broad``
  sampler's run of the thesis config (:data:`BROAD_SAMPLER`);
- the physics validation table (``graspsim validate``, run with the dataset's shake settings);
- success by skewness band, in both definitions (:func:`alignment_deg`), beside the T-RO 2012
  finding (:data:`TRO_2012`);
- how the failed trials failed (mode and phase);
- a gallery of 24 grasps drawn with the dataset's seed
  (:func:`graspsim.report.gallery.pick_gallery`).
"""

from __future__ import annotations

import collections
import json
from pathlib import Path

import numpy as np

from graspsim.learn.metrics import wilson
from graspsim.physical.osu import (
    OSU_CSV,
    SENSITIVITY_JSON,
    comparison_markdown,
    sensitivity_markdown,
)
from graspsim.physical.osu import comparison as osu_comparison
from graspsim.schema import SUCCESS_THRESHOLD, held

#: Physical anchors: the thesis lab's physical replication (OSUrobotics/
#: automatic_barrett_grasp_replication, ``grasp_data/grasp_list.csv``: 72 BarrettHand grasps of
#: the nine objects, 8 trials each): 32 of the 72 at >= 0.8, 18 strictly between 0 and 1.
ANCHORS = {
    "physical_base_rate": 0.44,        # share of grasps at >= 0.8, OSU replication
    "physical_intermediate": 0.25,     # "about a quarter in between"
}
#: The fidelity issue's targets on the thesis config, seed 0: (low, high) inclusive.
TARGETS = {"base_rate": (0.40, 0.80), "object_base_rate_min": 0.25,
           "intermediate": (0.15, 0.35)}
#: The broad sampler's thesis-config dataset (seed 0, 522 grasps), as measured before the
#: plausible sampler and the risers (the fidelity issue's table): base rate per object.
BROAD_SAMPLER = {"cd_case": 0.0, "remote": 0.0, "cereal_box": 0.034, "pitcher": 0.17,
                 "water_bottle": 0.19, "soap_dispenser": 0.22, "soda_can": 0.29,
                 "coil": 0.36, "martini_glass": 0.53, "all": 0.201, "intermediate": 0.366}
#: Balasubramanian et al. (T-RO 2012): grasps with the wrist aligned to the object's principal
#: axes ("low skewness") were robust 93% of the time, others 77%.
TRO_2012 = {"aligned": 0.93, "not aligned": 0.77}
#: Angle (deg) from the nearest principal axis under which an approach counts as aligned.
ALIGNED_DEG = 20.0
#: Bands of the thesis' skewness metric (deg between the approach and e1, 0..180).
SKEWNESS_BANDS = (("along e1 (0-30, 150-180)", lambda s: (s < 30) | (s >= 150)),
                  ("oblique (30-60, 120-150)", lambda s: ((s >= 30) & (s < 60))
                   | ((s >= 120) & (s < 150))),
                  ("across e1 (60-120)", lambda s: (s >= 60) & (s < 120)))


def alignment_deg(quaternions: np.ndarray, principal_axes: np.ndarray,
                  principal_extents: np.ndarray | None = None) -> np.ndarray:
    """(n,) angle (deg) between each grasp's approach (palm +z in the object frame, from its
    quaternion w x y z) and the nearest of the object's principal axes (either sign): 0 when the
    wrist is lined up with an axis (T-RO 2012's "low skewness"), at most 54.7. For a round
    cross-section (``principal_extents`` e2 and e3 within 15%, as the plausible sampler's rule)
    every direction across e1 is a principal one: the angle is to e1 or to the plane across it.
    """
    from graspsim.rotations import quat_to_mat
    from graspsim.sim.plausible import ROUND

    axes = np.asarray(principal_axes, dtype=float)
    approach = np.array([quat_to_mat(q)[:, 2] for q in np.asarray(quaternions, dtype=float)])
    cos = np.abs(approach @ axes.T)
    angle = np.rad2deg(np.arccos(np.clip(cos.max(axis=1), -1.0, 1.0)))
    if principal_extents is not None:
        e = np.asarray(principal_extents, dtype=float)
        if abs(e[1] - e[2]) <= ROUND * max(e[1], e[2]):
            to_e1 = np.rad2deg(np.arccos(np.clip(cos[:, 0], -1.0, 1.0)))
            angle = np.minimum(to_e1, 90.0 - to_e1)
    return angle


def _rates(rate: np.ndarray, threshold: float) -> dict:
    success = held(rate, threshold)
    n_held = int(np.sum(success))
    return {"n": int(len(rate)), "base_rate": float(np.mean(success)),
            "base_rate_95": wilson(n_held, len(rate)),
            "intermediate": float(np.mean((rate > 0) & (rate < 1))),
            "zero": float(np.mean(rate == 0)), "mean": float(np.mean(rate))}


def summarize(table, threshold: float = SUCCESS_THRESHOLD) -> dict:
    """Fidelity numbers of a dataset table (the labelled rows of ``graspsim generate``)."""
    from graspsim.objects import load

    objects = np.array(table.column("object").to_pylist())
    rate = np.asarray(table.column("success_rate").to_pylist(), dtype=float)
    names = list(dict.fromkeys(objects.tolist()))
    per_object = {name: _rates(rate[objects == name], threshold) for name in names}
    overall = _rates(rate, threshold)
    quats = np.column_stack([table.column(f"quaternion_{a}").to_numpy() for a in "wxyz"])
    align = np.empty(len(rate))
    for name in names:
        m = objects == name
        model = load(name)
        align[m] = alignment_deg(quats[m], model.principal_axes, model.principal_extents)
    skew = np.asarray(table.column("skewness").to_pylist(), dtype=float)
    bands = [{"band": label, **_rates(rate[rule(skew)], threshold)}
             for label, rule in SKEWNESS_BANDS if rule(skew).any()]
    aligned = align <= ALIGNED_DEG
    alignment = [{"band": f"aligned (within {ALIGNED_DEG:g} deg of a principal axis)",
                  **_rates(rate[aligned], threshold)} if aligned.any() else None,
                 {"band": "not aligned", **_rates(rate[~aligned], threshold)}
                 if (~aligned).any() else None]
    modes, phases = collections.Counter(), collections.Counter()
    for row_modes, row_phases in zip(table.column("trial_failure_mode").to_pylist(),
                                     table.column("trial_failure_phase").to_pylist(),
                                     strict=True):
        for mode, phase in zip(row_modes, row_phases, strict=True):
            if mode:
                modes[mode] += 1
                phases[phase] += 1
    low, high = TARGETS["base_rate"]
    ilow, ihigh = TARGETS["intermediate"]
    worst = min(per_object, key=lambda n: per_object[n]["base_rate"])
    targets = [
        {"target": f"base rate within {low:.2f}-{high:.2f}", "measured": overall["base_rate"],
         "met": low <= overall["base_rate"] <= high},
        {"target": f"every object's base rate >= {TARGETS['object_base_rate_min']:.2f}",
         "measured": per_object[worst]["base_rate"], "worst": worst,
         "met": per_object[worst]["base_rate"] >= TARGETS["object_base_rate_min"]},
        {"target": f"intermediate share within {ilow:.2f}-{ihigh:.2f}",
         "measured": overall["intermediate"], "met": ilow <= overall["intermediate"] <= ihigh},
    ]
    return {"threshold": threshold, "overall": overall, "per_object": per_object,
            "skewness_bands": bands, "alignment_bands": [a for a in alignment if a],
            "failure_modes": dict(modes.most_common()), "failure_phases": dict(
                phases.most_common()), "targets": targets}


def base_rate_figure(summary: dict, stem: str | Path) -> list[Path]:
    """Per-object base rates beside the broad sampler's and the physical replication's."""
    from graspsim.report.figures import _new_figure, save_figure

    names = list(summary["per_object"])
    ours = [summary["per_object"][n]["base_rate"] for n in names]
    fig = _new_figure(8.5, 3.4)
    ax = fig.add_subplot()
    x = np.arange(len(names))
    low, high = TARGETS["base_rate"]
    ax.axhspan(low, high, color="0.92", label=f"target overall {low:.2f}-{high:.2f}")
    ax.axhline(TARGETS["object_base_rate_min"], color="0.5", lw=0.8, ls=":",
               label=f"target per object >= {TARGETS['object_base_rate_min']:.2f}")
    ax.axhline(ANCHORS["physical_base_rate"], color="tab:green", lw=1.2, ls="--",
               label=f"physical replication {ANCHORS['physical_base_rate']:.0%}")
    ax.bar(x, ours, width=0.6, color="tab:blue", label="this dataset")
    broad = [BROAD_SAMPLER.get(n, np.nan) for n in names]
    ax.plot(x, broad, "s", color="tab:red", mfc="none", label="broad sampler (before)")
    ax.set_xticks(x, [n.replace("_", " ") for n in names], rotation=30, ha="right",
                  fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("base rate (success rate >= 0.8)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return save_figure(fig, stem)


def write_fidelity(folder: Path, table, shake_config, seed: int = 0,
                   threshold: float = SUCCESS_THRESHOLD, gallery_size: int = 24) -> dict:
    """Validate the physics, summarize, draw the base rates and the gallery into ``folder``.

    Returns {"summary", "validation" (a ValidationReport), "figures" {name: paths},
    "failed_renders"}.
    """
    from graspsim.report import gallery
    from graspsim.sim.validate import validate

    summary = summarize(table, threshold)
    if OSU_CSV.is_file() and "contact_links" in table.column_names:
        summary["osu"] = osu_comparison(table)  # the Barrett against its lab, by rates
    if SENSITIVITY_JSON.is_file():
        summary["osu_sensitivity"] = json.loads(SENSITIVITY_JSON.read_text())
    report = validate(shake_config)
    figures = {"base_rates": base_rate_figure(summary, folder / "fidelity_base_rates")}
    rows = gallery.pick_gallery(table.column("object").to_pylist(), gallery_size, seed)
    images, captions, failed = gallery.render_rows(
        table, rows, shake_config, (240, 180),
        caption=lambda r: f"{r['object']} #{r['index']}: {r['success_rate']:.1f}")
    figures["gallery"] = gallery.gallery_figure(
        images, captions, folder / "fidelity_gallery",
        title=f"{len(rows)} grasps drawn with seed {seed} (success rate after the index)")
    return {"summary": summary, "validation": report, "figures": figures,
            "failed_renders": failed}


def _pct(value: float) -> str:
    return f"{100 * value:.1f}%"


def fidelity_markdown(fidelity: dict, figure) -> str:
    """The report's fidelity section; ``figure(title, paths, caption)`` formats a figure."""
    s, report = fidelity["summary"], fidelity["validation"]
    lines = ["## Fidelity of the ground truth", "",
             "How far the shake-test labels can be trusted: the targets and anchors they are "
             "held against, the physics checked against hand-solved answers, and the grasps "
             "themselves.", "", "| Target | Measured | Met |", "|:---|---:|:---|"]
    for t in s["targets"]:
        worst = f" ({t['worst']})" if "worst" in t else ""
        lines.append(f"| {t['target']} | {_pct(t['measured'])}{worst} | "
                     f"{'yes' if t['met'] else '**no**'} |")
    o = s["overall"]
    lines += ["", f"Overall: {o['n']} grasps, base rate {_pct(o['base_rate'])}, intermediate "
              f"success rates {_pct(o['intermediate'])}, zero {_pct(o['zero'])}. Anchors: the "
              f"physical replication had {_pct(ANCHORS['physical_base_rate'])} of its grasps at "
              f">= 0.8 and about {_pct(ANCHORS['physical_intermediate'])} in between; the "
              f"broad sampler's thesis dataset {_pct(BROAD_SAMPLER['all'])} and "
              f"{_pct(BROAD_SAMPLER['intermediate'])}. The histogram of the success rates is "
              "the dataset section's \"Per-grasp success rates\" figure.", "",
              "| Object | Grasps | Base rate | Intermediate | Zero | Mean rate | Broad sampler |",
              "|:---|---:|---:|---:|---:|---:|---:|"]
    for name, r in s["per_object"].items():
        broad = BROAD_SAMPLER.get(name)
        lines.append(f"| {name} | {r['n']} | {_pct(r['base_rate'])} | "
                     f"{_pct(r['intermediate'])} | {_pct(r['zero'])} | {r['mean']:.2f} | "
                     f"{'' if broad is None else _pct(broad)} |")
    lines += ["", figure("Base rates per object", fidelity["figures"]["base_rates"],
                         "Bars: this dataset; squares: the broad sampler before the plausible "
                         "sampler and the risers; dashed: the physical replication."), "",
              "### Physics validation", "",
              f"`graspsim validate` with this dataset's shake settings: "
              f"**{'passed' if report.passed else 'FAILED'}** "
              f"({sum(c.passed for c in report.checks)} of {len(report.checks)} checks).", "",
              report.table(), "",
              "### Success by skewness", "",
              "The thesis' skewness (metric 9, `skewness`) is the angle between the palm's "
              "approach axis and the object's longest principal axis e1, 0-180 degrees (the "
              "thesis rates mid-range as better). T-RO 2012's \"low skewness\" is the wrist "
              "aligned with the object's principal axes: here, the approach within "
              f"{ALIGNED_DEG:g} degrees of any principal axis. T-RO 2012 found aligned grasps "
              f"robust {_pct(TRO_2012['aligned'])} of the time against "
              f"{_pct(TRO_2012['not aligned'])}.", "",
              "| Definition | Band | Grasps | Base rate | 95% interval | Mean rate |",
              "|:---|:---|---:|---:|---:|---:|"]
    for kind, key in (("thesis skewness", "skewness_bands"), ("T-RO alignment",
                                                              "alignment_bands")):
        for b in s[key]:
            low, high = b["base_rate_95"]
            lines.append(f"| {kind} | {b['band']} | {b['n']} | {_pct(b['base_rate'])} | "
                         f"{_pct(low)}-{_pct(high)} | {b['mean']:.2f} |")
    if s.get("osu"):
        lines += ["", *comparison_markdown(s["osu"])]
    if s.get("osu_sensitivity"):
        lines += sensitivity_markdown(s["osu_sensitivity"])
    total = sum(s["failure_modes"].values())
    lines += ["", "### How trials failed", "",
              f"{total} failed trials: " + ", ".join(
                  f"{k.replace('_', ' ')} {v}" for k, v in s["failure_modes"].items())
              + "; in phase " + ", ".join(f"{k} {v}" for k, v in s["failure_phases"].items())
              + ".", "",
              figure("Gallery of sampled grasps", fidelity["figures"]["gallery"],
                     "Closed grasps (MuJoCo, the nominal trial at the end of settling) drawn "
                     "with the dataset's seed, every object in turn, to judge by eye.")]
    if fidelity["failed_renders"]:
        lines += ["Renders that failed: " + "; ".join(fidelity["failed_renders"]), ""]
    return "\n".join(lines) + "\n"
