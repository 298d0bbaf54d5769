"""A third hand, registered as a plug-in by tests/test_hand_plugins.py through graspsim's public
interface only (:func:`graspsim.assets.hands.register_hand`): the parallel-jaw gripper's model,
sampler and scorer under another name, with three metrics only. Not a test module: the workers
of a dataset job import it by the name the registry carries (``hand_plugin:pincer``)."""

from __future__ import annotations

import dataclasses

from graspsim.assets.hands import HandSpec, get_hand


def pincer() -> HandSpec:
    """The plug-in's spec: everything that differs by hand, named in one place."""
    jaw = get_hand("parallel_jaw")
    return dataclasses.replace(
        jaw, name="test_pincer", source="plug-in: tests/hand_plugin.py",
        metrics=("parallel_symmetry", "skewness", "epsilon"),
        sampler="graspsim.sim.jaw_sampling:JawSampler",
        scorer="graspsim.scoring.two_finger:score_parallel_jaw",
        reference_file="grasps_parallel_jaw.json")


def not_a_spec():
    return {"name": "nothing"}
