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
