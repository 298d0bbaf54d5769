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
_STYLE = {"none": ("k", "x"), "thesis": ("tab:orange", "o"),
          "thesis_abstain": ("tab:green", "^"), "guaranteed": ("tab:blue", "s")}


def trust_section(grasps, config, folder: Path) -> dict:
    """Records at every target and the risk-coverage figure in ``folder``:
    ``{"records": [...], "figure": [png, pdf], "delta": DELTA, "table_target": 0.9}``."""
    from graspsim.learn.trust import trust_records

    records = trust_records(
        grasps, surrogate=grasps.surrogate_column, threshold=config.table_energy_threshold,
        targets=TARGETS, delta=DELTA, n_splits=config.n_splits, seed=config.seed,
        bin_size=config.table_bin_size, classifiers=config.classifiers,
        success_threshold=config.success_threshold)
    return {"records": records, "figure": risk_coverage_figure(records, folder / "trust"),
            "delta": DELTA, "table_target": TABLE_TARGET}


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
        "Clopper-Pearson bounds; `graspsim trust`). The violation rate counts the splits that "
        "accepted something; violations per split count every split (one that accepts nothing "
        "promises nothing), the guarantee's measure. A test third's precision is itself a sample "
        "(its error in the last-but-one column), so a region whose true precision equals the "
        "target falls below it in about half the splits.", "",
    ]
    lines += trust_table(rows, surrogate=False)
    png = section["figure"][0]
    pdf = png.with_suffix(".pdf").name
    lines += ["", f"![Risk-coverage](figures/{png.name})", "",
              "Each method's realized precision against its coverage as the target runs over "
              f"{', '.join(f'{x:g}' for x in TARGETS)}. ([PDF](figures/{pdf}))", ""]
    return lines


def trust_table(records: list[dict], surrogate: bool = True) -> list[str]:
    """Markdown table lines of trust records (``graspsim trust``'s output and the report's)."""
    def f(x, d=3):
        return "—" if x is None else f"{x:.{d}f}"

    first = ["Surrogate"] if surrogate else []
    lines = ["| " + " | ".join([*first, "Classifier", "Method", "Coverage", "Precision",
                                 "Violation rate (± s.e.)", "Violations per split",
                                 "Test precision s.e.", "Empty splits"]) + " |",
             "|" + ":---|" * (len(first) + 2) + "---:|" * 6]
    for r in records:
        cells = [r["surrogate"]] if surrogate else []
        cells += [r["classifier"], r["method"], f(r["coverage"]), f(r["precision"]),
                  f"{f(r['violation_rate'], 2)} ± {f(r['violation_rate_se'], 2)}",
                  f(r["violations_per_split"], 2), f(r["test_precision_se"]),
                  f"{r['empty_splits']} / {r['n_splits']}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines
