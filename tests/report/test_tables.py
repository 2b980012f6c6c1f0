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


def test_every_column_group_of_a_split_table_names_its_rows():
    # a digital run is named by its design, velocity source and rate: each group repeats all three
    from arm_drake.report.tables import format_table

    headers = ["design", "velocity", "rate Hz", "a long column one", "a long column two", "a long column three"]
    rows = [["pp", src, rate, 1.0, 2.0, 3.0] for src in ("ideal", "difference") for rate in (10.0, 20.0)]
    text = format_table(headers, rows, max_width=50)
    groups = text.split("\n\n")
    assert len(groups) >= 2
    for group in groups:
        lines = group.splitlines()
        assert lines[0].startswith("design") and "velocity" in lines[0] and "rate" in lines[0]
        body = [ln for ln in lines if ln.startswith("pp")]
        assert [ln.split()[:3] for ln in body] == [["pp", s, r] for s in ("ideal", "difference")
                                                   for r in ("10", "20")]


def test_rows_equal_as_printed_are_merged_under_both_names():
    from arm_drake.report.tables import merge_identical_rows

    headers, rows, merged = merge_identical_rows(["design", "a", "b"], [["lqr", 1.0, 2.0], ["pp", 1.0, 2.5],
                                                                       ["tvlqr", 1.0000000001, 2.0]])
    assert merged == 1 and rows == [["lqr = tvlqr", "1", "2"], ["pp", "1", "2.5"]]
    assert merge_identical_rows(["design", "a"], [["x", 1.0], ["y", 1.001]])[2] == 0
