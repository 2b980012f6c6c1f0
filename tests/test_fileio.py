import pytest

from arm_drake.fileio import atomic_open, write_text_atomic


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "out" / "r.md"
    write_text_atomic(target, "old")
    import arm_drake.fileio as R

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(R.os, "replace", boom)
    with pytest.raises(OSError):
        write_text_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in target.parent.iterdir()] == ["r.md"]


def test_atomic_open_removes_temporary_on_error(tmp_path):
    target = tmp_path / "t.csv"
    with pytest.raises(RuntimeError):
        with atomic_open(target, "w") as fh:
            fh.write("half a table")
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    with atomic_open(target, "w") as fh:
        fh.write("whole")
    assert target.read_text() == "whole"
