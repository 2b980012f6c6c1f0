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


def test_outputs_get_the_umask_mode(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        p = write_text_atomic(tmp_path / "a.txt", "x")
        assert stat.S_IMODE(p.stat().st_mode) == 0o644
        os.umask(0o077)
        q = write_text_atomic(tmp_path / "b.txt", "x")
        assert stat.S_IMODE(q.stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_figures_and_graphviz_are_byte_reproducible(tmp_path, eq15_model, eq15_design):
    import matplotlib.pyplot as plt

    from arm_drake.report.plotting import save_figure
    from arm_drake.systems.diagrams import MakeClosedLoopDiagram
    from arm_drake.systems.graphviz import export_graphviz

    for name in ("a", "b"):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [0, 1, 0.5], label="y")
        ax.legend()
        save_figure(fig, tmp_path / name)
        # a new diagram each time: Drake's system ids differ between the two
        cd = MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear", L=eq15_design.L, observer_form="compensator")
        export_graphviz(cd.diagram, tmp_path / f"{name}_graph")
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert (tmp_path / "a_graph.dot").read_bytes() == (tmp_path / "b_graph.dot").read_bytes()


def test_the_rendered_graph_is_byte_reproducible(tmp_path, eq15_model, eq15_design, graphviz):
    from arm_drake.systems.diagrams import MakeClosedLoopDiagram
    from arm_drake.systems.graphviz import export_graphviz

    for name in ("a", "b"):  # a new diagram each time: Drake's system ids differ between the two
        cd = MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear", L=eq15_design.L, observer_form="compensator")
        export_graphviz(cd.diagram, tmp_path / f"{name}_graph")
    assert (tmp_path / "a_graph.svg").read_bytes() == (tmp_path / "b_graph.svg").read_bytes()
