"""The Warp batch's own kernels (imported only with ``[shake] backend = "warp"``: it imports
warp): feed a step's controls to every world, record a step's sensors, count the steps. Kept
apart from :mod:`graspsim.sim.warp_batch` because Warp reads kernel annotations at definition,
which postponed annotations (``from __future__ import annotations``) would hide."""

import warp as wp


@wp.kernel
def feed(ctrl: wp.array3d(dtype=float), step: wp.array(dtype=int),
         out: wp.array2d(dtype=float)):
    """out[w, j] = ctrl[w, step, j]: this step's controls of world w."""
    w, j = wp.tid()
    out[w, j] = ctrl[w, step[0], j]


@wp.kernel
def record(sensors: wp.array2d(dtype=float), step: wp.array(dtype=int),
           rec: wp.array3d(dtype=float)):
    """rec[w, step, j] = sensors[w, j]: this step's sensordata of world w."""
    w, j = wp.tid()
    rec[w, step[0], j] = sensors[w, j]


@wp.kernel
def advance(step: wp.array(dtype=int)):
    """The step counter, on the device (so a captured graph of one step can be replayed)."""
    step[0] = step[0] + 1
