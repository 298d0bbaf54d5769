"""Pictures and the thesis' reproduction: grasp renders, the thesis' figures, its numbers and
findings, and ``graspsim reproduce``'s end-to-end run.

- :mod:`~graspsim.report.render`: offscreen MuJoCo renders of the closed hand and of a trial's
  key frames;
- :mod:`~graspsim.report.figures`: Figures 3.3, 4.1, 4.2 and 4.3 (matplotlib, Agg, PNG + PDF);
- :mod:`~graspsim.report.thesis`: the thesis' own numbers (Tables 4.1 and A.1, its settings and
  timings, each typed once) and the findings' checks;
- :mod:`~graspsim.report.tables`: our Tables 4.1, A.1 and TPR at FPR, the same beside the
  thesis', and the one writer of tables (Markdown, CSV, JSON; ``graspsim evaluate --out``);
- :mod:`~graspsim.report.reproduce`: objects -> dataset -> experiment -> figures -> report.md
  (its settings, folder and provenance: :mod:`~graspsim.report.reproduction`).

Nothing here is imported by the simulator or by :mod:`graspsim.learn`. The names below load on
first use (:mod:`graspsim.lazy`): the tables and the thesis' numbers load no MuJoCo; rendering
does (it needs a GL backend: see ``graspsim.report.render`` and the README's "Rendering grasps
headless").
"""

from graspsim.lazy import lazy_package

__all__ = lazy_package(__name__, {
    "graspsim.report.figures": (
        "ContourData", "contour_data", "contour_figure", "energy_histogram",
        "grasp_gallery_figure", "pick_grasps", "precision_cutoff_figure",
        "success_rate_histogram"),
    "graspsim.report.render": (
        "PHASES", "Camera", "RenderError", "key_frames", "render_grasp", "render_phases",
        "save_png"),
    "graspsim.report.reproduce": ("ReproduceResult", "reproduce"),
    "graspsim.report.reproduction": ("ReproduceDirError", "check_out_dir", "load_settings"),
    "graspsim.report.tables": (
        "OutputDirError", "ThesisTable", "comparison_4_1", "comparison_a_1",
        "precision_recall_table", "predicted_points_table", "thesis_tables", "tpr_at_fpr_table",
        "write_report", "write_tables"),
    "graspsim.report.thesis": (
        "THESIS_SECONDS_PER_SPLIT", "THESIS_TABLE_4_1", "THESIS_TABLE_A_1", "Finding",
        "FindingNumbers", "check_findings", "findings_from_numbers", "thesis_findings"),
})
