"""The physical comparison's gallery: the replayed grasps whose simulated rate disagrees most
with what the real robot did, each drawn closed on its object (MuJoCo, offscreen) at its replayed
pose (the recorded one, moved where a pad was over the object:
:mod:`graspsim.physical.clearance`).

It sits with the rest of the drawing, above :mod:`graspsim.physical`: the replay's job
(:func:`graspsim.physical.job.run_compare`) takes :func:`disagreement_gallery` as its
``gallery`` argument (``graspsim physical compare`` passes it), so ``physical`` never imports
``report``."""

from __future__ import annotations

from pathlib import Path


def worst_disagreements(flat: list[dict], k: int = 12) -> list[dict]:
    """Up to ``k`` replayed rows ordered by |simulated rate - physical success|, largest first
    (ties by trial id), only rows that disagree in label."""
    rows = [r for r in flat if r.get("sim_label") is not None
            and bool(r["sim_label"]) != bool(r["physical_success"])]
    rows.sort(key=lambda r: (-abs(r["sim_success_rate"] - float(r["physical_success"])),
                             r["trial_id"]))
    return rows[:k]


def disagreement_gallery(flat: list[dict], table_rows: list[dict], stem: Path, config,
                         k: int = 12, size: tuple[int, int] = (240, 180),
                         protocol: str = "shake", setup=None) -> dict:
    """Draw :func:`worst_disagreements` into ``stem``.png/.pdf: ``{"figure": [paths] or None,
    "trials": [ids], "failed": [why]}`` (no figure when nothing disagrees); each staged by the
    replay's own steps (:func:`graspsim.physical.replay.stage`, under ``setup``, the replay's
    :class:`graspsim.physical.setup.ReplaySetup`) and closed as ``protocol`` ("graspa" or
    "shake") closes it."""
    from graspsim.assets.objects import load
    from graspsim.physical.replay import stage
    from graspsim.physical.stability import StabilityProtocol
    from graspsim.report.gallery import gallery_figure, render_tile
    from graspsim.report.render import render_grasp

    worst = worst_disagreements(flat, k)
    if not worst:
        return {"figure": None, "trials": [], "failed": []}
    by_id = {r["trial_id"]: r for r in table_rows}
    images, captions, failed = [], [], []
    for r in worst:
        row = by_id[r["trial_id"]]
        caption = (f"{r['object']} {r['setup']}\nphysical "
                   f"{'held' if r['physical_success'] else 'failed'}, sim "
                   f"{r['sim_success_rate']:.1f}")

        def draw(row=row):
            staged = stage(row, config, setup,
                           StabilityProtocol() if protocol == "graspa" else None,
                           load(row["object"]))
            return render_grasp(staged.grasp, *size, config=staged.config,
                                runner=staged.runner)

        image, why = render_tile(draw, size, r["trial_id"])
        if why:
            failed.append(why)
            caption += "\n(render failed)"
        images.append(image)
        captions.append(caption)
    figure = gallery_figure(images, captions, stem,
                            title=f"The {len(worst)} replays that disagree most with the robot")
    return {"figure": [str(p) for p in figure], "trials": [r["trial_id"] for r in worst],
            "failed": failed}
