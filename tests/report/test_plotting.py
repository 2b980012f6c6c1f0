from arm_drake.design.controller import design_report_controller
from arm_drake.model import report_data
from arm_drake.model.linearize import eq15_model
from arm_drake.report import plotting


def test_figures_written(tmp_path):
    m = eq15_model()
    c = design_report_controller(m, report_data.EQ19_ALPHA)
    Acl, Br = c.sf.closed_loop(m.A, m.B)
    paths = plotting.step_grid({"SF": plotting.exact_series(Acl, Br, m.C, 3.0, n=200)}, tmp_path / "g", "t")
    paths += plotting.pole_map({"cl": c.sf.poles, "obs": c.observer_poles}, tmp_path / "p")
    for p in paths:
        assert p.stat().st_size > 1000
    assert (tmp_path / "g.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "p.svg").read_bytes()[:400]
