import pytest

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


@pytest.mark.slow
def test_figures_drawn_on_a_pool_are_the_inline_ones_byte_for_byte(tmp_path):
    from arm_drake.config import load_scenario
    from arm_drake.experiments.parallel import default_executor
    from arm_drake.experiments.suite import run_experiment
    from arm_drake.report.experiments import experiment_figures

    s = load_scenario(text="simulation: {t_final: 3.0}")
    result = run_experiment("compare-designs", s, only=("pole_placement", "lqr"))
    inline = experiment_figures(result, s, tmp_path / "inline" / "d")
    with default_executor(2) as pool:
        pooled = experiment_figures(result, s, tmp_path / "pool" / "d", executor=pool)
    assert [p.name for p in inline] == [p.name for p in pooled] and len(inline) == 10
    for a, b in zip(inline, pooled):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_figures_are_drawn_here_unless_the_executor_is_a_local_pool(tmp_path):
    # a Dask cluster's workers would write the files on their own machines: only a local pool draws them
    from concurrent.futures import ThreadPoolExecutor

    m = eq15_model()
    c = design_report_controller(m, report_data.EQ19_ALPHA)
    series = {"SF": plotting.exact_series(*c.sf.closed_loop(m.A, m.B), m.C, 3.0, n=100)}
    jobs = [(plotting.step_grid, (series, tmp_path / f"g{k}", "t"), {}) for k in range(2)]

    class Remote(ThreadPoolExecutor):
        def submit(self, *args, **kwargs):
            raise AssertionError("a figure sent to a non-local executor")

    with Remote(1) as remote:
        paths = plotting.render(jobs, remote)
    assert sorted(p.name for p in paths) == ["g0.png", "g0.svg", "g1.png", "g1.svg"]
