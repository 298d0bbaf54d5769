"""What an import loads: the MuJoCo-free parts stay free of MuJoCo, the public names resolve.

Each check runs in a fresh interpreter, as this test process has long imported MuJoCo.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

SIMULATOR = ("mujoco", "dm_control")


def loaded_after(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; which of SIMULATOR it left in sys.modules."""
    report = f"print(json.dumps({{m: m in sys.modules for m in {SIMULATOR!r}}}))"
    probe = f"{code}\nimport json, sys\n{report}"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", [
    "graspsim",
    "graspsim.scoring",
    "graspsim.scoring.quality",
    "graspsim.scoring.energy",
    "graspsim.scoring.metrics",
    "graspsim.assets.mesh_distance",
    "graspsim.assets.sdf",
    "graspsim.assets.barrett",
    "graspsim.learn",
    "graspsim.report",
    "graspsim.report.tables",
    "graspsim.report.thesis",
    "graspsim.jsonfile",
])
def test_the_numerical_core_imports_without_mujoco(module):
    assert loaded_after(f"import {module}") == dict.fromkeys(SIMULATOR, False)


def test_the_public_names_of_graspsim_scoring_resolve():
    code = """
import graspsim.scoring as scoring
# the submodule first: the package's ``score`` stays the function
from graspsim.scoring.score import GraspScore
assert callable(scoring.score) and scoring.score.__module__ == "graspsim.scoring.score"
missing = [name for name in scoring.__all__ if getattr(scoring, name, None) is None]
assert not missing, missing
from graspsim.scoring import SignedDistanceGrid, MeshDistance, score, grasp_quality
from graspsim.assets.sdf import SignedDistanceGrid as grid
assert SignedDistanceGrid is grid and GraspScore is scoring.GraspScore
import graspsim
assert graspsim.score is score
"""
    loaded_after(code)


def test_a_name_that_is_not_there_is_an_attribute_error():
    import graspsim.assets
    import graspsim.scoring

    for package in (graspsim.scoring, graspsim.assets):
        with pytest.raises(AttributeError, match="no attribute 'nothing'"):
            package.nothing  # noqa: B018


def test_the_public_names_of_graspsim_report_resolve():
    code = """
import graspsim.report as report
import graspsim.report.reproduce
# the submodule imported first: the package's ``reproduce`` stays the function
assert callable(report.reproduce) and report.reproduce.__module__ == "graspsim.report.reproduce"
missing = [name for name in report.__all__ if getattr(report, name, None) is None]
assert not missing, missing
from graspsim.report.tables import thesis_tables
assert report.thesis_tables is thesis_tables
"""
    loaded_after(code)
