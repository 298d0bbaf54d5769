"""The reproduction's trust section: the thesis filter's promised against delivered precision,
beside the guaranteed filter (:mod:`graspsim.learn.trust`), and a risk-coverage figure.

At the thesis' table setting (bin size, energy threshold) and the experiment's splits, every
classifier is filtered at the targets :data:`TARGETS` with ``delta`` :data:`DELTA`; the figure
plots each method's realized precision against its coverage as the target varies.
"""

from __future__ import annotations

from pathlib import Path

from graspsim.report.figures import _new_figure, save_figure

#: Precision targets of the risk-coverage sweep; the report's table is at 0.9.
TARGETS = (0.8, 0.85, 0.9, 0.95)
TABLE_TARGET = 0.9
DELTA = 0.1
#: Where to test next: budgets of the replayed test planner (graspsim.learn.active), its
#: classifier and repeats (held-out thirds).
ACTIVE_BUDGETS = (50, 100, 150, 200, 250)
ACTIVE_CLASSIFIER = "local_lr"
ACTIVE_REPEATS = 50
ACTIVE_STRATEGIES = ("active", "random", "random_positive")
_ACTIVE_STYLE = {"active": ("tab:blue", "s"), "random": ("k", "x"),
                 "random_positive": ("tab:orange", "o")}
#: Every documented surrogate (graspsim.learn.surrogates) compared at TABLE_TARGET with one
#: classifier on the same splits.
COMPARED_CLASSIFIER = "global_lr"
COMPARED_METHODS = ("thesis", "guaranteed", "ltt")
_STYLE = {"none": ("k", "x"), "thesis": ("tab:orange", "o"),
          "thesis_abstain": ("tab:green", "^"), "guaranteed": ("tab:blue", "s"),
          "ltt": ("tab:purple", "D")}


def trust_section(grasps, config, folder: Path, table=None) -> dict:
    """Records at every target and the risk-coverage figure in ``folder``:
    ``{"records": [...], "figure": [png, pdf], "delta": DELTA, "table_target": 0.9,
    "active": ..., "surrogates": [...]}`` (the surrogate comparison only with the dataset's
    ``table``, the rows ``grasps`` came from)."""
    from graspsim.learn.trust import trust_records

    records = trust_records(
        grasps, surrogate=grasps.surrogate_column, threshold=config.table_energy_threshold,
        targets=TARGETS, delta=DELTA, n_splits=config.n_splits, seed=config.seed,
        bin_size=config.table_bin_size, classifiers=config.classifiers,
        success_threshold=config.success_threshold)
    surrogates, surrogate_figure = ([], None) if table is None else \
        surrogate_comparison(table, config, folder)
    return {"records": records, "figure": risk_coverage_figure(records, folder / "trust"),
            "delta": DELTA, "table_target": TABLE_TARGET,
            "active": active_section(grasps, config, folder),
            "surrogates": surrogates, "surrogate_figure": surrogate_figure}


def surrogate_comparison(table, config, folder: Path | None = None):
    """Every documented surrogate's records at :data:`TABLE_TARGET` (:data:`COMPARED_METHODS`,
    :data:`COMPARED_CLASSIFIER`), each with its own direction and threshold and the default
    features less itself, on the experiment's splits of the same rows; a surrogate the dataset
    does not hold for every row (``nominal_held`` without ``[shake] nominal_trial``) is left
    out. Returns ``(records, figure)``: with ``folder``, the map of where the guaranteed filter
    trusts each surrogate (:func:`surrogate_map_figure`), else None."""
    from graspsim.learn.dataset import NOMINAL_COLUMN, grasps_from_columns
    from graspsim.learn.surrogates import SURROGATES, default_features
    from graspsim.learn.trust import trust_records

    records, maps = [], {}
    for column, definition in SURROGATES.items():
        if column == NOMINAL_COLUMN and (column not in table.column_names
                                         or table.column(column).null_count):
            continue  # a dataset made without [shake] nominal_trial (the report says so)
        grasps = grasps_from_columns(table, features=default_features(None, column),
                                     surrogate=column, source="dataset")
        acceptance: dict = {}
        records += [r for r in trust_records(
            grasps, surrogate=column, threshold=definition.threshold,
            higher_is_success=definition.higher_is_success, targets=(TABLE_TARGET,),
            delta=DELTA, n_splits=config.n_splits, seed=config.seed,
            bin_size=config.table_bin_size, classifiers=(COMPARED_CLASSIFIER,),
            success_threshold=config.success_threshold, acceptance=acceptance)
            if r["method"] in COMPARED_METHODS]
        maps[column] = acceptance.get(("guaranteed", COMPARED_CLASSIFIER, TABLE_TARGET))
    figure = None if folder is None else surrogate_map_figure(
        table, maps, config.success_threshold, folder / "surrogate_maps")
    return records, figure


def surrogate_map_figure(table, maps: dict, success_threshold: float, stem: Path) -> list[Path]:
    """Figure 4.1's plane (the first two principal components of the eleven metrics), one panel
    per surrogate: every grasp coloured by the share of the splits that had it as a test point
    in which the guaranteed filter accepted it (where that surrogate is trusted at
    :data:`TABLE_TARGET`); ground-truth failures drawn as crosses."""
    import numpy as np
    import pyarrow.compute as pc

    from graspsim.report.figures import DisplayPlane
    from graspsim.schema import METRIC_NAMES, TRUTH_COLUMN, held

    def column(name):
        return pc.cast(table.column(name), "float64").to_numpy(zero_copy_only=False)

    features = np.column_stack([column(name) for name in METRIC_NAMES])
    pcs = DisplayPlane.fit(features).project(features)
    truth = held(column(TRUTH_COLUMN), success_threshold)
    names = list(maps)
    shares = {}  # NaN where a grasp was never a test point, or the surrogate never fitted
    for name in names:
        accepted, tested = maps[name] if maps[name] is not None else (
            np.zeros(len(pcs)), np.zeros(len(pcs)))
        shares[name] = np.divide(accepted, tested, out=np.full(len(pcs), np.nan),
                                 where=tested > 0)
    top = max([0.05, *(float(np.nanmax(v)) for v in shares.values() if np.isfinite(v).any())])
    cols = min(4, len(names))
    rows = -(-len(names) // cols)
    fig = _new_figure(3.2 * cols, 3.0 * rows)
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1)
        share = shares[name]
        known = np.isfinite(share)
        ax.scatter(pcs[~known, 0], pcs[~known, 1], c="lightgrey", s=6, marker=".")
        for mask, marker in ((truth & known, "o"), (~truth & known, "x")):
            points = ax.scatter(pcs[mask, 0], pcs[mask, 1], c=share[mask], cmap="viridis",
                                vmin=0.0, vmax=top, s=10, marker=marker, linewidths=0.8)
        ax.set_title(f"{name}: {np.nanmean(share):.0%} trusted" if known.any()
                     else f"{name}: not fitted", fontsize=8)
        ax.tick_params(labelsize=6)
        if k % cols == 0:
            ax.set_ylabel("PC 2", fontsize=7)
        ax.set_xlabel("PC 1", fontsize=7)
    fig.colorbar(points, ax=fig.axes, shrink=0.8,
                 label=f"share of test splits accepted (guaranteed filter; scale to {top:.0%}; "
                 "grey: never a test point)")
    fig.suptitle(f"Where each surrogate is trusted at precision {TABLE_TARGET:g} "
                 f"({COMPARED_CLASSIFIER}; o: ground-truth success, x: failure)", fontsize=9)
    return save_figure(fig, stem)


def active_section(grasps, config, folder: Path) -> dict:
    """The test planner replayed on the dataset at :data:`ACTIVE_BUDGETS` (target 0.9, delta
    0.1, the table's bin size and energy threshold): records, coverage ratios, and the figure of
    certified coverage against tests spent."""
    from graspsim.learn.active_replay import coverage_ratio, replay_records

    budgets = tuple(b for b in ACTIVE_BUDGETS if b < 2 * grasps.n_rows // 3) or (
        max(1, grasps.n_rows // 3),)
    records = replay_records(
        grasps, surrogate=grasps.surrogate_column, threshold=config.table_energy_threshold,
        target=TABLE_TARGET, delta=DELTA, classifier=ACTIVE_CLASSIFIER, budgets=budgets,
        repeats=ACTIVE_REPEATS, seed=config.seed, bin_size=config.table_bin_size,
        strategies=ACTIVE_STRATEGIES, success_threshold=config.success_threshold)
    ratios = [coverage_ratio(records, b, "active", other, seed=config.seed)
              for other in ACTIVE_STRATEGIES[1:] for b in budgets]
    return {"records": records, "ratios": ratios, "classifier": ACTIVE_CLASSIFIER,
            "repeats": ACTIVE_REPEATS, "figure": active_figure(records, folder / "active")}


def active_figure(records: list[dict], stem: Path) -> list[Path]:
    """Certified coverage of held-out grasps against the tests spent, one line per strategy
    (bars: the standard error of the mean over repeats)."""
    import numpy as np

    fig = _new_figure(5.0, 3.6)
    ax = fig.add_subplot(1, 1, 1)
    for strategy, (colour, marker) in _ACTIVE_STYLE.items():
        rows = sorted((r for r in records if r["strategy"] == strategy),
                      key=lambda r: r["budget"])
        if not rows:
            continue
        se = [np.std(r["coverage_by_repeat"], ddof=1) / np.sqrt(len(r["coverage_by_repeat"]))
              if len(r["coverage_by_repeat"]) > 1 else 0.0 for r in rows]
        ax.errorbar([r["budget"] for r in rows], [r["coverage"] for r in rows], yerr=se,
                    color=colour, marker=marker, capsize=2, label=strategy)
    ax.set_xlabel("ground-truth tests budgeted")
    ax.set_ylabel("certified coverage (held-out share)")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"Coverage certified at precision {TABLE_TARGET:g} (delta {DELTA:g})",
                 fontsize=9)
    return save_figure(fig, stem)


def risk_coverage_figure(records: list[dict], stem: Path) -> list[Path]:
    """Realized precision against coverage per classifier, one line per method over targets."""
    classifiers = list(dict.fromkeys(r["classifier"] for r in records))
    fig = _new_figure(4.0 * len(classifiers), 3.6)
    for k, name in enumerate(classifiers):
        ax = fig.add_subplot(1, len(classifiers), k + 1)
        for method, (colour, marker) in _STYLE.items():
            rows = sorted((r for r in records if r["classifier"] == name
                           and r["method"] == method and r["precision"] is not None),
                          key=lambda r: r["target"])
            if method == "none":
                rows = rows[:1]
            ax.plot([r["coverage"] for r in rows], [r["precision"] for r in rows],
                    color=colour, marker=marker, label=method)
            if method != "none":
                for r in rows:
                    ax.annotate(f"{r['target']:g}", (r["coverage"], r["precision"]),
                                fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_title(name)
        ax.set_xlabel("coverage (share of test points accepted)")
        if k == 0:
            ax.set_ylabel("realized test precision")
        ax.set_xlim(0.0, 1.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("Risk-coverage: precision and coverage as the target varies (labels: target)")
    return save_figure(fig, stem)


def trust_markdown(section: dict | None) -> list[str]:
    """The report's lines for the section (nothing when it was not run)."""
    if not section:
        return []
    t = section["table_target"]
    rows = [r for r in section["records"] if r["target"] == t]

    lines = [
        "## Trust: promised against delivered precision", "",
        f"The thesis' filter at cutoff {t:g} promises precision {t:g} where it predicts; what it "
        f"delivers on the test thirds, beside the guaranteed filter (precision >= {t:g} with "
        f"probability >= {1 - section['delta']:g}: pooled kd-tree leaves, fixed-sequence "
        "Clopper-Pearson bounds; `graspsim trust`) and MAPIE's Learn-then-Test on the "
        "classifier's confidence (`ltt`: the lowest certified probability threshold, the same "
        "guarantee, Bonferroni-Holm over a grid from 0.5 to 0.99). The violation rate counts "
        "the splits that accepted something; violations per split count every split (one that "
        "accepts nothing promises nothing), the guarantee's measure. A test third's precision "
        "is itself a sample (its error in the last-but-one column), so a region whose true "
        "precision equals the target falls below it in about half the splits. The ideal "
        "coverage (guaranteed methods) is what the calibration third's size allows: the "
        "thesis filter's region, had it been known in advance and tested once on the whole "
        "calibration third, certified with the Clopper-Pearson bound's chance, times its "
        "coverage; a guaranteed method near it is limited by the data, not by its design.", "",
    ]
    lines += trust_table(rows, surrogate=False)
    png = section["figure"][0]
    pdf = png.with_suffix(".pdf").name
    lines += ["", f"![Risk-coverage](figures/{png.name})", "",
              "Each method's realized precision against its coverage as the target runs over "
              f"{', '.join(f'{x:g}' for x in TARGETS)}. ([PDF](figures/{pdf}))", ""]
    return lines + surrogates_markdown(section) + active_markdown(section.get("active"))


def surrogates_markdown(section: dict) -> list[str]:
    """The report's lines comparing every surrogate (nothing when it was not run)."""
    rows = section.get("surrogates") or []
    if not rows:
        return []
    lines = ["### Every surrogate compared", "",
             f"Each documented surrogate label (`graspsim.learn.surrogates`: its own direction "
             f"and threshold, never fitted to the ground truth; `graspsim trust --surrogate`) "
             f"trusted at precision {section['table_target']:g}, {COMPARED_CLASSIFIER} on the "
             "same splits; the features are the eleven metrics less the surrogate itself.", ""]
    lines += trust_table(rows) + [""]
    if not any(r["surrogate"] == "nominal_held" for r in rows):
        lines += ["The simulated surrogate `nominal_held` is left out: this dataset was made "
                  "without `[shake] nominal_trial`.", ""]
    figure = section.get("surrogate_figure")
    if figure:
        lines += [f"![Where each surrogate is trusted](figures/{figure[0].name})", "",
                  "The plane of Figure 4.1, one panel per surrogate: each grasp coloured by the "
                  "share of the splits (with it in the test third) in which the guaranteed filter "
                  "accepted it. ([PDF](figures/" + figure[0].with_suffix(".pdf").name + "))", ""]
    return lines


def active_markdown(active: dict | None) -> list[str]:
    """The report's lines for the test planner's replay (nothing when it was not run)."""
    if not active:
        return []
    png = active["figure"][0]
    lines = ["### Where to test next", "",
             f"The test planner (`graspsim active`, {active['classifier']}, "
             f"{active['repeats']} held-out thirds): a budget of shake-tested grasps is spent on "
             "the other two thirds, half to rank the kd-tree leaves (active: where a leaf's "
             "membership of the region is most uncertain; the ranking adds a logistic-"
             "regression prior on the features), half drawn at random inside the region to "
             "certify it; random choice and random choice among the predicted successes run "
             "with the same budget, ranking and certification. Coverage is the "
             "held-out share accepted; precision is measured on the held-out grasps.", ""]
    lines += active_table(active["records"], active["ratios"])
    lines += ["", f"![Coverage against tests spent](figures/{png.name})", "",
              "Certified coverage against the tests budgeted (bars: standard error over "
              f"repeats). ([PDF](figures/{png.with_suffix('.pdf').name}))", ""]
    return lines


def trust_table(records: list[dict], surrogate: bool = True) -> list[str]:
    """Markdown table lines of trust records (``graspsim trust``'s output and the report's)."""
    def f(x, d=3):
        return "—" if x is None else f"{x:.{d}f}"

    first = ["Surrogate"] if surrogate else []
    lines = ["| " + " | ".join([*first, "Classifier", "Method", "Coverage", "Precision",
                                 "Violation rate (± s.e.)", "Violations per split",
                                 "Test precision s.e.", "Empty splits", "Ideal coverage"])
             + " |",
             "|" + ":---|" * (len(first) + 2) + "---:|" * 7]
    for r in records:
        cells = [r["surrogate"]] if surrogate else []
        cells += [r["classifier"], r["method"], f(r["coverage"]), f(r["precision"]),
                  f"{f(r['violation_rate'], 2)} ± {f(r['violation_rate_se'], 2)}",
                  f(r["violations_per_split"], 2), f(r["test_precision_se"]),
                  f"{r['empty_splits']} / {r['n_splits']}", f(r.get("ideal_coverage"))]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def active_table(records: list[dict], ratios: list[dict]) -> list[str]:
    """Markdown lines: one row per (strategy, budget), then the coverage ratios."""
    def num(value, digits=3):
        return "-" if value is None else f"{value:.{digits}f}"

    lines = ["| strategy | budget | spent | coverage | precision | violation rate (se) | "
             "violations per repeat | held-out precision se | empty |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in records:
        lines.append(f"| {r['strategy']} | {r['budget']} | {num(r['spent'], 1)} | "
                     f"{num(r['coverage'])} | {num(r['precision'])} | "
                     f"{num(r['violation_rate'], 2)} ({num(r['violation_rate_se'], 2)}) | "
                     f"{num(r['violations_per_split'], 2)} | {num(r['test_precision_se'])} | "
                     f"{r['empty_splits']}/"
                     f"{r['n_splits']} |")
    if ratios:
        lines += ["", "| budget | coverage ratio | 5-95% (paired bootstrap over repeats) |",
                  "|---:|---:|---|"]
        for q in ratios:
            lines.append(f"| {q['budget']} | {num(q['ratio'], 2)} ({q['numerator']} / "
                         f"{q['denominator']}) | {num(q['ratio_p05'], 2)}-"
                         f"{num(q['ratio_p95'], 2)} |")
    return lines
