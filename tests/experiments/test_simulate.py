import numpy as np
import pytest

from arm_drake.config import scenario_from_mapping
from arm_drake.errors import ConfigError
from arm_drake.experiments.closed_loops import build_for
from arm_drake.experiments.simulate import run_step, simulate_all
from arm_drake.systems.closed_loop import MakeStateFeedbackDiagram


def test_simulation_config():
    assert scenario_from_mapping({}).simulation.t_final == 6.0
    for section, match in (({"t_final": 0}, r"simulation\.t_final: expected a value > 0, got 0"),
                           ({"log_period": "fast"}, r"simulation\.log_period: expected a number, got str"),
                           ({"horizon": 3}, r"simulation\.horizon: unknown key")):
        with pytest.raises(ConfigError, match=match):
            scenario_from_mapping({"simulation": section})


def test_run_step_validates_channel(eq15_model, eq15_design):
    cd = MakeStateFeedbackDiagram(eq15_model, eq15_design.sf)
    with pytest.raises(ValueError, match=r"input_index: expected 1, 2 or 3, got 4"):
        run_step(cd, 4)


def test_step_amplitude_scales_linearly(eq15_model, eq15_design):
    cd = MakeStateFeedbackDiagram(eq15_model, eq15_design.sf)
    a, b = run_step(cd, 2, 1.0, 2.0), run_step(cd, 2, 0.1, 2.0)
    assert np.allclose(b.y, 0.1 * a.y, atol=1e-7)  # to the integrator's accuracy (1e-9 relative, error-controlled)
    assert np.allclose(b.r[:, -1], [0, 0.1, 0])
    res = simulate_all(cd, 0.1, 3.0)
    assert res.metrics[(2, 2)].steady_state_error < 1e-6


def test_build_for_rejects_unknown_diagram(cfg):
    with pytest.raises(ValueError, match=r"diagram: expected 'sf' or 'obc', got 'pid'"):
        build_for(cfg, "pid", "linear")


def test_dense_output_metrics_match_a_tight_reference(cfg):
    # the default integrator (RK5, accuracy 1e-9, dense output) against RK5 at 1e-12:
    # settling times agree to 1e-5 s on the nonlinear arm
    import copy

    from pydrake.systems.analysis import SimulatorConfig

    from arm_drake.experiments.simulate import simulate_steps

    cd = build_for(cfg, "sf", "nonlinear")
    tight = copy.deepcopy(cfg)
    tight.simulation.simulator = SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-12, max_step_size=0.1)
    a, b = simulate_steps(cd, cfg), simulate_steps(cd, tight)
    for p in a.metrics:
        assert abs(a.metrics[p].settling_time_s - b.metrics[p].settling_time_s) < 1e-5, p
    assert a.runs[0].steps < 300 < b.runs[0].steps  # no forced 1 ms step boundaries
