"""``graspsim shake`` in-process: JSON fields, grasp files, bad input."""

from __future__ import annotations

import json

import pytest

from graspsim.cli import main
from graspsim.sim import reference_grasp


@pytest.mark.slow
def test_shake_json_prints_trials_rate_label_and_statuses(capsys):
    assert main(["shake", "--object", "water_bottle", "--reference", "beside", "--trials", "2",
                 "--seed", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("trials", "success_rate", "label", "statuses", "seed", "closed"):
        assert key in out
    assert len(out["trials"]) == 2 and out["seed"] == 3
    assert out["statuses"]["failure"] == 2 and out["success_rate"] == 0.0
    assert out["label"] is False
    assert out["trials"][0]["status"] == "failure"


@pytest.mark.slow
def test_shake_a_grasp_file_with_a_config_file(tmp_path, capsys):
    grasp = tmp_path / "g.json"
    grasp.write_text(reference_grasp("soda_can", "beside").to_json())
    config = tmp_path / "shake.toml"
    config.write_text("[shake]\nlift_height = 0.1\nhold_time = 0.2\n")
    assert main(["shake", "--object", "soda_can", "--grasp", str(grasp), "--trials", "1",
                 "--config", str(config)]) == 0
    assert "success rate 0%" in capsys.readouterr().out
    # the file names its object: --object is not needed
    assert main(["shake", "--grasp", str(grasp), "--trials", "1", "--config", str(config)]) == 0
    assert "soda_can" in capsys.readouterr().out


def test_shake_refuses_bad_input_with_exit_2(tmp_path, capsys):
    assert main(["shake", "--object", "soda_can", "--reference", "nope"]) == 2
    assert "has no reference grasp 'nope'" in capsys.readouterr().err
    assert main(["shake", "--object", "sodacan", "--reference", "wrap"]) == 2
    assert "unknown object 'sodacan'" in capsys.readouterr().err
    other = tmp_path / "g.json"
    other.write_text(reference_grasp("remote", "beside").to_json())
    assert main(["shake", "--object", "soda_can", "--grasp", str(other)]) == 2
    assert "not --object 'soda_can'" in capsys.readouterr().err
    assert main(["shake", "--reference", "wrap"]) == 2
    assert "--reference wrap needs the object: pass --object NAME" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("[shake]\nshake_amplitud = 1\n")
    assert main(["shake", "--object", "soda_can", "--reference", "wrap", "--config",
                 str(bad)]) == 2
    assert "shake_amplitud" in capsys.readouterr().err
    assert main(["shake", "--object", "soda_can", "--reference", "wrap", "--trials", "0"]) == 2
