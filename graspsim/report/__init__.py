"""Pictures of grasps: offscreen MuJoCo renders of the closed hand and of a trial's key frames.

Nothing here is imported by the simulator; importing this package loads MuJoCo (rendering needs a
GL backend: see ``graspsim.report.render`` and the README's "Rendering grasps headless").
"""

from graspsim.report.render import (
    PHASES,
    Camera,
    RenderError,
    key_frames,
    render_grasp,
    render_phases,
    save_png,
)

__all__ = [
    "PHASES",
    "Camera",
    "RenderError",
    "key_frames",
    "render_grasp",
    "render_phases",
    "save_png",
]
