"""The thesis' result tables from an experiment, as Markdown, CSV and JSON.

- Table 4.1: number of predicted test points per precision threshold (rows: No filtering, 0.5 ...
  0.9) and classifier (columns: Global GP, Global LR, Local LR), at one bin size and energy
  threshold (the thesis': binSize=30, energy=30).
- Table A.1: "precision / recall" at the prediction cutoff 0.5, same layout.
- The prediction-cutoff sweep: true-positive rate at given false-positive rates, same rows.

:func:`write_report` writes them all, with every summary record and the run's provenance, into a
folder: into a temporary folder first, moved into place only when everything is written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError
from graspsim.learn.classifiers import CLASSIFIER_LABELS
from graspsim.learn.results import ExperimentResult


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
        buffer = io.StringIO()
        fields = list(self.rows[0])
        writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow({key: _csv_value(value) for key, value in row.items()})
        return buffer.getvalue()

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


def json_ready(value):
    """Nested data with NaN/inf as None and numpy scalars as Python numbers (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _csv_value(value):
    if value is None:
        return "none"
    if isinstance(value, float) and math.isnan(value):
        return ""
    return value


def _fmt(value: float, digits: int) -> str:
    return "—" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _table_setting(result: ExperimentResult, bin_size, energy_threshold):
    cfg = result.config
    bin_size = cfg.table_bin_size if bin_size is None else bin_size
    energy_threshold = cfg.table_energy_threshold if energy_threshold is None else energy_threshold
    return bin_size, energy_threshold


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


def predicted_points_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """Table 4.1: mean number of test points predicted (not abstained) over splits."""
    bin_size, energy_threshold = _table_setting(result, bin_size, energy_threshold)
    records = _records_at(result, bin_size, energy_threshold)
    classifiers = result.config.classifiers
    markdown_rows, rows = [], []
    for cutoff in result.config.precision_cutoffs:
        cells = [records[(cutoff, c)] for c in classifiers]
        markdown_rows.append(
            (_row_label(cutoff, ""), *(_fmt(r["predicted_mean"], 2) for r in cells))
        )
        row = {"precision_threshold": cutoff}
        for c, r in zip(classifiers, cells, strict=True):
            row[f"{c}_predicted_mean"] = r["predicted_mean"]
            row[f"{c}_predicted_std"] = r["predicted_std"]
        rows.append(row)
    return ThesisTable(
        name="table_4_1",
        caption=(
            f"Table 4.1: Number of overall prediction points (mean over {result.config.n_splits} "
            f"splits). binSize={bin_size:g}, energy={energy_threshold:g}."
        ),
        header=("Precision threshold", *(CLASSIFIER_LABELS[c] for c in classifiers)),
        markdown_rows=tuple(markdown_rows),
        rows=tuple(rows),
        settings={"bin_size": bin_size, "energy_threshold": energy_threshold},
    )


def precision_recall_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """Table A.1: mean precision / recall on the accepted test points at the prediction cutoff."""
    bin_size, energy_threshold = _table_setting(result, bin_size, energy_threshold)
    records = _records_at(result, bin_size, energy_threshold)
    classifiers = result.config.classifiers
    markdown_rows, rows, notes = [], [], []
    for cutoff in result.config.precision_cutoffs:
        cells = [records[(cutoff, c)] for c in classifiers]
        label = _row_label(cutoff, "Conf=")
        markdown_rows.append(
            (label, *(f"{_fmt(r['precision_mean'], 4)} / {_fmt(r['recall_mean'], 4)}"
                      for r in cells))
        )
        row = {"precision_threshold": cutoff}
        for c, r in zip(classifiers, cells, strict=True):
            for key in ("precision_mean", "precision_std", "recall_mean", "recall_std",
                        "undefined_splits", "recall_undefined_splits"):
                row[f"{c}_{key}"] = r[key]
            if r["undefined_splits"]:
                notes.append(
                    f"{CLASSIFIER_LABELS[c]}, {label}: precision undefined (nothing predicted "
                    f"positive) in {r['undefined_splits']} of {r['n_splits']} splits, left out "
                    "of the mean."
                )
        rows.append(row)
    return ThesisTable(
        name="table_a_1",
        caption=(
            f"Table A.1: Precision and recall at the conventional prediction cutoff of "
            f"{result.config.prediction_cutoff:g} (mean over splits). binSize={bin_size:g}, "
            f"energy={energy_threshold:g}. Undefined-precision leaves: "
            f"{result.config.undefined_precision}."
        ),
        header=("", *(CLASSIFIER_LABELS[c] for c in classifiers)),
        markdown_rows=tuple(markdown_rows),
        rows=tuple(rows),
        settings={"bin_size": bin_size, "energy_threshold": energy_threshold},
        notes=tuple(notes),
    )


def tpr_at_fpr_table(
    result: ExperimentResult, bin_size: int | None = None, energy_threshold: float | None = None
) -> ThesisTable:
    """The prediction-cutoff sweep: mean TPR at each FPR level, per precision threshold."""
    bin_size, energy_threshold = _table_setting(result, bin_size, energy_threshold)
    cfg = result.config
    result.index(cfg.classifiers[0], bin_size, energy_threshold, cfg.precision_cutoffs[0])
    cells = {
        (record["cutoff"], record["classifier"], record["fpr_level"]): record
        for record in result.tpr_summary()
        if _at_setting(record, bin_size, energy_threshold)
    }
    classifiers, levels = result.config.classifiers, result.config.fpr_levels
    header = ["Precision threshold"]
    header += [f"{CLASSIFIER_LABELS[c]} FPR≤{f:g}" for c in classifiers for f in levels]
    markdown_rows, rows = [], []
    for cutoff in result.config.precision_cutoffs:
        markdown = [_row_label(cutoff, "")]
        row = {"precision_threshold": cutoff}
        for c in classifiers:
            for f in levels:
                r = cells[(cutoff, c, f)]
                markdown.append(f"{_fmt(r['tpr_mean'], 3)} ± {_fmt(r['tpr_std'], 3)}")
                row[f"{c}_tpr_mean_fpr_{f:g}"] = r["tpr_mean"]
                row[f"{c}_tpr_std_fpr_{f:g}"] = r["tpr_std"]
                row[f"{c}_undefined_splits_fpr_{f:g}"] = r["undefined_splits"]
        markdown_rows.append(tuple(markdown))
        rows.append(row)
    return ThesisTable(
        name="tpr_at_fpr",
        caption=(
            "True-positive rate at a given false-positive rate, sweeping the prediction cutoff on "
            f"the accepted test points (mean ± sd over splits). binSize={bin_size:g}, "
            f"energy={energy_threshold:g}."
        ),
        header=tuple(header),
        markdown_rows=tuple(markdown_rows),
        rows=tuple(rows),
        settings={"bin_size": bin_size, "energy_threshold": energy_threshold},
    )


def thesis_tables(result: ExperimentResult, bin_size=None, energy_threshold=None) -> list:
    """Table 4.1, Table A.1 and the TPR-at-FPR table of one setting."""
    return [
        predicted_points_table(result, bin_size, energy_threshold),
        precision_recall_table(result, bin_size, energy_threshold),
        tpr_at_fpr_table(result, bin_size, energy_threshold),
    ]


def _records_csv(records: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(records[0]), lineterminator="\n")
    writer.writeheader()
    for record in records:
        writer.writerow({k: _csv_value(v) for k, v in record.items()})
    return buffer.getvalue()


def report_files(result: ExperimentResult) -> dict[str, str]:
    """Every output file of :func:`write_report`: file name -> text."""
    tables = thesis_tables(result)
    files: dict[str, str] = {}
    for table in tables:
        files[f"{table.name}.md"] = table.to_markdown()
        files[f"{table.name}.csv"] = table.to_csv()
        files[f"{table.name}.json"] = json.dumps(table.to_json(), indent=2) + "\n"
    summary = result.summary()
    files["results.json"] = json.dumps({"results": json_ready(summary)}, indent=2) + "\n"
    files["results.csv"] = _records_csv(summary)
    sweep = result.tpr_summary()
    files["tpr_at_fpr_records.json"] = (
        json.dumps({"tpr_at_fpr": json_ready(sweep)}, indent=2) + "\n"
    )
    files["tpr_at_fpr_records.csv"] = _records_csv(sweep)
    files["run.json"] = json.dumps(json_ready(result.provenance()), indent=2) + "\n"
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
