"""``graspsim score`` in-process: JSON with the four energies, epsilon, volume, eleven metrics."""

from __future__ import annotations

import json

import numpy as np

from graspsim.cli import main
from graspsim.schema import ENERGY_NAMES, METRIC_NAMES
from graspsim.sim import reference_grasp


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_score_a_reference_grasp_as_json(capsys):
    code, out, _ = run(capsys, "score", "--object", "soda_can", "--reference", "wrap", "--json")
    assert code == 0
    result = json.loads(out)
    assert list(result["energies"]) == list(ENERGY_NAMES)
    assert list(result["metrics"]) == list(METRIC_NAMES)
    assert result["gws_epsilon"] > 0.0 and result["volume"] > 0.0
    values = list(result["energies"].values()) + list(result["metrics"].values())
    assert all(np.isfinite(v) for v in values)
    assert len(result["diagnostics"]["contact_distances_mm"]) == 19


def test_score_a_grasp_file_in_text(capsys, tmp_path):
    path = tmp_path / "grasp.json"
    path.write_text(reference_grasp("soda_can", "beside").to_json())
    code, out, _ = run(capsys, "score", "--object", "soda_can", "--grasp", str(path))
    assert code == 0
    assert "contact" in out and "equilateralness" in out and "gws_epsilon -1.0000" in out


def test_bad_input_names_the_fix(capsys, tmp_path):
    code, out, err = run(capsys, "score", "--object", "soda_can", "--reference", "nope",
                         "--json")
    assert code == 2
    assert "wrap" in json.loads(out)["message"] and "wrap" in err
    path = tmp_path / "under.json"
    path.write_text(json.dumps({"object": "soda_can", "position": [0, 0, -0.03],
                                "quaternion": [1, 0, 0, 0]}))
    code, _, err = run(capsys, "score", "--object", "soda_can", "--grasp", str(path))
    assert code == 2 and "could not be closed" in err
