"""Outcome rule and failure reasons on synthetic per-step records with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.sim import ShakeConfig
from graspsim.sim.outcome import judge_trial
from graspsim.sim.trajectory import segments, timeline

CONFIG = ShakeConfig()
LINE = timeline(CONFIG, 0.002)
LINKS = ("palm", "f1_distal")
SIZES = {"object_in_palm_pos": 3, "object_in_palm_quat": 4, "object_pos": 3, "palm_pos": 3,
         "hand_object": 2, "link_palm": 1, "link_f1_distal": 1, "object_table": 1,
         "any_contact": 2}
SLICES, _n = {}, 0
for _name, _size in SIZES.items():
    SLICES[_name] = slice(_n, _n + _size)
    _n += _size


def sensor(data, name):
    return data[..., SLICES[name]]


def record(lift_ok=True):
    """A trial whose object rises with the hand and stays put in the palm (a success)."""
    T = LINE.steps
    data = np.zeros((T, _n))
    l0, l1 = LINE.phases["lift"]
    height = np.zeros(T)
    height[l0:l1] = np.linspace(0.0, 0.15, l1 - l0)
    height[l1:] = 0.15
    data[:, SLICES["object_pos"]] = np.column_stack([np.zeros(T), np.zeros(T), height])
    data[:, SLICES["object_in_palm_quat"]] = [1.0, 0.0, 0.0, 0.0]
    data[:, SLICES["hand_object"]] = [1.0, 0.0]
    data[:, SLICES["link_palm"]] = 1.0
    data[:l0 + 10, SLICES["object_table"]] = 1.0  # on the table until the lift starts
    if not lift_ok:
        data[:, SLICES["object_pos"]] = 0.0
        data[:, SLICES["object_table"]] = 1.0
    return data


def outcome(data):
    t = np.arange(LINE.steps) * LINE.dt
    return judge_trial(sensor, t, data, np.zeros((LINE.steps, 3)), 0.0, LINE, CONFIG, {}, LINKS)


def test_a_held_object_is_a_success_with_no_failure_fields():
    out = outcome(record())
    assert out.status == "success" and out.failure_mode == "" and out.failure_time is None


def test_an_object_left_on_the_table_was_never_lifted():
    out = outcome(record(lift_ok=False))
    assert (out.status, out.failure_mode, out.failure_phase) == ("failure", "never_lifted", "lift")
    assert out.reason.startswith("never lifted") and "on the table" in out.reason


def test_a_drop_during_the_lift_says_when():
    data = record()
    l0, l1 = LINE.phases["lift"]
    k = (l0 + l1) // 2 + 100  # well above 5 cm, then lost
    data[k:, SLICES["hand_object"]] = 0.0  # let go of (it stays in the air: no speed jump)
    data[k + 20:, SLICES["object_table"]] = 1.0
    out = outcome(data)
    assert out.failure_mode == "dropped_lift" and out.failure_time == pytest.approx(k * LINE.dt)


@pytest.mark.parametrize("segment", ["shake_x", "shake_y", "shake_z", "twist", "hold"])
def test_a_drop_after_the_lift_names_its_segment(segment):
    start, stop = {name: (a, b) for name, a, b in segments(CONFIG, LINE)}[segment]
    k = (start + stop) // 2
    data = record()
    data[k - 300:k - 200, SLICES["hand_object"]] = 0.0  # lost and caught again: not "for good"
    data[k:, SLICES["hand_object"]] = 0.0
    data[k + 30:, SLICES["object_table"]] = 1.0
    out = outcome(data)
    assert (out.failure_mode, out.failure_phase) == ("dropped_shake", segment)
    assert out.failure_time == pytest.approx(k * LINE.dt)
    assert "after the lift" in out.reason


def test_a_slip_past_the_limit_names_where_it_went_past_for_good():
    data = record()
    start, stop = {name: (a, b) for name, a, b in segments(CONFIG, LINE)}["twist"]
    k = start + 50
    slide = np.zeros(LINE.steps)
    slide[k:] = 0.05  # 5 cm in the palm from the twist on
    slide[start - 400:start - 300] = 0.04  # an earlier excursion that came back
    data[:, SLICES["object_in_palm_pos"]] = np.column_stack([slide, 0 * slide, 0 * slide])
    out = outcome(data)
    assert (out.failure_mode, out.failure_phase) == ("slipped", "twist")
    assert out.failure_time == pytest.approx(k * LINE.dt)


def test_an_object_that_slid_down_but_is_still_held_slipped():
    data = record()
    start = LINE.phases["hold"][0]
    sink = np.zeros(LINE.steps)
    sink[start:] = np.minimum(np.arange(LINE.steps - start) / 200, 1.0) * 0.12
    # 12 cm down in the hand over 0.4 s: below 5 cm of lift, still touched
    data[:, SLICES["object_in_palm_pos"]] = np.column_stack([0 * sink, 0 * sink, sink])
    data[:, SLICES["object_pos"].start + 2] -= sink
    out = outcome(data)
    assert (out.failure_mode, out.failure_phase) == ("slipped", "hold")


def test_judged_still_held_a_slide_in_the_hand_is_a_success_and_a_drop_is_not():
    """GRASPA judged its trials by "still in the hand at the end": a setup with ``still_held``
    opens the slip limits, so the 5 cm slide above succeeds; a drop still fails."""
    from graspsim.physical.setup import ReplaySetup

    held = ReplaySetup("held", still_held=True).shake_config(CONFIG)
    assert (held.max_slip, held.max_rotation) == (1.0, 180.0)
    assert ReplaySetup("own").shake_config(CONFIG) == CONFIG  # graspsim's label by default
    data = record()
    k = {name: (a, b) for name, a, b in segments(CONFIG, LINE)}["twist"][0] + 50
    slide = np.zeros(LINE.steps)
    slide[k:] = 0.05
    data[:, SLICES["object_in_palm_pos"]] = np.column_stack([slide, 0 * slide, 0 * slide])
    t = np.arange(LINE.steps) * LINE.dt
    palm = np.zeros((LINE.steps, 3))
    assert judge_trial(sensor, t, data, palm, 0.0, LINE, CONFIG, {}, LINKS).failure_mode == \
        "slipped"
    assert judge_trial(sensor, t, data, palm, 0.0, LINE, held, {}, LINKS).status == "success"
    data[k:, SLICES["hand_object"]] = 0.0  # let go of: judged still held, it is not
    data[k + 30:, SLICES["object_table"]] = 1.0
    assert judge_trial(sensor, t, data, palm, 0.0, LINE, held, {}, LINKS).status == "failure"
