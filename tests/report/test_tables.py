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


def test_a_wide_table_fits_the_width_by_wrapping_headers_and_splitting_columns(monkeypatch):
    from arm_drake.report.tables import format_table, terminal_width

    headers = ["design"] + [f"a long metric header number {k} with units N m/rad" for k in range(8)]
    rows = [["pole_placement", *[1.234567 * k for k in range(8)]], ["lqr", *range(8)]]
    for width in (60, 100):
        text = format_table(headers, rows, max_width=width)
        assert max(len(line) for line in text.splitlines()) <= width
        # every value is still there, each block repeats the first column
        for k in range(1, 8):
            assert f"{1.234567 * k:.6g}" in text
        assert text.count("pole_placement") == text.count("\n\n") + 1 > 1
    monkeypatch.setenv("COLUMNS", "72")
    assert terminal_width() == 72
    monkeypatch.setenv("COLUMNS", "wide")
    assert terminal_width() == 100
    # a narrow table is printed as it was
    assert format_table(["a", "b"], [[1, 2]]) == "a  b\n-  -\n1  2"
