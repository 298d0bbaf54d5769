"""The same config gives the same dataset rows, experiment records and physics as the pins.

The pins in ``tests/data/pinned`` were written by ``make_pinned.py`` (``make pin``) together
with the environment they were made in (``environment.json``: package versions, MuJoCo's build,
the CPU and its SIMD paths, :mod:`graspsim.environment`). Two paths:

- **bit for bit**, where this environment is the pins' (:func:`bitwise_differences` is empty):
  every column of every row but the wall-clock timings, every learning record, every physics
  value, float for float (JSON keeps a float's exact repr), as a refactor must reproduce them;
- **equivalence**, everywhere (the only path where the environment differs, when the bit-for-bit
  comparisons skip and say why): the non-chaotic quantities within tight tolerances and the
  dynamic ones statistically (``tests/data/pinned/equivalence.py`` documents each tolerance).

The session's summary line says which path ran and why (``tests/conftest.py``). A deliberate
change of the outputs re-pins them (``make pin``) and says in its commit which ones moved, and
why.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

PINNED = Path(__file__).parent / "data" / "pinned"
sys.path.insert(0, str(PINNED))

import equivalence as eq  # noqa: E402
import pinned_outputs as po  # noqa: E402

from graspsim.environment import bitwise_differences  # noqa: E402
from graspsim.sim.config import ShakeConfig  # noqa: E402


def _differences(before, after, path="", out=None):
    """Paths (``[row].column`` style) where two JSON values differ, at most 20."""
    out = [] if out is None else out
    if len(out) >= 20:
        return out
    if isinstance(before, dict) and isinstance(after, dict):
        for key in sorted(set(before) | set(after)):
            if key not in before or key not in after:
                out.append(f"{path}.{key}: only {'after' if key in after else 'before'}")
            else:
                _differences(before[key], after[key], f"{path}.{key}", out)
    elif isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
        for i, (a, b) in enumerate(zip(before, after, strict=True)):
            _differences(a, b, f"{path}[{i}]", out)
    elif before != after or type(before) is not type(after):
        out.append(f"{path}: before {before!r}, after {after!r}")
    return out


def _pinned(name: str):
    return json.loads((PINNED / name).read_text())


ENVIRONMENT_CHANGES = bitwise_differences(_pinned("environment.json"))
THRESHOLD = ShakeConfig().success_threshold


def _bit_for_bit(before, after) -> None:
    """Compare bit for bit where the environment is the pins' (else nothing: the caller's
    equivalence checks are the comparison there)."""
    if not ENVIRONMENT_CHANGES:
        assert _differences(before, after) == [], (
            "bit-for-bit comparison in the pins' environment: these outputs moved")


def _equivalent(before, after, rtol: float, atol: float = 0.0) -> None:
    """The equivalence check: every number within ``rtol`` (relative) or ``atol``, the rest
    equal."""
    moved = eq.close_differences(before, after, rtol, atol)
    assert moved == [], (
        f"equivalence check (rtol {rtol:g}, atol {atol:g}, tests/data/pinned/equivalence.py): "
        f"these outputs moved beyond tolerance")


@pytest.fixture(scope="module")
def pinned_rows():
    return _pinned("rows.json")


@pytest.mark.parametrize("config", po.CONFIGS)
def test_dataset_rows_are_pinned(config, tmp_path, pinned_rows):
    before = pinned_rows[config]
    after = po.dataset_rows(po.config_path(config), tmp_path / config)
    assert [r["grasp_id"] for r in after] == [r["grasp_id"] for r in before]
    assert {row["status"] for row in before} == {"ok"}
    _bit_for_bit(before, after)
    agreement = eq.base_rate_agreement(before, after)
    assert agreement["ok"], f"base rate moved beyond sampling error: {agreement}"


@pytest.mark.parametrize("config", po.CONFIGS)
def test_pinned_grasps_shaken_again_agree_with_their_pinned_trials(config, pinned_rows):
    before = pinned_rows[config]
    after = po.reshaken(before, po.config_path(config))
    _bit_for_bit([r["trial_status"] for r in before], [r["trial_status"] for r in after])
    agreement = eq.label_agreement(before, after, THRESHOLD)
    assert agreement["ok"], f"labels of the same grasps disagree beyond chance: {agreement}"


def test_learning_records_are_pinned():
    before = _pinned("learning.json")
    after = po.learning_records()
    assert len(after["summary"]) == len(before["summary"]) > 0
    _bit_for_bit(before, after)
    _equivalent(before, after, eq.LEARNING_RTOL, eq.LEARNING_ATOL)


def test_objects_derived_physics_are_pinned():
    before = _pinned("physics.json")["objects"]
    after = po.object_physics(list(before))
    assert all(v["model_xml_as_built"] for v in after.values())
    _bit_for_bit(before, after)
    _equivalent(before, after, eq.OBJECT_RTOL)


def test_scores_of_pinned_closed_states_are_pinned():
    states = _pinned("physics.json")["closed_states"]
    assert {s["hand"] for s in states} == {"barrett", "parallel_jaw"}
    before = [s["score"] for s in states]
    after = po.rescored(states)
    _bit_for_bit(before, after)
    _equivalent(before, after, eq.SCORE_RTOL, eq.SCORE_ATOL)


def test_quasi_static_contacts_are_pinned():
    before = _pinned("physics.json")["static"]
    after = po.static_physics(list(before["object_pinch"]))
    assert len(before["validation"]) == 21
    _bit_for_bit(before, after)
    _equivalent(before, after, eq.STATIC_RTOL)


# -- the comparisons themselves -------------------------------------------------------------------


def test_the_comparison_sees_a_changed_cell():
    rows = _pinned("rows.json")["pinned"]
    moved = json.loads(json.dumps(rows))
    moved[1]["energy_contact"] = moved[1]["energy_contact"] + 1e-12
    assert _differences(rows, moved) == [
        f"[1].energy_contact: before {rows[1]['energy_contact']!r}, "
        f"after {moved[1]['energy_contact']!r}"]


def test_the_tolerances_see_a_real_change_and_pass_noise():
    score = _pinned("physics.json")["closed_states"][0]["score"]
    noisy = json.loads(json.dumps(score))
    noisy["energies"]["contact"] *= 1 + 1e-12
    assert eq.close_differences(score, noisy, eq.SCORE_RTOL, eq.SCORE_ATOL) == []
    moved = json.loads(json.dumps(score))
    moved["energies"]["contact"] *= 1 + 1e-5
    assert eq.close_differences(score, moved, eq.SCORE_RTOL, eq.SCORE_ATOL) == [
        f".energies.contact: before {score['energies']['contact']!r}, "
        f"after {moved['energies']['contact']!r}"]
    static = {"pinch": 1.8353}
    assert eq.close_differences(static, {"pinch": 1.8353 * 1.005}, eq.STATIC_RTOL) == []
    assert eq.close_differences(static, {"pinch": 1.8353 * 1.1}, eq.STATIC_RTOL) != []


def _run(grasp_id, held, n=5):
    return {"grasp_id": grasp_id, "trial_status": ["success"] * held + ["failure"] * (n - held)}


def test_label_agreement_passes_chance_and_refuses_a_shift():
    # twenty grasps that hold 5/5 or 0/5: a flip of a label is not chance
    before = [_run(f"g{i}", 5 if i % 2 else 0) for i in range(20)]
    assert eq.label_agreement(before, before, 0.8)["ok"]
    one = [_run(f"g{i}", 0 if i == 1 else (5 if i % 2 else 0)) for i in range(20)]
    one_flip = eq.label_agreement(before, one, 0.8)
    assert one_flip["disagreements"] == 1 and one_flip["ok"]  # the "plus one" allowance
    shifted = [_run(f"g{i}", 0) for i in range(20)]
    result = eq.label_agreement(before, shifted, 0.8)
    assert result["disagreements"] == 10 and not result["ok"]
    # marginal grasps (4 of 5 against 3 of 5) may disagree: their chance is near even
    marginal = [_run(f"g{i}", 4) for i in range(20)]
    other = [_run(f"g{i}", 3 if i % 4 == 0 else 4) for i in range(20)]
    assert eq.label_agreement(marginal, other, 0.8)["ok"]
    missing = eq.label_agreement(before, before[:19], 0.8)
    assert missing["missing"] == 1 and not missing["ok"]  # a grasp not run again is refused


def test_base_rate_agreement_refuses_a_shift_beyond_sampling_error():
    before = [{"label": i % 4 != 0} for i in range(40)]  # 0.75
    assert eq.base_rate_agreement(before, before)["ok"]
    assert eq.base_rate_agreement(before, [{"label": i % 5 != 0} for i in range(40)])["ok"]
    assert not eq.base_rate_agreement(before, [{"label": i % 4 == 0} for i in range(40)])["ok"]
