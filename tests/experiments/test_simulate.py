import numpy as np
import pytest

from arm_drake.config import scenario_from_mapping
from arm_drake.errors import ConfigError, SimulationError
from arm_drake.experiments.closed_loops import build_for
from arm_drake.experiments.simulate import run_step, simulate_all
from arm_drake.systems.diagrams import MakeClosedLoopDiagram


def test_simulation_config():
    assert scenario_from_mapping({}).simulation.t_final == 6.0
    for section, match in (({"t_final": 0}, r"simulation\.t_final: expected a value > 0, got 0"),
                           ({"log_period": "fast"}, r"simulation\.log_period: expected a number, got str"),
                           ({"horizon": 3}, r"simulation\.horizon: unknown key")):
        with pytest.raises(ConfigError, match=match):
            scenario_from_mapping({"simulation": section})


def test_run_step_validates_channel(eq15_model, eq15_design):
    cd = MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear")
    with pytest.raises(SimulationError, match=r"input_index: expected 1, 2 or 3, got 4"):
        run_step(cd, 4)


def test_step_amplitude_scales_linearly(eq15_model, eq15_design):
    cd = MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear")
    a, b = run_step(cd, 2, 1.0, 2.0), run_step(cd, 2, 0.1, 2.0)
    assert np.allclose(b.y, 0.1 * a.y, atol=1e-7)  # to the integrator's accuracy (1e-9 relative, error-controlled)
    assert np.allclose(b.r[:, -1], [0, 0.1, 0])
    res = simulate_all(cd, 0.1, 3.0)
    assert res.metrics[(2, 2)].steady_state_error < 1e-6


def test_build_for_rejects_unknown_diagram(cfg):
    with pytest.raises(ValueError, match=r"diagram: expected one of sf, obc, got 'pid'"):
        build_for(cfg, "pid", "linear")


def test_dense_output_metrics_match_a_tight_reference(cfg):
    # the default integrator (RK5, accuracy 1e-9, dense output) against RK5 at 1e-12:
    # settling times agree to 1e-5 s on the nonlinear arm
    import copy

    from arm_drake.config.simulation import SimulatorConfig
    from arm_drake.experiments.simulate import simulate_steps

    cd = build_for(cfg, "sf", "nonlinear")
    tight = copy.deepcopy(cfg)
    tight.simulation.simulator = SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-12, max_step_size=0.1)
    a, b = simulate_steps(cd, cfg), simulate_steps(cd, tight)
    for p in a.metrics:
        assert abs(a.metrics[p].settling_time_s - b.metrics[p].settling_time_s) < 1e-5, p
    assert a.runs[0].steps < 300 < b.runs[0].steps  # no forced 1 ms step boundaries


def test_divergence_stops_the_run_early_and_says_so(eq15_model):
    import re

    from arm_drake.design.placement import (
        design_state_feedback,
        pole_imaginary_parts,
        report_poles,
    )
    from arm_drake.errors import SimulationError

    poles = report_poles((-1.0, 7.5, 7.3), pole_imaginary_parts(eq15_model.A))
    sf = design_state_feedback(eq15_model.A, eq15_model.B, eq15_model.C, poles, allow_unstable=True)
    cd = MakeClosedLoopDiagram(eq15_model, sf, plant="linear")
    with pytest.raises(SimulationError, match=r"closed loop is unstable on its design model \(pole 1"):
        simulate_all(cd, 1.0, 60.0)
    with pytest.raises(SimulationError, match=r"diverged: a state left its initial value by more than") as info:
        run_step(cd, 1, 1.0, 600.0, divergence_bound=50.0)
    t_stop = float(re.search(r"at t = ([0-9.e+-]+) s", str(info.value)).group(1))
    assert t_stop < 10.0  # stopped when the bound was crossed, not after 600 s


def test_a_horizon_too_short_is_not_settled(cfg):
    import copy

    from arm_drake.experiments.simulate import simulate_steps

    short = copy.deepcopy(cfg)
    short.simulation.t_final = 0.01
    short.simulation.log_period = 0.001
    res = simulate_steps(build_for(short, "sf", "linear"), short)
    for p, m in res.metrics.items():
        assert not m.settled and m.settling_time_s == float("inf"), p
        assert m.as_dict()["settling_time_s"] is None


def test_u_from_the_port_equals_the_affine_shortcut(cfg):
    # a controller of any kind: u is read from the diagram's own port; for the
    # report's controllers the one-product shortcut gives the same numbers
    import dataclasses

    for kind in ("sf", "obc"):
        cd = build_for(cfg, kind, "nonlinear")
        fast = run_step(cd, 2, 0.05, 2.0, simulator_config=cfg.simulation.simulator, log_period=0.01)
        slow = run_step(dataclasses.replace(cd, affine_u=False), 2, 0.05, 2.0,
                        simulator_config=cfg.simulation.simulator, log_period=0.01)
        assert np.allclose(fast.u, slow.u, rtol=0, atol=1e-9), kind


def test_a_stop_a_library_swallowed_is_raised_again_within_a_step(eq15_model, eq15_design):
    # Ctrl-C's exception can be cleared by a library on its way (a pybind11 overload tried after a failed
    # conversion); the stop the CLI's handler recorded is raised again at the next step of the run
    import arm_drake as ad
    from arm_drake.errors import STOP

    cd = ad.MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear")
    STOP["asked"] = KeyboardInterrupt
    try:
        with pytest.raises(KeyboardInterrupt):
            ad.run_step(cd, 1, 0.1, 1.0)
    finally:
        STOP["asked"] = None
    assert ad.run_step(cd, 1, 0.1, 1.0).t[-1] == pytest.approx(1.0)  # and only while asked
    # a sampled loop on its fixed-step integrator checks between chunks of samples, not in a monitor
    from arm_drake.experiments.simulate import integrator_for

    sampled = ad.MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear",
                                       implementation=ad.Implementation(sample_period_s=0.01))
    config = integrator_for(sampled, ad.default_scenario().simulation)
    STOP["asked"] = KeyboardInterrupt
    try:
        with pytest.raises(KeyboardInterrupt):
            ad.run_step(sampled, 1, 0.1, 1.0, simulator_config=config)
    finally:
        STOP["asked"] = None
    assert ad.run_step(sampled, 1, 0.1, 1.0, simulator_config=config).t[-1] == pytest.approx(1.0)
