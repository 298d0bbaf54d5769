"""Named shake protocols: the reference and the fast one, from Python and from TOML."""

from __future__ import annotations

import pytest

from graspsim.data.config import GenerateConfig
from graspsim.errors import ConfigError
from graspsim.schema import held
from graspsim.sim import ShakeConfig
from graspsim.sim.config import PRESETS, preset_trials, preset_values
from graspsim.sim.trajectory import segments, timeline


def test_the_reference_preset_is_the_default_protocol():
    assert ShakeConfig.preset("reference") == ShakeConfig()
    assert preset_trials("reference") == 10
    line = timeline(ShakeConfig(), 0.002)
    assert line.steps == 3750  # 7.5 s of 2 ms steps


def test_the_fast_preset_keeps_the_shake_and_shortens_the_rest():
    fast, ref = ShakeConfig.preset("fast"), ShakeConfig()
    for key in ("shake_amplitude", "shake_frequency", "shake_axes", "twist_amplitude",
                "pose_noise", "angle_noise", "mass_noise", "friction_noise", "min_lift",
                "max_slip", "max_rotation", "success_threshold"):
        assert getattr(fast, key) == getattr(ref, key), key  # same shake, rule, perturbations
    assert fast.shake_cycles == 1 and fast.twist_cycles == 1
    assert fast.scene.timestep == pytest.approx(0.003) and fast.scene.integrator == "Euler"
    assert preset_trials("fast") == 5  # at least 4 of 5 must hold: the same 0.8
    assert fast.close_time == ref.close_time  # the hand closes freely in 0.96 s: no shorter
    steps = timeline(fast, fast.scene.timestep).steps
    assert steps * 5 < 3750 * 10 / 4.5  # under a 4.5th of the reference's steps per grasp


def test_the_fast_xy_preset_is_short_at_3_ms_with_five_trials_and_no_vertical_segment():
    lean, short = ShakeConfig.preset("fast_xy"), ShakeConfig.preset("short")
    assert lean.shake_axes == ("x", "y") and short.shake_axes == ("x", "y", "z")
    assert lean.twist_cycles == short.twist_cycles == 1 and lean.settle_time == short.settle_time
    assert lean.scene.timestep == pytest.approx(0.003) and preset_trials("fast_xy") == 5
    line = timeline(lean, lean.scene.timestep)
    assert [name for name, *_ in segments(lean, line)] == ["shake_x", "shake_y", "twist", "hold"]
    assert line.steps * 5 < 3750 * 10 / 5.5  # under a 5.5th of the reference's steps per grasp


def test_the_lean_preset_is_fast_xy_without_the_twist_and_six_trials_of_which_five_hold():
    lean, fast_xy = ShakeConfig.preset("lean"), ShakeConfig.preset("fast_xy")
    assert lean.twist_cycles == 0 and fast_xy.twist_cycles == 1
    assert {k: v for k, v in lean.to_dict().items() if k != "twist_cycles"} == \
        {k: v for k, v in fast_xy.to_dict().items() if k != "twist_cycles"}
    assert preset_trials("lean") == 6
    # 5 of 6 holds (0.83 >= 0.8), 4 of 6 does not: the rule whose chance of a success label
    # follows 8 of 10's most closely (4 of 5 labels a grasp holding 70% of the time a success
    # 53% of the time, 8 of 10 38%, 5 of 6 42%)
    assert held(5 / 6, lean.success_threshold) and not held(4 / 6, lean.success_threshold)
    line = timeline(lean, lean.scene.timestep)
    spans = {name: stop - start for name, start, stop in segments(lean, line)}
    assert spans["twist"] == 0 and spans["shake_x"] > 0
    assert abs(spans["shake_x"] - spans["shake_y"]) <= 1  # 0.5 s each, rounded to steps
    assert line.steps * 6 < 3750 * 10 / 6  # under a 6th of the reference's steps per grasp


def test_the_short_preset_keeps_the_step_the_closing_and_ten_trials():
    short, ref = ShakeConfig.preset("short"), ShakeConfig()
    assert short.scene == ref.scene and short.close_time == ref.close_time
    assert preset_trials("short") == 10 and short.shake_cycles == 1
    steps = timeline(short, short.scene.timestep).steps
    assert 3750 / 2 < steps < 3750 / 1.6  # about 1.8x fewer steps per trial


def test_presets_take_overrides_and_refuse_unknown_names():
    cfg = ShakeConfig.preset("fast", hold_time=0.3, scene={"impratio": 50.0})
    assert cfg.hold_time == 0.3 and cfg.scene.impratio == 50.0
    assert cfg.scene.timestep == pytest.approx(0.003)  # the preset's step kept
    with pytest.raises(ConfigError, match="unknown protocol 'slow'"):
        ShakeConfig.preset("slow")
    with pytest.raises(ConfigError, match="unknown shake setting"):
        ShakeConfig.from_dict({"preset": "fast", "shake_cyles": 2})
    assert set(PRESETS) == {"reference", "short", "fast", "fast_xy", "lean"}
    assert preset_values("fast")["lift_time"] == 0.5


def test_a_toml_preset_resolves_to_the_same_hash_as_its_values():
    named = GenerateConfig.from_dict({"dataset": {"objects": ["soda_can"]},
                                      "shake": {"preset": "fast"}})
    values = preset_values("fast")
    scene = values.pop("scene")
    spelled = GenerateConfig.from_dict({"dataset": {"objects": ["soda_can"]},
                                        "shake": {**values, "scene": scene}})
    assert named.shake == spelled.shake and named.hash == spelled.hash
    with pytest.raises(ConfigError, match="preset"):
        GenerateConfig.from_dict({"dataset": {"objects": ["soda_can"]}, "shake": {"preset": 3}})
