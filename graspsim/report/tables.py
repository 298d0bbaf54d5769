"""The thesis' result tables from an experiment, ours alone and beside the thesis', and the one
writer of tables (Markdown, CSV and JSON).

- Table 4.1: number of predicted test points per precision threshold (rows: No filtering, 0.5 ...
  0.9) and classifier (columns: Global GP, Global LR, Local LR), at one bin size and energy
  threshold (the thesis': binSize=30, energy=30).
- Table A.1: "precision / recall" at the prediction cutoff 0.5, same layout.
- The prediction-cutoff sweep: true-positive rate at given false-positive rates, same rows.
- Tables 4.1 and A.1 beside the thesis' numbers (:mod:`graspsim.report.thesis`):
  :func:`comparison_4_1`, :func:`comparison_a_1`.

:func:`write_tables` writes tables as ``NAME.md``, ``NAME.csv`` and ``NAME.json``;
:func:`write_report` (``graspsim evaluate --out``) writes the three thesis tables with every summary
record and the run's provenance into a folder: into a temporary folder first, moved into place
only when everything is written.
"""

from __future__ import annotations

import csv
import io
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError
from graspsim.jsonfile import json_ready, json_text
from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.results import ExperimentResult
from graspsim.report import thesis as T


class OutputDirError(GraspsimError, ValueError):
    """An output folder that cannot be written."""


@dataclass(frozen=True)
class ThesisTable:
    """One table: Markdown cells for reading, numeric rows for machines.

    Attributes
    ----------
    name : str
        File stem (``table_4_1``).
    caption : str
    header : tuple of str
        Markdown column headings; the first is the row heading.
    markdown_rows : tuple of tuples of str
    rows : tuple of dict
        One per Markdown row: ``precision_threshold`` (None: no filtering) and numeric columns
        (NaN where undefined).
    settings : dict
        ``bin_size`` and ``energy_threshold`` of the table.
    notes : tuple of str
    """

    name: str
    caption: str
    header: tuple[str, ...]
    markdown_rows: tuple[tuple[str, ...], ...]
    rows: tuple[dict, ...]
    settings: dict
    notes: tuple[str, ...] = ()

    def to_markdown(self) -> str:
        lines = [
            "| " + " | ".join(self.header) + " |",
            "|" + "|".join([":---"] + ["---:"] * (len(self.header) - 1)) + "|",
        ]
        lines += ["| " + " | ".join(row) + " |" for row in self.markdown_rows]
        lines += ["", f"{self.caption}"]
        lines += [f"- {note}" for note in self.notes]
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        return records_csv(list(self.rows))

    def to_json(self) -> dict:
        return json_ready(
            {
                "name": self.name,
                "caption": self.caption,
                "settings": self.settings,
                "header": list(self.header),
                "rows": list(self.rows),
                "notes": list(self.notes),
            }
        )



def _csv_value(value):
    if value is None:
        return "none"
    if isinstance(value, float) and math.isnan(value):
        return ""
    return value


def _fmt(value: float, digits: int) -> str:
    return "—" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _at_setting(record: dict, bin_size, energy_threshold) -> bool:
    return (
        record["bin_size"] == bin_size
        and abs(record["energy_threshold"] - energy_threshold) < 1e-9
    )


def _records_at(result: ExperimentResult, bin_size, energy_threshold) -> dict:
    """Summary records of one (bin size, threshold), keyed by (cutoff, classifier)."""
    cfg = result.config
    result.index(cfg.classifiers[0], bin_size, energy_threshold, cfg.precision_cutoffs[0])
    return {
        (record["cutoff"], record["classifier"]): record
        for record in result.summary()
        if _at_setting(record, bin_size, energy_threshold)
    }


def _row_label(cutoff, prefix: str) -> str:
    return "No filtering" if cutoff is None else f"{prefix}{cutoff:g}"


def _per_cutoff(result: ExperimentResult, bin_size, energy_threshold, cells, *, name: str,
                caption: str, header: tuple[str, ...], label_prefix: str = "",
                notes: list | None = None, cutoffs=None) -> ThesisTable:
    """A table of one row per precision cutoff (``cutoffs``, default the config's, in order).
    ``cells(cutoff, label)`` -> the row's Markdown cells after its label and its numeric fields
    after ``precision_threshold``."""
    markdown_rows, rows = [], []
    for cutoff in result.config.precision_cutoffs if cutoffs is None else cutoffs:
        label = _row_label(cutoff, label_prefix)
        markdown, fields = cells(cutoff, label)
        markdown_rows.append((label, *markdown))
        rows.append({"precision_threshold": cutoff, **fields})
    return ThesisTable(name=name, caption=caption, header=header,
                       markdown_rows=tuple(markdown_rows), rows=tuple(rows),
                       settings={"bin_size": bin_size, "energy_threshold": energy_threshold},
                       notes=tuple(notes or ()))


def _labels(classifiers) -> tuple[str, ...]:
    return tuple(CLASSIFIER_LABELS[c] for c in classifiers)


def predicted_points_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """Table 4.1: mean number of test points predicted (not abstained) over splits."""
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)
    records = _records_at(result, bin_size, energy_threshold)
    classifiers = result.config.classifiers

    def cells(cutoff, label):
        markdown, fields = [], {}
        for c in classifiers:
            r = records[(cutoff, c)]
            markdown.append(_fmt(r["predicted_mean"], 2))
            fields[f"{c}_predicted_mean"] = r["predicted_mean"]
            fields[f"{c}_predicted_std"] = r["predicted_std"]
        return markdown, fields

    return _per_cutoff(
        result, bin_size, energy_threshold, cells, name="table_4_1",
        caption=(f"Table 4.1: Number of overall prediction points (mean over "
                 f"{result.config.n_splits} splits). binSize={bin_size:g}, "
                 f"energy={energy_threshold:g}."),
        header=("Precision threshold", *_labels(classifiers)))


def precision_recall_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """Table A.1: mean precision / recall on the accepted test points at the prediction cutoff."""
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)
    records = _records_at(result, bin_size, energy_threshold)
    cfg = result.config
    notes = []

    def cells(cutoff, label):
        markdown, fields = [], {}
        for c in cfg.classifiers:
            r = records[(cutoff, c)]
            markdown.append(f"{_fmt(r['precision_mean'], 4)} / {_fmt(r['recall_mean'], 4)}")
            for key in ("precision_mean", "precision_std", "recall_mean", "recall_std",
                        "undefined_splits", "recall_undefined_splits"):
                fields[f"{c}_{key}"] = r[key]
            if r["undefined_splits"]:
                notes.append(
                    f"{CLASSIFIER_LABELS[c]}, {label}: precision undefined (nothing predicted "
                    f"positive) in {r['undefined_splits']} of {r['n_splits']} splits, left out "
                    "of the mean.")
        return markdown, fields

    return _per_cutoff(
        result, bin_size, energy_threshold, cells, name="table_a_1", label_prefix="Conf=",
        caption=(f"Table A.1: Precision and recall at the conventional prediction cutoff of "
                 f"{cfg.prediction_cutoff:g} (mean over splits). binSize={bin_size:g}, "
                 f"energy={energy_threshold:g}. Undefined-precision leaves: "
                 f"{cfg.undefined_precision}."),
        header=("", *_labels(cfg.classifiers)), notes=notes)


def tpr_at_fpr_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """The prediction-cutoff sweep: mean TPR at each FPR level, per precision threshold."""
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)
    cfg = result.config
    result.index(cfg.classifiers[0], bin_size, energy_threshold, cfg.precision_cutoffs[0])
    records = {
        (record["cutoff"], record["classifier"], record["fpr_level"]): record
        for record in result.tpr_summary()
        if _at_setting(record, bin_size, energy_threshold)
    }
    levels = cfg.fpr_levels

    def cells(cutoff, label):
        markdown, fields = [], {}
        for c in cfg.classifiers:
            for f in levels:
                r = records[(cutoff, c, f)]
                markdown.append(f"{_fmt(r['tpr_mean'], 3)} ± {_fmt(r['tpr_std'], 3)}")
                fields[f"{c}_tpr_mean_fpr_{f:g}"] = r["tpr_mean"]
                fields[f"{c}_tpr_std_fpr_{f:g}"] = r["tpr_std"]
                fields[f"{c}_undefined_splits_fpr_{f:g}"] = r["undefined_splits"]
        return markdown, fields

    return _per_cutoff(
        result, bin_size, energy_threshold, cells, name="tpr_at_fpr",
        caption=("True-positive rate at a given false-positive rate, sweeping the prediction "
                 f"cutoff on the accepted test points (mean ± sd over splits). "
                 f"binSize={bin_size:g}, energy={energy_threshold:g}."),
        header=("Precision threshold", *(f"{CLASSIFIER_LABELS[c]} FPR≤{f:g}"
                                         for c in cfg.classifiers for f in levels)))


def thesis_tables(result: ExperimentResult, bin_size=None, energy_threshold=None) -> list:
    """Table 4.1, Table A.1 and the TPR-at-FPR table of one setting."""
    return [
        predicted_points_table(result, bin_size, energy_threshold),
        precision_recall_table(result, bin_size, energy_threshold),
        tpr_at_fpr_table(result, bin_size, energy_threshold),
    ]


def table_files(tables) -> dict[str, str]:
    """Each table as ``NAME.md``, ``NAME.csv`` and ``NAME.json``: file name -> text."""
    files: dict[str, str] = {}
    for table in tables:
        files[f"{table.name}.md"] = table.to_markdown()
        files[f"{table.name}.csv"] = table.to_csv()
        files[f"{table.name}.json"] = json_text(table.to_json())
    return files


def write_tables(folder: str | Path, tables) -> list[Path]:
    """Write :func:`table_files` of ``tables`` into ``folder`` (created); returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in table_files(tables).items():
        (folder / name).write_text(text, encoding="utf-8")
        paths.append(folder / name)
    return paths


def records_csv(records: list[dict]) -> str:
    """Records (dicts of the same keys) as CSV: None as ``none``, NaN as an empty cell."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(records[0]), lineterminator="\n")
    writer.writeheader()
    for record in records:
        writer.writerow({k: _csv_value(v) for k, v in record.items()})
    return buffer.getvalue()


def report_files(result: ExperimentResult) -> dict[str, str]:
    """Every output file of :func:`write_report`: file name -> text."""
    tables = thesis_tables(result)
    files = table_files(tables)
    summary = result.summary()
    files["results.json"] = json_text({"results": summary})
    files["results.csv"] = records_csv(summary)
    sweep = result.tpr_summary()
    files["tpr_at_fpr_records.json"] = json_text({"tpr_at_fpr": sweep})
    files["tpr_at_fpr_records.csv"] = records_csv(sweep)
    files["run.json"] = json_text(result.provenance())
    files["report.md"] = (
        f"# Precision-filtered prediction: {result.source}\n\n"
        f"{result.n_rows} grasps, {result.config.n_splits} splits into thirds.\n\n"
        + "\n".join(table.to_markdown() for table in tables)
    )
    return files


def check_output_dir(out_dir: str | Path) -> Path:
    """Refuse an output path that is an existing file (before any work is done)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputDirError(f"--out {out_dir} is a file; give a folder path")
    return out_dir


def write_report(result: ExperimentResult, out_dir: str | Path) -> list[Path]:
    """Write every table and record into ``out_dir``; returns the paths written.

    The files are written into a temporary folder beside ``out_dir`` and moved in only when all
    are written, so a failure leaves nothing half-written. Files of the same names already in
    ``out_dir`` are replaced; other files there are left alone.
    """
    out_dir = check_output_dir(out_dir)
    files = report_files(result)
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    except OSError as exc:
        raise OutputDirError(f"cannot write into {out_dir.parent}: {exc.strerror or exc}") from None
    try:
        for name, text in files.items():
            (staging / name).write_text(text, encoding="utf-8")
        if not out_dir.exists():
            os.replace(staging, out_dir)
        else:
            for name in files:
                os.replace(staging / name, out_dir / name)
            staging.rmdir()
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise OutputDirError(f"cannot write {out_dir}: {exc.strerror or exc}") from None
    return [out_dir / name for name in files]


# -- ours beside the thesis' -----------------------------------------------------------------------


def _thesis_setting() -> str:
    return (f"thesis: binSize={T.THESIS_BIN_SIZE}, energy={T.THESIS_ENERGY_THRESHOLD:g}, "
            f"{T.THESIS_N_SPLITS} splits of {T.THESIS_N_GRASPS}.")


def _beside_header(first: str, classifiers) -> tuple[str, ...]:
    header = [first]
    for c in classifiers:
        header += [f"{CLASSIFIER_LABELS[c]} ours", f"{CLASSIFIER_LABELS[c]} thesis"]
    return tuple(header)


def _nan(value) -> float:
    return float("nan") if value is None else float(value)


def comparison_4_1(result: ExperimentResult, bin_size: int | None = None,
                   energy_threshold: float | None = None) -> ThesisTable:
    """Table 4.1, ours beside the thesis': mean predicted test points and their share of the
    test third (the thesis' test third is 172 of 522 grasps), named ``table_4_1_vs_thesis``."""
    numbers = T.result_numbers(result, bin_size, energy_threshold)
    cfg = result.config
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)
    n_test = float(np.mean([result.split_metrics(cfg.classifiers[0], bin_size, energy_threshold,
                                                 None)["predicted"]]))
    thesis_test = T.THESIS_TABLE_4_1[None]["global_gp"]

    def cells(cutoff, label):
        markdown, fields = [], {}
        theirs = T.THESIS_TABLE_4_1.get(cutoff, {})
        for c in cfg.classifiers:
            ours = numbers.predicted[cutoff][c]
            thesis = _nan(theirs.get(c))
            markdown.append(f"{_fmt(ours, 2)} ({ours / n_test:.0%})" if n_test
                            else _fmt(ours, 2))
            markdown.append(f"{_fmt(thesis, 2)} ({thesis / thesis_test:.0%})"
                            if math.isfinite(thesis) else "—")
            fields[f"{c}_ours"] = ours
            fields[f"{c}_ours_fraction"] = ours / n_test if n_test else float("nan")
            fields[f"{c}_thesis"] = thesis
            fields[f"{c}_thesis_fraction"] = (thesis / thesis_test if math.isfinite(thesis)
                                              else float("nan"))
        return markdown, fields

    return _per_cutoff(
        result, bin_size, energy_threshold, cells, name="table_4_1_vs_thesis",
        cutoffs=numbers.cutoffs,
        caption=(f"Table 4.1, ours beside the thesis': mean number of predicted test points "
                 f"(share of the test third: ours {n_test:.0f}, thesis {thesis_test:.0f}). "
                 f"Ours: binSize={bin_size:g}, energy={energy_threshold:g}, {cfg.n_splits} "
                 f"splits of {result.n_rows} grasps; {_thesis_setting()}"),
        header=_beside_header("Precision threshold", cfg.classifiers))


def comparison_a_1(result: ExperimentResult, bin_size: int | None = None,
                   energy_threshold: float | None = None) -> ThesisTable:
    """Table A.1, ours beside the thesis': mean precision / recall at the prediction cutoff,
    named ``table_a_1_vs_thesis``."""
    cfg = result.config
    bin_size, energy_threshold = result.table_setting(bin_size, energy_threshold)

    def cells(cutoff, label):
        markdown, fields = [], {}
        theirs = T.THESIS_TABLE_A_1.get(cutoff, {})
        for c in cfg.classifiers:
            m = result.split_metrics(c, bin_size, energy_threshold, cutoff)
            p = np.asarray(m["precision"], dtype=float)
            r = np.asarray(m["recall"], dtype=float)
            precision = float(np.nanmean(p)) if np.isfinite(p).any() else float("nan")
            recall = float(np.nanmean(r)) if np.isfinite(r).any() else float("nan")
            tp, tr = theirs.get(c, (None, None))
            markdown.append(f"{_fmt(precision, 4)} / {_fmt(recall, 4)}")
            markdown.append(f"{_fmt(_nan(tp), 4)} / {_fmt(_nan(tr), 4)}" if tp is not None
                            else "—")
            fields.update({f"{c}_precision_ours": precision, f"{c}_recall_ours": recall,
                           f"{c}_precision_thesis": _nan(tp), f"{c}_recall_thesis": _nan(tr),
                           f"{c}_precision_undefined_splits": int((~np.isfinite(p)).sum())})
        return markdown, fields

    return _per_cutoff(
        result, bin_size, energy_threshold, cells, name="table_a_1_vs_thesis",
        label_prefix="Conf=", cutoffs=T.sorted_cutoffs(cfg.precision_cutoffs),
        caption=(f"Table A.1, ours beside the thesis': precision / recall at the prediction "
                 f"cutoff {cfg.prediction_cutoff:g} (mean over the splits where defined). "
                 f"Ours: binSize={bin_size:g}, energy={energy_threshold:g}, {cfg.n_splits} "
                 f"splits of {result.n_rows} grasps; {_thesis_setting()}"),
        header=_beside_header("", cfg.classifiers))
