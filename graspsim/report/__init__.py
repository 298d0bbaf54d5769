"""Pictures and the thesis' reproduction: grasp renders, the thesis' figures, its numbers and
findings, and ``graspsim reproduce``'s end-to-end run.

- :mod:`~graspsim.report.render`: offscreen MuJoCo renders of the closed hand and of a trial's
  key frames;
- :mod:`~graspsim.report.figures`: Figures 3.3, 4.1, 4.2 and 4.3 (matplotlib, Agg, PNG + PDF);
- :mod:`~graspsim.report.thesis`: Tables 4.1 and A.1 as typed from the thesis, the findings'
  checks, and our tables beside the thesis';
- :mod:`~graspsim.report.reproduce`: objects -> dataset -> experiment -> figures -> report.md.

Nothing here is imported by the simulator or by :mod:`graspsim.learn`; importing this package
loads MuJoCo (rendering needs a GL backend: see ``graspsim.report.render`` and the README's
"Rendering grasps headless").
"""

from graspsim.report.figures import (
    ContourData,
    contour_data,
    contour_figure,
    energy_histogram,
    grasp_gallery_figure,
    pick_grasps,
    precision_cutoff_figure,
    success_rate_histogram,
)
from graspsim.report.render import (
    PHASES,
    Camera,
    RenderError,
    key_frames,
    render_grasp,
    render_phases,
    save_png,
)
from graspsim.report.reproduce import (
    ReproduceDirError,
    ReproduceResult,
    check_out_dir,
    load_settings,
    reproduce,
    usable_thresholds,
)
from graspsim.report.thesis import (
    THESIS_SECONDS_PER_SPLIT,
    THESIS_TABLE_4_1,
    THESIS_TABLE_A_1,
    Finding,
    FindingNumbers,
    check_findings,
    comparison_4_1,
    comparison_a_1,
    findings_from_numbers,
    thesis_findings,
)

__all__ = [
    "PHASES",
    "THESIS_SECONDS_PER_SPLIT",
    "THESIS_TABLE_4_1",
    "THESIS_TABLE_A_1",
    "Camera",
    "ContourData",
    "Finding",
    "FindingNumbers",
    "RenderError",
    "ReproduceDirError",
    "ReproduceResult",
    "check_findings",
    "check_out_dir",
    "comparison_4_1",
    "comparison_a_1",
    "contour_data",
    "contour_figure",
    "energy_histogram",
    "findings_from_numbers",
    "grasp_gallery_figure",
    "key_frames",
    "load_settings",
    "pick_grasps",
    "precision_cutoff_figure",
    "render_grasp",
    "render_phases",
    "reproduce",
    "save_png",
    "success_rate_histogram",
    "thesis_findings",
    "usable_thresholds",
]
