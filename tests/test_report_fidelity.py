"""The fidelity section: alignment by hand-solved angles, summaries of a known table, figures."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from graspsim.report import fidelity, gallery
from graspsim.rotations import mat_to_quat


def _quat_with_approach(approach) -> np.ndarray:
    z = np.asarray(approach, dtype=float) / np.linalg.norm(approach)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return mat_to_quat(np.column_stack([x, np.cross(z, x), z]))


def test_alignment_of_hand_solved_approaches():
    axes = np.eye(3)
    t = np.deg2rad(30)
    quats = [_quat_with_approach(a) for a in
             ([1, 0, 0], [0, 0, -1], [np.cos(t), np.sin(t), 0], [1, 1, 0])]
    box = fidelity.alignment_deg(quats, axes, np.array([0.2, 0.1, 0.05]))
    assert box == pytest.approx([0.0, 0.0, 30.0, 45.0], abs=1e-6)
    # a round cross-section: every direction across e1 is principal
    round_ = fidelity.alignment_deg(quats, axes, np.array([0.2, 0.066, 0.066]))
    assert round_ == pytest.approx([0.0, 0.0, 30.0, 45.0], abs=1e-6)
    across = [_quat_with_approach([0, np.cos(t), np.sin(t)]),  # in the plane across e1
              _quat_with_approach([np.sin(np.deg2rad(10)), np.cos(np.deg2rad(10)), 0])]
    assert fidelity.alignment_deg(across, axes, np.array([0.2, 0.066, 0.066])) == \
        pytest.approx([0.0, 10.0], abs=1e-6)
    assert fidelity.alignment_deg(across, axes, np.array([0.2, 0.1, 0.05]))[0] == \
        pytest.approx(30.0, abs=1e-6)


def _table(rates, objects, skew):
    n = len(rates)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return pa.table({
        "object": objects, "index": list(range(n)), "success_rate": rates,
        **{f"quaternion_{a}": q[:, k] for k, a in enumerate("wxyz")},
        "skewness": skew,
        "trial_failure_mode": [["slipped", ""] if r < 1 else ["", ""] for r in rates],
        "trial_failure_phase": [["lift", ""] if r < 1 else ["", ""] for r in rates],
    })


def test_summary_of_a_known_table():
    rates = [1.0, 0.9, 0.5, 0.0, 1.0, 0.1]
    objects = ["soda_can"] * 4 + ["water_bottle"] * 2
    s = fidelity.summarize(_table(rates, objects, [90, 90, 10, 170, 100, 45]))
    assert s["overall"]["base_rate"] == pytest.approx(3 / 6)
    assert s["overall"]["intermediate"] == pytest.approx(3 / 6)
    assert s["overall"]["zero"] == pytest.approx(1 / 6)
    assert s["per_object"]["soda_can"]["base_rate"] == pytest.approx(0.5)
    assert s["per_object"]["water_bottle"]["n"] == 2
    bands = {b["band"][:6]: b for b in s["skewness_bands"]}
    assert bands["across"]["n"] == 3 and bands["across"]["base_rate"] == pytest.approx(1.0)
    assert bands["along "]["n"] == 2 and bands["obliqu"]["n"] == 1
    assert s["failure_modes"] == {"slipped": 4} and s["failure_phases"] == {"lift": 4}
    met = {t["target"][:9]: t["met"] for t in s["targets"]}
    assert met == {"base rate": True, "every obj": True, "intermedi": False}
    assert s["targets"][1]["worst"] in ("soda_can", "water_bottle")


def test_fidelity_figure_and_gallery_pick(tmp_path):
    s = fidelity.summarize(_table([1.0, 0.0], ["soda_can", "pitcher"], [90, 90]))
    paths = fidelity.base_rate_figure(s, tmp_path / "rates")
    assert all(p.stat().st_size > 1000 for p in paths)
    objects = ["a"] * 10 + ["b"] * 3 + ["c"] * 1
    picked = gallery.pick_gallery(objects, k=6, seed=0)
    assert len(picked) == 6 and len(set(picked)) == 6
    assert {objects[i] for i in picked} == {"a", "b", "c"}
    assert picked == sorted(picked, key=lambda i: ("abc".index(objects[i]), i))
    assert picked == gallery.pick_gallery(objects, k=6, seed=0)
    assert len(gallery.pick_gallery(objects, k=50, seed=0)) == len(objects)


def test_wilson_interval_of_hand_solved_proportions():
    low, high = fidelity.wilson(8, 20)  # p = 0.4, n = 20: 0.219-0.613 (Wilson 1927)
    assert (low, high) == pytest.approx((0.2188, 0.6134), abs=1e-4)
    assert fidelity.wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12)
    assert fidelity.wilson(10, 10)[1] == pytest.approx(1.0, abs=1e-12)
