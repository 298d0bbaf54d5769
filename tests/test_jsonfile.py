"""graspsim.jsonfile: strict JSON (NaN and infinities as null, numpy numbers as Python ones)."""

import json

import numpy as np

from graspsim.jsonfile import json_ready, json_text, write_json


def test_json_ready_turns_nan_into_null():
    assert json_ready({"a": float("nan"), "b": [np.float64(1.5), np.int64(2)]}) == {
        "a": None, "b": [1.5, 2]
    }


def test_written_json_is_strict_and_ends_with_a_newline(tmp_path):
    value = {"x": (np.float32(0.5), float("inf")), 3: -float("inf")}
    text = json_text(value)
    assert text.endswith("}\n") and "Infinity" not in text and "NaN" not in text
    path = write_json(tmp_path / "v.json", value)
    assert json.loads(path.read_text(encoding="utf-8")) == {"x": [0.5, None], "3": None}
