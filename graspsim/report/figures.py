"""The thesis' figures from our data: matplotlib, headless (Agg), each saved as PNG and PDF.

- :func:`energy_histogram`: Figure 3.3, the surrogate energy over the dataset, thresholds marked.
- :func:`success_rate_histogram`: the per-grasp success rate (fraction of shake trials held).
- :func:`contour_data` + :func:`contour_figure`: Figure 4.1, each classifier's predicted
  P(success) over the first two principal components, unfiltered and filtered at a precision
  cutoff (0.8), abstained regions hatched grey.
- :func:`pick_grasps` + :func:`grasp_gallery_figure`: Figure 4.2, rendered grasps placed at their
  positions on that plane.
- :func:`precision_cutoff_figure`: Figure 4.3, precision against the precision cutoff, mean ± sd
  over splits, with the thesis' Table A.1 beside ours.

**What the contour plots show.** The classifiers live in the 11-D feature space (the global GP
standardises and projects onto its *own* two principal components of its training third; the LRs
use all 11 features), so a 2-D picture is a slice. The display plane is the first two principal
components of the standardised features of the whole dataset; a grid point ``(pc1, pc2)`` is
mapped back to 11-D with the PCA's inverse transform (the point of that plane, which passes
through the feature mean) and given to the classifier and to the kd-tree there. The test points
are scattered at their own projections, but their 11-D features generally lie off the plane, so a
point need not agree with the colour under it; the filtered panels mark a test point as abstained
by its own 11-D features.

Every figure is built on a :class:`matplotlib.figure.Figure` with an explicit Agg canvas (no
pyplot, no global backend state), so it works without a display.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import ConnectionPatch, Patch
from sklearn.decomposition import PCA
from sklearn.preprocessing import StandardScaler

from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.experiment import fit_split
from graspsim.learn.results import mean_std
from graspsim.report.thesis import THESIS_TABLE_A_1
from graspsim.schema import SUCCESS_THRESHOLD, held

#: Resolution of the PNGs.
DPI = 150
#: Energy unit as the axis labels write it (GraspIt!'s contact energy works in millimetres).
ENERGY_UNIT = "GraspIt! contact energy, mm-based units"
_CMAP = "RdYlBu"  # red: failure predicted, blue: success predicted
_ABSTAIN_COLOR = "0.55"
_ABSTAIN_HATCH = "///"
_CLASSIFIER_COLORS = {"global_gp": "tab:blue", "global_lr": "tab:orange", "local_lr": "tab:green"}


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, stem: str | Path) -> list[Path]:
    """Write ``stem.png`` and ``stem.pdf``; return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    for path in paths:
        fig.savefig(path, dpi=DPI)
    return paths


# -- Figure 3.3 and the success rates ------------------------------------------------------------


def energy_histogram(energy: Sequence[float], stem: str | Path,
                     thresholds: Sequence[float] = (20.0, 30.0, 40.0),
                     column: str = "energy_contact") -> list[Path]:
    """Figure 3.3: histogram of the surrogate energy, the energy thresholds as vertical lines."""
    energy = np.asarray(energy, dtype=float)
    finite = energy[np.isfinite(energy)]
    fig = _new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    if len(finite):
        n_bins = int(np.clip(1.5 * math.sqrt(len(finite)), 8, 40))
        bins = np.linspace(finite.min(), finite.max(), n_bins + 1)
        if not bins[-1] > bins[0]:
            bins = np.array([bins[0] - 0.5, bins[0] + 0.5])
        ax.hist(finite, bins=bins, color="0.45", edgecolor="white", label=f"{len(finite)} grasps")
    styles = ("--", "-", ":")
    for i, t in enumerate(thresholds):
        below = int((finite < t).sum())
        ax.axvline(t, color="tab:red", linestyle=styles[i % len(styles)], linewidth=1.6,
                   label=f"threshold {t:g}: {below} of {len(finite)} below (success)")
    ax.set_xlabel(f"{column} ({ENERGY_UNIT}; lower is better)")
    ax.set_ylabel("Grasps (count)")
    ax.set_title(f"Figure 3.3: distribution of the surrogate energy over {len(finite)} grasps")
    ax.legend(fontsize=8, loc="upper right")
    return save_figure(fig, stem)


def trials_per_grasp(success_rate: Sequence[float], max_trials: int = 50) -> int | None:
    """Smallest trial count n <= max_trials for which every rate is a multiple of 1/n."""
    rates = np.asarray(success_rate, dtype=float)
    rates = rates[np.isfinite(rates)]
    for n in range(1, max_trials + 1):
        if np.allclose(rates * n, np.round(rates * n), atol=1e-6):
            return n
    return None


def success_rate_histogram(success_rate: Sequence[float], stem: str | Path,
                           success_threshold: float = SUCCESS_THRESHOLD,
                           n_trials: int | None = None) -> list[Path]:
    """Histogram of the per-grasp success rate, one bar per possible rate k / n_trials."""
    rates = np.asarray(success_rate, dtype=float)
    rates = rates[np.isfinite(rates)]
    n = n_trials or trials_per_grasp(rates) or 10
    fig = _new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    edges = (np.arange(n + 2) - 0.5) / n
    successes = held(rates, success_threshold)
    ax.hist([rates[~successes], rates[successes]], bins=edges, stacked=True,
            color=["tab:red", "tab:blue"], edgecolor="white",
            label=[f"failure (< {success_threshold:g}): {int((~successes).sum())}",
                   f"success (>= {success_threshold:g}): {int(successes.sum())}"])
    ax.axvline(success_threshold - 0.5 / n, color="black", linestyle="--", linewidth=1.2,
               label=f"ground-truth threshold {success_threshold:g}")
    ax.set_xlim(-0.5 / n - 0.02, 1 + 0.5 / n + 0.02)
    ax.set_xlabel(f"Success rate (fraction of the valid shake trials held; {n} per grasp)")
    ax.set_ylabel("Grasps (count)")
    base = successes.mean() if len(rates) else float("nan")
    ax.set_title(f"Per-grasp success rate over {len(rates)} grasps (base rate {base:.1%})")
    ax.legend(fontsize=8, loc="upper center")
    return save_figure(fig, stem)


# -- Figure 4.1 ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ContourPanel:
    """One classifier on the display plane.

    probability : (g, g) P(success) on the grid (rows: PC 2, columns: PC 1)
    accepted : (g, g) bool, the grid point's kd-tree leaf is kept by the filter at ``cutoff``
    test_accepted : (m,) bool, the filter keeps each test point (by its 11-D features)
    n_leaves, n_accepted_leaves : leaves of the split's kd-tree, and those kept
    """

    classifier: str
    probability: np.ndarray
    accepted: np.ndarray
    test_accepted: np.ndarray
    n_leaves: int
    n_accepted_leaves: int


@dataclass(frozen=True)
class ContourData:
    """Figure 4.1's numbers: the plane, the grid, the test points and one panel per classifier.

    pc1, pc2 : (g,) grid coordinates; test_pc : (m, 2) the test third's projections;
    test_truth : (m,) bool ground truth; all_pc : (n, 2) every grasp's projection;
    explained : (2,) explained-variance ratio of the two components.
    """

    pc1: np.ndarray
    pc2: np.ndarray
    test_pc: np.ndarray
    test_truth: np.ndarray
    all_pc: np.ndarray
    explained: np.ndarray
    panels: tuple[ContourPanel, ...]
    bin_size: int
    energy_threshold: float
    cutoff: float
    split: int
    prediction_cutoff: float

    def panel(self, classifier: str) -> ContourPanel:
        for p in self.panels:
            if p.classifier == classifier:
                return p
        raise KeyError(classifier)


@dataclass(frozen=True)
class DisplayPlane:
    """The first two principal components of the standardised features."""

    scaler: StandardScaler
    pca: PCA

    @classmethod
    def fit(cls, features: np.ndarray) -> DisplayPlane:
        scaler = StandardScaler().fit(features)
        pca = PCA(n_components=2).fit(scaler.transform(features))
        return cls(scaler, pca)

    def project(self, features: np.ndarray) -> np.ndarray:
        """``(n, d)`` features -> ``(n, 2)`` PC coordinates."""
        return self.pca.transform(self.scaler.transform(features))

    def lift(self, pcs: np.ndarray) -> np.ndarray:
        """``(n, 2)`` PC coordinates -> ``(n, d)`` features on the plane through the mean."""
        return self.scaler.inverse_transform(self.pca.inverse_transform(pcs))


def _grid_axis(values: np.ndarray, n: int) -> np.ndarray:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.06 * (hi - lo) if hi > lo else 1.0
    return np.linspace(lo - pad, hi + pad, n)


def contour_data(grasps, classifiers: Sequence[str] = tuple(CLASSIFIER_LABELS), *,
                 bin_size: int = 30, energy_threshold: float = 30.0, cutoff: float = 0.8,
                 split: int = 0, config=None, grid: int = 160) -> ContourData:
    """Fit split ``split`` as the experiment does and evaluate each classifier on the plane.

    grasps : :class:`~graspsim.learn.LabelledGrasps`; config : its ExperimentConfig (seed,
    prediction cutoff, undefined-precision policy, LR and GP settings).
    """
    plane = DisplayPlane.fit(grasps.features)
    all_pc = plane.project(grasps.features)
    pc1, pc2 = _grid_axis(all_pc[:, 0], grid), _grid_axis(all_pc[:, 1], grid)
    xx, yy = np.meshgrid(pc1, pc2)
    lifted = plane.lift(np.column_stack([xx.ravel(), yy.ravel()]))
    panels = []
    fitted = None
    for name in classifiers:
        fitted = fit_split(grasps, name, bin_size=bin_size, energy_threshold=energy_threshold,
                           split=split, config=config)
        filt = fitted.precision_filter(cutoff)
        X_test, _ = fitted.part("test")
        panels.append(ContourPanel(
            classifier=name,
            probability=filt.predict_proba(lifted)[:, 1].reshape(xx.shape),
            accepted=filt.accept(lifted).reshape(xx.shape),
            test_accepted=filt.accept(X_test),
            n_leaves=int(fitted.partition.n_leaves_),
            n_accepted_leaves=int(filt.leaf_accepted_.sum()),
        ))
    if fitted is None:
        raise ValueError("contour_data needs at least one classifier")
    X_test, truth_test = fitted.part("test")
    return ContourData(
        pc1=pc1, pc2=pc2, test_pc=plane.project(X_test), test_truth=truth_test, all_pc=all_pc,
        explained=plane.pca.explained_variance_ratio_.copy(), panels=tuple(panels),
        bin_size=bin_size, energy_threshold=float(energy_threshold), cutoff=float(cutoff),
        split=split, prediction_cutoff=fitted.config.prediction_cutoff,
    )


def _pc_labels(ax, explained) -> None:
    ax.set_xlabel(f"PC 1 (dimensionless; {explained[0]:.0%} of variance)")
    ax.set_ylabel(f"PC 2 (dimensionless; {explained[1]:.0%} of variance)")


def _draw_probability(ax, data: ContourData, panel: ContourPanel):
    levels = np.linspace(0.0, 1.0, 11)
    filled = ax.contourf(data.pc1, data.pc2, panel.probability, levels=levels, cmap=_CMAP,
                         vmin=0.0, vmax=1.0)
    p = panel.probability
    if p.min() < data.prediction_cutoff < p.max():
        ax.contour(data.pc1, data.pc2, p, levels=[data.prediction_cutoff], colors="black",
                   linewidths=1.0)
    return filled


def _draw_test_points(ax, data: ContourData, accepted: np.ndarray | None = None) -> None:
    truth = data.test_truth
    keep = np.ones(len(truth), dtype=bool) if accepted is None else accepted
    for mask, alpha in ((keep, 1.0), (~keep, 0.3)):
        s = mask & truth
        f = mask & ~truth
        ax.scatter(data.test_pc[s, 0], data.test_pc[s, 1], s=16, marker="o", facecolor="white",
                   edgecolor="black", linewidth=0.7, alpha=alpha, zorder=3)
        ax.scatter(data.test_pc[f, 0], data.test_pc[f, 1], s=16, marker="x", color="black",
                   linewidth=0.9, alpha=alpha, zorder=3)


def _legend_handles(data: ContourData, filtered: bool) -> list:
    handles = [
        Line2D([], [], marker="o", linestyle="", markerfacecolor="white",
               markeredgecolor="black", label="test grasp, truth success"),
        Line2D([], [], marker="x", linestyle="", color="black", label="test grasp, truth failure"),
        Line2D([], [], color="black", linewidth=1.0,
               label=f"P(success) = {data.prediction_cutoff:g}"),
    ]
    if filtered:
        handles.append(Patch(facecolor=_ABSTAIN_COLOR, hatch=_ABSTAIN_HATCH, alpha=0.8,
                             label=f"abstained (leaf precision < {data.cutoff:g})"))
        handles.append(Line2D([], [], marker="o", linestyle="", markerfacecolor="white",
                              markeredgecolor="black", alpha=0.3, label="abstained test grasp"))
    return handles


def contour_figure(data: ContourData, stem: str | Path) -> list[Path]:
    """Figure 4.1: one row per classifier, unfiltered (left) and filtered (right)."""
    n = len(data.panels)
    fig = _new_figure(10.0, 3.7 * n + 0.8)
    axes = fig.subplots(n, 2, squeeze=False, sharex=True, sharey=True)
    filled = None
    m = len(data.test_truth)
    for row, panel in enumerate(data.panels):
        label = CLASSIFIER_LABELS.get(panel.classifier, panel.classifier)
        ax = axes[row, 0]
        filled = _draw_probability(ax, data, panel)
        _draw_test_points(ax, data)
        ax.set_title(f"{label}: no filtering\n{m} of {m} test grasps predicted", fontsize=10)
        ax = axes[row, 1]
        _draw_probability(ax, data, panel)
        abstained = ~panel.accepted
        if abstained.any():
            ax.contourf(data.pc1, data.pc2, abstained.astype(float), levels=[0.5, 1.5],
                        colors=[_ABSTAIN_COLOR], hatches=[_ABSTAIN_HATCH], alpha=0.8)
        _draw_test_points(ax, data, panel.test_accepted)
        ax.set_title(
            f"{label}: precision cutoff {data.cutoff:g}\n{int(panel.test_accepted.sum())} of {m} "
            f"test grasps predicted; kd-tree leaves kept: {panel.n_accepted_leaves} of "
            f"{panel.n_leaves}",
            fontsize=10)
        for ax in axes[row]:
            _pc_labels(ax, data.explained)
    fig.colorbar(filled, ax=axes, label="Predicted P(success) (trained on the surrogate label)",
                 shrink=0.6)
    fig.legend(handles=_legend_handles(data, True), fontsize=8, loc="outside lower center",
               ncol=3)
    fig.suptitle(
        f"Figure 4.1: predicted success over the first two principal components, split "
        f"{data.split}, binSize={data.bin_size}, energy={data.energy_threshold:g}\n"
        "(background: the classifiers on the PC plane through the feature mean; points: test "
        "grasps at their projections)", fontsize=10)
    return save_figure(fig, stem)


# -- Figure 4.2 ------------------------------------------------------------------------------------


def pick_grasps(pcs: np.ndarray, k: int = 6, groups: Sequence | None = None) -> list[int]:
    """``k`` row indices spread over the plane (farthest-point sampling, first the point nearest
    the centre), preferring rows whose ``groups`` value (e.g. object) is not picked yet."""
    pcs = np.asarray(pcs, dtype=float)
    n = len(pcs)
    k = min(k, n)
    if k == 0:
        return []
    scaled = (pcs - pcs.mean(axis=0)) / np.where(pcs.std(axis=0) > 0, pcs.std(axis=0), 1.0)
    chosen = [int(np.argmin(np.linalg.norm(scaled, axis=1)))]
    distance = np.linalg.norm(scaled - scaled[chosen[0]], axis=1)
    groups = None if groups is None else list(groups)
    while len(chosen) < k:
        score = distance.copy()
        score[chosen] = -np.inf
        if groups is not None:
            used = {groups[i] for i in chosen}
            fresh = np.array([g not in used for g in groups])
            if (fresh & np.isfinite(score)).any():
                score[~fresh] = -np.inf
        nxt = int(np.argmax(score))
        chosen.append(nxt)
        distance = np.minimum(distance, np.linalg.norm(scaled - scaled[nxt], axis=1))
    return chosen


def _rows(points: np.ndarray) -> tuple[list[int], list[int]]:
    """Which grasps go above the plot (the upper half by PC 2) and which below, each row
    ordered by PC 1, so that the arrows to the plot do not cross."""
    k = len(points)
    order = np.argsort(-points[:, 1], kind="stable")
    top = sorted(order[: (k + 1) // 2].tolist(), key=lambda i: points[i, 0])
    bottom = sorted(order[(k + 1) // 2:].tolist(), key=lambda i: points[i, 0])
    return top, bottom


def grasp_gallery_figure(data: ContourData, points: np.ndarray, images: Sequence[np.ndarray],
                         labels: Sequence[str], stem: str | Path,
                         classifier: str | None = None) -> list[Path]:
    """Figure 4.2: pictures of grasps joined by arrows to their places on a classifier's plot.

    points : (k, 2) PC coordinates of the grasps; images : k (h, w, 3) uint8 renders;
    labels : k captions; classifier : whose unfiltered contour is the background (default: the
    first panel's). The pictures sit in a row above and a row below the plot.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if not (len(points) == len(images) == len(labels)):
        raise ValueError("points, images and labels must have the same length")
    panel = data.panels[0] if classifier is None else data.panel(classifier)
    top, bottom = _rows(points)
    columns = max(len(top), len(bottom), 1)
    fig = _new_figure(10.0, 11.0)
    grid = fig.add_gridspec(3, 2 * columns, height_ratios=[1.0, 3.0, 1.0])
    ax = fig.add_subplot(grid[1, :])
    filled = _draw_probability(ax, data, panel)
    ax.scatter(data.all_pc[:, 0], data.all_pc[:, 1], s=6, color="0.2", alpha=0.35,
               label="all grasps", zorder=2)
    ax.scatter(points[:, 0], points[:, 1], s=90, marker="*", color="gold", edgecolor="black",
               linewidth=0.7, zorder=4, label="pictured grasps")
    _pc_labels(ax, data.explained)
    fig.colorbar(filled, ax=ax, label="Predicted P(success)", shrink=0.9)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    name = CLASSIFIER_LABELS.get(panel.classifier, panel.classifier)
    ax.set_title(f"{name}, no filtering, split {data.split}, binSize={data.bin_size}, "
                 f"energy={data.energy_threshold:g}", fontsize=10)
    for row, indices in ((0, top), (2, bottom)):
        span = 2 * columns // max(len(indices), 1)
        offset = (2 * columns - span * len(indices)) // 2
        for j, i in enumerate(indices):
            image_ax = fig.add_subplot(grid[row, offset + j * span: offset + (j + 1) * span])
            image_ax.imshow(np.asarray(images[i]))
            image_ax.set_xticks([])
            image_ax.set_yticks([])
            if row == 0:
                image_ax.set_title(labels[i], fontsize=7)
            else:
                image_ax.set_xlabel(labels[i], fontsize=7)
            arrow = ConnectionPatch(
                xyA=(0.5, 0.0 if row == 0 else 1.0), coordsA=image_ax.transAxes,
                xyB=tuple(points[i]), coordsB=ax.transData, arrowstyle="->",
                color="black", linewidth=0.9, zorder=6)
            fig.add_artist(arrow)
    fig.suptitle("Figure 4.2: various grasps and their location on the contour "
                 "(rendered closed grasps)", fontsize=11)
    return save_figure(fig, stem)


# -- Figure 4.3 ------------------------------------------------------------------------------------


def _cutoff_label(cutoff) -> str:
    return "no filter" if cutoff is None else f"{cutoff:g}"


def precision_cutoff_figure(result, stem: str | Path, bin_size: int | None = None,
                            energy_threshold: float | None = None,
                            thesis: bool = True) -> list[Path]:
    """Figure 4.3: mean precision ± sd over splits against the precision cutoff.

    Splits where precision is undefined (nothing predicted positive) are left out of the mean
    and sd; a cutoff where it is undefined in every split is not drawn. ``thesis`` adds Table
    A.1's means (binSize=30, energy=30) as hollow markers.
    """
    cfg = result.config
    bin_size = cfg.table_bin_size if bin_size is None else bin_size
    energy_threshold = cfg.table_energy_threshold if energy_threshold is None else energy_threshold
    cutoffs = sorted(cfg.precision_cutoffs, key=lambda k: -1.0 if k is None else k)
    x = np.arange(len(cutoffs), dtype=float)
    fig = _new_figure(7.0, 4.6)
    ax = fig.add_subplot()
    n_clf = len(cfg.classifiers)
    partial = False
    for i, name in enumerate(cfg.classifiers):
        means, stds, defined = [], [], []
        for cutoff in cutoffs:
            p = result.split_metrics(name, bin_size, energy_threshold, cutoff)["precision"]
            mean, std, undefined = mean_std(p)
            means.append(mean)
            stds.append(0.0 if math.isnan(std) else std)
            defined.append(len(p) - undefined)
        offset = (i - (n_clf - 1) / 2) * 0.12
        color = _CLASSIFIER_COLORS.get(name)
        ax.errorbar(x + offset, means, yerr=stds, marker="o", capsize=3, color=color,
                    label=f"{CLASSIFIER_LABELS[name]} (ours, mean ± sd)")
        for j, (mean, k) in enumerate(zip(means, defined, strict=True)):
            if k < cfg.n_splits and not math.isnan(mean):
                partial = True
                ax.annotate(f"{k}/{cfg.n_splits}", (x[j] + offset, mean), xytext=(3, 3),
                            textcoords="offset points", fontsize=6, color=color)
        if thesis and name in THESIS_TABLE_A_1[None]:
            tx, ty = [], []
            for j, cutoff in enumerate(cutoffs):
                row = THESIS_TABLE_A_1.get(cutoff)
                if row is not None:
                    tx.append(x[j] + offset)
                    ty.append(row[name][0])
            ax.plot(tx, ty, marker="s", markerfacecolor="none", linestyle=":", color=color,
                    label=f"{CLASSIFIER_LABELS[name]} (thesis, Table A.1)")
    ax.set_xticks(x, [_cutoff_label(k) for k in cutoffs])
    xlabel = "Precision-filtering cutoff (leaf precision needed to predict)"
    if partial:
        xlabel += ("\nk/n: splits where precision is defined (others predict nothing "
                   "positive); no point: none")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Precision on predicted test grasps, TP / (TP + FP)")
    ax.set_title(f"Figure 4.3: precision vs. filtering threshold, binSize={bin_size}, "
                 f"energy={energy_threshold:g}\n(error bars: sd over {cfg.n_splits} splits)",
                 fontsize=10)
    ax.grid(alpha=0.3)
    fig.legend(fontsize=7, loc="outside lower center", ncol=2 if thesis else 3)
    return save_figure(fig, stem)
