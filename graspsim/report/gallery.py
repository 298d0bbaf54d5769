"""Pictures of a dataset's grasps: rendered thumbnails and a seeded gallery to judge by eye.

:func:`render_rows` renders chosen rows of a dataset table (the closed grasp, as a shake trial
closes it, :func:`graspsim.report.render.render_grasp`); Figure 4.2 and the fidelity report's
gallery use it. :func:`pick_gallery` chooses the gallery's rows: a seeded draw spread over the
objects, so that a reader sees every object and no hand-picked grasp.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from graspsim.errors import GraspsimError

#: Columns a grasp is rebuilt from.
GRASP_COLUMNS = ("object", "index", "spread", "success_rate", "energy_contact")


def grasp_from_row(row: dict):
    """The :class:`graspsim.Grasp` of a dataset row (a dict of its columns)."""
    from graspsim.assets.hand import FINGERS
    from graspsim.sim import Grasp

    return Grasp(row["object"], [row[f"position_{a}"] for a in "xyz"],
                 [row[f"quaternion_{a}"] for a in "wxyz"], row["spread"],
                 [row[f"preshape_{f}"] for f in FINGERS],
                 name=f"{row['object']} #{row['index']}")


def table_row(table, i: int) -> dict:
    """Row ``i`` of a pyarrow table as a dict of the columns a grasp and its caption need."""
    return {k: table.column(k)[i].as_py() for k in table.column_names
            if k.startswith(("position_", "quaternion_", "preshape_")) or k in GRASP_COLUMNS}


def render_rows(table, rows: Sequence[int], shake_config, size: tuple[int, int],
                caption=None) -> tuple[list[np.ndarray], list[str], list[str]]:
    """Render rows of a dataset table: (images, captions, failures). A row that cannot be
    rendered gets a grey tile, "(render failed)" in its caption and a line in failures."""
    from graspsim.report.render import render_grasp

    caption = caption or (lambda r: f"{r['object']} #{r['index']}\nsuccess rate "
                          f"{r['success_rate']:.2f}, energy {r['energy_contact']:.1f}")
    images, captions, failed = [], [], []
    for i in rows:
        r = table_row(table, int(i))
        text = caption(r)
        image, why = render_tile(
            lambda r=r: render_grasp(grasp_from_row(r), *size, config=shake_config), size,
            f"{r['object']} #{r['index']}")
        if why:
            failed.append(why)
            text += "\n(render failed)"
        images.append(image)
        captions.append(text)
    return images, captions, failed


def render_tile(draw, size: tuple[int, int], who: str) -> tuple[np.ndarray, str | None]:
    """``draw()``'s picture and None, or, when it raises a GraspsimError (a grasp that cannot
    be run or drawn), a grey tile of ``size`` (width, height) and ``"who: why"``."""
    try:
        return draw(), None
    except GraspsimError as exc:
        return np.full((size[1], size[0], 3), 200, dtype=np.uint8), f"{who}: {exc}"


def pick_gallery(objects: Sequence[str], k: int = 24, seed: int = 0) -> list[int]:
    """``k`` row indices drawn with ``numpy.random.default_rng(seed)``, the objects taking turns
    (each object's rows in a random order), returned grouped by object in dataset order."""
    rng = np.random.default_rng(seed)
    order: dict[str, list[int]] = {}
    for i, name in enumerate(objects):
        order.setdefault(name, []).append(i)
    queues = {name: list(rng.permutation(rows)) for name, rows in order.items()}
    chosen: list[int] = []
    while len(chosen) < min(k, len(objects)):
        for name in order:
            if queues[name] and len(chosen) < k:
                chosen.append(int(queues[name].pop(0)))
    rank = {name: n for n, name in enumerate(order)}
    return sorted(chosen, key=lambda i: (rank[objects[i]], i))


def gallery_figure(images: Sequence[np.ndarray], captions: Sequence[str], stem: str | Path,
                   columns: int = 6, title: str = "") -> list[Path]:
    """A grid of pictures with their captions (PNG and PDF, :func:`figures.save_figure`)."""
    from graspsim.report.figures import _new_figure, save_figure

    rows = max(1, -(-len(images) // columns))
    fig = _new_figure(2.2 * columns, 2.0 * rows + (0.4 if title else 0.0))
    for n, (image, text) in enumerate(zip(images, captions, strict=True)):
        ax = fig.add_subplot(rows, columns, n + 1)
        ax.imshow(image)
        ax.set_axis_off()
        ax.set_title(text, fontsize=6.5)
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, stem)
