"""The thesis end to end: objects, dataset, experiment, figures, tables and ``report.md``.

:func:`reproduce` (``graspsim reproduce``) runs seven stages into ``DIR``:

1. *objects*: builds the config's built-in objects (a cached build takes milliseconds);
2. *dataset*: :func:`graspsim.data.generate` into ``DIR/dataset`` (resumable: a complete dataset
   of the same config is reused as is, an interrupted one is resumed);
3. *experiment*: :func:`graspsim.learn.run_experiment` on the labelled grasps;
4. *figures*: Figures 3.3, 4.1, 4.2 (renders a few grasps) and 4.3 and the success-rate
   histogram;
5. *fidelity*: ``graspsim validate`` with the dataset's shake settings, base rates beside the
   anchors, success by skewness band, a seeded gallery (:mod:`graspsim.report.fidelity`);
6. *trust*: the thesis filter's promised against delivered precision beside the guaranteed
   filter, at targets 0.8-0.95, the risk-coverage figure, and the test planner replayed
   (certified coverage against tests spent, active against random; :mod:`graspsim.report.trust`);
7. *report*: Tables 4.1 and A.1 (ours, and beside the thesis'), the findings, ``report.md``.

Output layout (see the README's "Reproducing the thesis")::

    DIR/dataset/        graspsim generate's dataset (manifest, shards, journal)
    DIR/figures/        figure_3_3_energy, success_rates, figure_4_1_contours,
                        figure_4_2_grasps, figure_4_3_precision, fidelity_base_rates,
                        fidelity_gallery, trust, active, surrogate_maps (.png and .pdf)
    DIR/tables/         table_4_1, table_a_1, tpr_at_fpr, table_4_1_vs_thesis,
                        table_a_1_vs_thesis (.md, .csv, .json each)
    DIR/experiment/     graspsim evaluate's output (every record, run.json)
    DIR/findings.json   the thesis' findings and their outcomes on our data
    DIR/fidelity.json   the fidelity numbers and the physics validation
    DIR/trust.json      the trust section's records (every method, classifier and target)
    DIR/reproduce.json  what was run: configs, versions, stage timings, files
    DIR/report.md       everything tied together

The outputs of stages 3-7 are written into a temporary folder inside ``DIR`` and moved into place
only when all are written; the dataset is durable on its own (journal). ``DIR`` may be new, empty,
hold only a dataset, or hold an earlier reproduction; anything else is refused before any work.

The settings, the folder checks, the stage log and the provenance are in
:mod:`graspsim.report.reproduction`; the learning in :mod:`graspsim.learn`; the tables in
:mod:`graspsim.report.tables`; ``report.md`` in :mod:`graspsim.report.markdown`.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time
from pathlib import Path

from graspsim.jsonfile import write_json
from graspsim.report.reproduction import (
    ReproduceSettings,
    StageLog,
    check_out_dir,
    load_settings,
    move_into_place,
    provenance,
    written_files,
)

__all__ = ["ReproduceResult", "reproduce"]

#: Grasps pictured in Figure 4.2, and their render size (pixels).
N_RENDERS = 6
RENDER_SIZE = (320, 240)


def _labelled(table, experiment, manifest: dict | None = None):
    """LabelledGrasps of the dataset table and the table rows they came from (same order); with
    the dataset's ``manifest``, the grasps carry its success threshold (one truth)."""
    import dataclasses

    from graspsim.learn import grasps_from_columns

    grasps = grasps_from_columns(table, source="dataset",
                                 drop_nonfinite=experiment.drop_nonfinite)
    own = ((manifest or {}).get("config") or {}).get("shake", {}).get("success_threshold")
    if own is not None:
        grasps = dataclasses.replace(grasps, success_threshold=float(own))
    if grasps.n_dropped:
        table = table.take(grasps.kept_rows)
    return grasps, table


def _fit_grid(grasps, experiment, log: StageLog):
    """The experiment config, less the energy thresholds the data cannot support (logged)."""
    from graspsim.learn import supported_config

    return supported_config(grasps, experiment, warn=lambda threshold, why: log.say(
        f"      warning: energy threshold {threshold:g} left out: {why}"))


def _write_figures(folder: Path, table, grasps, result, settings: ReproduceSettings,
                   log: StageLog) -> dict:
    from graspsim.report import figures as F
    from graspsim.report.gallery import render_rows

    cfg = result.config
    folder.mkdir(parents=True)
    out = {"failed_renders": []}
    out["figure_3_3"] = F.energy_histogram(grasps.energy, folder / "figure_3_3_energy",
                                           thresholds=cfg.energy_thresholds,
                                           column=grasps.surrogate_column)
    out["success_rates"] = F.success_rate_histogram(
        grasps.success_rate, folder / "success_rates", cfg.success_threshold,
        n_trials=settings.generate.dataset.trials)
    data = F.contour_data(grasps, cfg.classifiers, bin_size=cfg.table_bin_size,
                          energy_threshold=cfg.table_energy_threshold, cutoff=0.8, config=cfg)
    out["figure_4_1"] = F.contour_figure(data, folder / "figure_4_1_contours")
    rows = F.pick_grasps(data.all_pc, N_RENDERS, groups=table.column("object").to_pylist())
    log.say(f"      rendering {len(rows)} grasps for Figure 4.2")
    images, labels, failed = render_rows(table, rows, settings.generate.shake, RENDER_SIZE)
    for text in failed:
        log.say(f"      warning: render failed for {text}")
    out["failed_renders"] = failed
    out["figure_4_2"] = F.grasp_gallery_figure(data, data.all_pc[rows], images, labels,
                                               folder / "figure_4_2_grasps",
                                               classifier=cfg.classifiers[0])
    out["figure_4_3"] = F.precision_cutoff_figure(result, folder / "figure_4_3_precision")
    out["contours"] = data
    return out


def _write_fidelity(staging: Path, table, settings: ReproduceSettings, cfg) -> dict:
    from graspsim.report.fidelity import write_fidelity

    fidelity = write_fidelity(staging / "figures", table, settings.generate.shake,
                              seed=settings.generate.dataset.seed,
                              threshold=cfg.success_threshold)
    write_json(staging / "fidelity.json", {"summary": fidelity["summary"],
                                           "validation": fidelity["validation"].to_dict()})
    return fidelity


def _write_trust(staging: Path, grasps, table, cfg) -> dict:
    from graspsim.report.trust import trust_section

    trust = trust_section(grasps, cfg, staging / "figures", table=table)
    write_json(staging / "trust.json", {
        "delta": trust["delta"], "results": trust["records"], "surrogates": trust["surrogates"],
        "active": {k: trust["active"][k] for k in ("classifier", "repeats", "records", "ratios")}})
    return trust


@dataclasses.dataclass
class ReproduceResult:
    """What a reproduction wrote and found."""

    out: Path
    files: list[Path]
    findings: list
    seconds: dict[str, float]
    n_grasps: int
    quick: bool


def reproduce(out: str | Path, config: str | Path | None = None, *, quick: bool = False,
              workers: int | None = None, progress: bool = True, stream=None,
              shake: dict | None = None) -> ReproduceResult:
    """Build the objects, generate (or reuse) ``out/dataset``, run the experiment, write the
    figures, tables, findings and ``report.md`` into ``out``. See the module docstring.

    Raises ConfigError for a bad config, ReproduceDirError for a foreign ``out``, DatasetError
    when the dataset cannot support the experiment (too few grasps, a single class).
    """
    from graspsim.data import generate, read_dataset, read_manifest
    from graspsim.learn import run_experiment
    from graspsim.learn.experiment import agreed_threshold
    from graspsim.objects import build, builtin_names
    from graspsim.report.markdown import report_markdown
    from graspsim.report.tables import (
        comparison_4_1,
        comparison_a_1,
        thesis_tables,
        write_report,
        write_tables,
    )
    from graspsim.report.thesis import check_findings

    started = time.perf_counter()
    settings = load_settings(config, quick=quick, workers=workers)
    if shake:  # --backend / --warp-device: [shake] settings of the generation
        settings = dataclasses.replace(settings,
                                       generate=settings.generate.replace_shake(**shake))
    out = check_out_dir(out)
    log = StageLog(stream, progress)
    names = settings.generate.dataset.objects
    log.stage("objects", f"{len(names)} objects ({', '.join(names)})")
    for name in names:
        if name in builtin_names():
            build(name)
    log.done()

    ds = settings.generate.dataset
    log.stage("dataset", f"{ds.grasps_per_object} grasps x {len(names)} objects, {ds.trials} "
              f"trials each, into {out / 'dataset'}")
    generated = generate(settings.generate, out / "dataset", workers=workers,
                         config_source=str(settings.config_path), progress=progress,
                         stream=stream)
    table = read_dataset(out / "dataset")
    manifest = read_manifest(out / "dataset")
    log.done(f"{generated.new} new, {generated.resumed} reused; {table.num_rows} labelled grasps")

    cfg = settings.experiment
    log.stage("experiment", f"{cfg.n_splits} splits, bin sizes {list(cfg.bin_sizes)}, energy "
              f"thresholds {[f'{t:g}' for t in cfg.energy_thresholds]}")
    grasps, table = _labelled(table, cfg, manifest)
    threshold = agreed_threshold(grasps, cfg.success_threshold, cfg.threshold_override)
    if threshold != cfg.success_threshold:  # the figures and the fidelity use the same truth
        cfg = cfg.replace(success_threshold=threshold)
    cfg, dropped = _fit_grid(grasps, cfg, log)
    result = run_experiment(grasps, cfg)
    findings = check_findings(result)
    log.done(", ".join(f"{f.key}: {f.outcome}" for f in findings))

    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".reproduce-", dir=out))
    try:
        log.stage("figures", "Figures 3.3, 4.1, 4.2, 4.3 and the success rates")
        figures = _write_figures(staging / "figures", table, grasps, result, settings, log)
        log.done()
        log.stage("fidelity", "physics validation, base rates, skewness, gallery")
        fidelity = _write_fidelity(staging, table, settings, cfg)
        log.done(f"validation {'passed' if fidelity['validation'].passed else 'FAILED'}; base "
                 f"rate {fidelity['summary']['overall']['base_rate']:.1%}")
        log.stage("trust", "the thesis filter's promised vs delivered precision, guaranteed "
                  "filter, risk-coverage, where to test next")
        trust = _write_trust(staging, grasps, table, result.config)
        log.done()
        log.stage("report", "tables, findings, report.md")
        tables = [*thesis_tables(result), comparison_4_1(result), comparison_a_1(result)]
        write_tables(staging / "tables", tables)
        write_report(result, staging / "experiment")
        write_json(staging / "findings.json", {"findings": [f.to_dict() for f in findings]})
        record = provenance(settings, generated, manifest, result, dict(log.seconds), dropped)
        text = report_markdown(table, grasps, result, findings, tables, figures, manifest,
                               record, dropped, fidelity, trust)
        (staging / "report.md").write_text(text, encoding="utf-8")
        log.done()
        record["seconds"] = dict(log.seconds)
        record["seconds"]["total"] = time.perf_counter() - started
        write_json(staging / "reproduce.json", record)
        move_into_place(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    files = written_files(out)
    log.say(f"wrote {len(files)} files to {out} in {time.perf_counter() - started:.1f} s "
            f"(report: {out / 'report.md'})")
    return ReproduceResult(out, files, findings, record["seconds"], grasps.n_rows, quick)
