"""graspsim's JSON: records with NaN as null and numpy numbers as Python ones, one writer.

Every JSON file graspsim writes for a reader other than itself (experiment records, tables,
findings, the reproduction's provenance) goes through :func:`json_ready`, so it is strict JSON
(no ``NaN`` or ``Infinity`` tokens): an undefined number is ``null``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


def json_ready(value):
    """Nested data with NaN/inf as None and numpy scalars as Python numbers (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value) -> str:
    """``value`` as strict JSON text, indented by two, with a final newline."""
    return json.dumps(json_ready(value), indent=2) + "\n"


def write_json(path: str | Path, value) -> Path:
    """Write :func:`json_text` of ``value`` to ``path`` (UTF-8); returns the path."""
    path = Path(path)
    path.write_text(json_text(value), encoding="utf-8")
    return path
