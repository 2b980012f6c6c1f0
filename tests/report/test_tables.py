import json

import numpy as np
import pytest

from arm_drake.report.tables import complex_pairs, format_table, to_json


def test_json_rejects_nan():
    with pytest.raises(ValueError, match="non-finite"):
        to_json({"x": np.array([1.0, np.nan])})


def test_json_converts_numpy():
    out = json.loads(to_json({"a": np.eye(2), "n": np.int64(3), "b": np.bool_(True)}))
    assert out == {"a": [[1.0, 0.0], [0.0, 1.0]], "n": 3, "b": True}
    assert complex_pairs([1 + 2j]) == [[1.0, 2.0]]


def test_markdown_table():
    t = format_table(["a", "b"], [[1, 2.5]], markdown=True)
    assert t.splitlines() == ["| a | b |", "|---|---|", "| 1 | 2.5 |"]
