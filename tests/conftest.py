"""Shared fixtures. Tests use the real MuJoCo, CoACD and scikit-learn, never mocks."""

from __future__ import annotations

import pytest


@pytest.fixture
def user_objects(tmp_path, monkeypatch):
    """An empty user-object library for the test (``$GRASPSIM_OBJECTS_DIR``)."""
    root = tmp_path / "user_objects"
    monkeypatch.setenv("GRASPSIM_OBJECTS_DIR", str(root))
    return root
