"""Where data lives: the repository's models and objects, the user's own objects and caches."""

from __future__ import annotations

import os
from pathlib import Path

#: Root of the source tree (graspsim is installed editable from it, see the Makefile).
REPO_ROOT = Path(__file__).resolve().parent.parent
#: Robot models in the MuJoCo Menagerie layout (``models/barrett/``).
MODELS_DIR = REPO_ROOT / "models"
#: The nine built-in thesis objects, one folder each.
OBJECTS_DIR = REPO_ROOT / "objects"
#: Experiment configs and benchmarks.
EXPERIMENTS_DIR = REPO_ROOT / "experiments"


def user_objects_dir() -> Path:
    """Folder where ``graspsim objects build PATH`` puts user objects.

    ``$GRASPSIM_OBJECTS_DIR`` if set, else ``~/.local/share/graspsim/objects``.
    """
    env = os.environ.get("GRASPSIM_OBJECTS_DIR")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".local" / "share" / "graspsim" / "objects"


def user_cache_dir() -> Path:
    """Folder for caches that cannot live beside their data (an object folder that cannot be
    written keeps its distance grids in ``sdf/`` here, :func:`graspsim.assets.sdf.grid_cache_dir`).

    ``$GRASPSIM_CACHE_DIR`` if set, else ``~/.cache/graspsim``.
    """
    env = os.environ.get("GRASPSIM_CACHE_DIR")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "graspsim"
