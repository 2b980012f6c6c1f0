import numpy as np
import pytest

from arm_drake import report_data
from arm_drake.design import design_report_controller
from arm_drake.errors import ConfigError
from arm_drake.linearize import eq15_model
from arm_drake.simulate import SimulationConfig, build_for, run_step, simulate_all
from arm_drake.systems import MakeStateFeedbackDiagram


def test_simulation_config():
    assert SimulationConfig.from_mapping(None).t_final == 6.0
    with pytest.raises(ConfigError, match=r"simulation\.t_final: expected a value > 0, got 0"):
        SimulationConfig.from_mapping({"t_final": 0})
    with pytest.raises(ConfigError, match=r"simulation\.log_period: expected a number, got str"):
        SimulationConfig.from_mapping({"log_period": "fast"})
    with pytest.raises(ConfigError, match=r"simulation\.horizon: unknown key"):
        SimulationConfig.from_mapping({"horizon": 3})


def test_run_step_validates_channel():
    m = eq15_model()
    cd = MakeStateFeedbackDiagram(m, design_report_controller(m, report_data.EQ19_ALPHA).sf)
    with pytest.raises(ValueError, match=r"input_index: expected 1, 2 or 3, got 4"):
        run_step(cd, 4)


def test_step_amplitude_scales_linearly():
    m = eq15_model()
    cd = MakeStateFeedbackDiagram(m, design_report_controller(m, report_data.EQ19_ALPHA).sf)
    a, b = run_step(cd, 2, 1.0, 2.0), run_step(cd, 2, 0.1, 2.0)
    assert np.allclose(b.y, 0.1 * a.y, atol=1e-9)
    assert np.allclose(b.r[:, -1], [0, 0.1, 0])
    res = simulate_all(cd, 0.1, 3.0)
    assert res.metrics[(2, 2)].steady_state_error < 1e-6


def test_build_for_rejects_unknown_diagram(cfg):
    with pytest.raises(ValueError, match=r"diagram: expected 'sf' or 'obc', got 'pid'"):
        build_for(cfg, "pid", "linear")
