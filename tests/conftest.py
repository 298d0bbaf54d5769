"""Shared fixtures. Tests use the real MuJoCo, CoACD and scikit-learn, never mocks."""

from __future__ import annotations

import os

import pytest

# Offscreen rendering as the Makefile sets it, also for a plain `pytest` run: a test module that
# imports mujoco before graspsim would otherwise fix MuJoCo's GL backend to GLFW.
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def user_objects(tmp_path, monkeypatch):
    """An empty user-object library for the test (``$GRASPSIM_OBJECTS_DIR``)."""
    root = tmp_path / "user_objects"
    monkeypatch.setenv("GRASPSIM_OBJECTS_DIR", str(root))
    return root


def pytest_terminal_summary(terminalreporter):
    """Say which comparison the pinned-behaviour tests ran, and why."""
    import json
    from pathlib import Path

    from graspsim.environment import bitwise_differences

    pins = Path(__file__).parent / "data" / "pinned" / "environment.json"
    changes = bitwise_differences(json.loads(pins.read_text()))
    if not changes:
        line = ("pinned outputs: compared bit for bit and by the equivalence checks (this "
                "environment is the pins')")
    else:
        line = ("pinned outputs: equivalence checks only, the bit-for-bit comparison needs the "
                "pins' environment, and this one differs: " + "; ".join(changes))
    terminalreporter.write_line(line)
