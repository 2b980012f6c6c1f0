import shutil

import numpy as np
import pytest
from scipy.linalg import expm

from arm_drake.design.controller import design_report_controller
from arm_drake.errors import ModelError
from arm_drake.experiments.metrics import PAIRS, exact_step_metrics
from arm_drake.experiments.simulate import run_step, simulate_all
from arm_drake.model import report_data
from arm_drake.model.linearize import linear_model
from arm_drake.systems.diagrams import MakeClosedLoopDiagram
from arm_drake.systems.graphviz import export_graphviz

#: Metrics from 1 ms logs (linear interpolation) vs the exact response.
SETTLING_TOL_S = 2e-3
OVERSHOOT_TOL_PP = 1e-3


@pytest.fixture(scope="module")
def eq15(eq15_model, eq15_design):
    return eq15_model, eq15_design


@pytest.fixture(scope="module")
def equilibrium(cfg):
    m = linear_model(cfg, "drake", "equilibrium")
    return m, design_report_controller(m, report_data.EQ19_ALPHA)


def _names(diagram):
    """Names of every system, nested diagrams included."""
    out = []
    for s in diagram.GetSystems():
        out.append(s.get_name())
        if hasattr(s, "GetSystems"):
            out += _names(s)
    return out


def test_every_system_is_named(eq15, equilibrium, cfg):
    m, c = eq15
    me, ce = equilibrium
    for cd in (MakeClosedLoopDiagram(m, c.sf, plant="linear"), MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L, observer_form="compensator"),
               MakeClosedLoopDiagram(me, ce.sf, plant="nonlinear", arm=cfg.arm),
               MakeClosedLoopDiagram(me, ce.sf, plant="nonlinear", arm=cfg.arm, L=ce.L, observer_form="compensator")):
        names = _names(cd.diagram)
        assert all("@" not in n and not n.startswith("drake/") for n in names), names
        assert len(set(names)) == len(names)
        assert cd.diagram.HasInputPort("torque_disturbance")
        assert {"prescaler_G", "feedback_minus_K", "output_C"} <= set(names)
        # the disturbance: an adder before a linear plant, the arm's generalized force on the nonlinear one
        assert ("to_plant_generalized_force" if cd.loop.plant_kind == "nonlinear" else "torque_disturbance_sum") in names
        assert cd.diagram.HasInputPort("reference") and cd.diagram.HasOutputPort("actuation")


def test_state_feedback_logs_match_exact_response(eq15):
    m, c = eq15
    cd = MakeClosedLoopDiagram(m, c.sf, plant="linear")
    sim = simulate_all(cd, 1.0, 6.0)
    ex = exact_step_metrics(*c.sf.closed_loop(m.A, m.B), m.C, np.eye(3))
    for p in PAIRS:
        assert abs(sim.metrics[p].settling_time_s - ex[p].settling_time_s) < SETTLING_TOL_S, p
        assert abs(sim.metrics[p].overshoot_pct - ex[p].overshoot_pct) < OVERSHOOT_TOL_PP, p
    # on the printed matrices with the printed best poles all 9 pairs meet the spec
    assert all(v.overshoot_pct <= 5 and v.settling_time_s <= 3 for v in sim.metrics.values())
    for k in (1, 2, 3):
        assert abs(sim.metrics[(k, k)].settling_time_s - report_data.FIG2[(k, k)][1]) / report_data.FIG2[(k, k)][1] < 0.05
    assert all(v > 0 for v in sim.peak_u.values())


def test_observer_with_exact_initial_estimate_equals_state_feedback(eq15):
    m, c = eq15
    sf, obc = MakeClosedLoopDiagram(m, c.sf, plant="linear"), MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L, observer_form="compensator")
    for i in (1, 2, 3):
        a, b = run_step(sf, i, 1.0, 4.0), run_step(obc, i, 1.0, 4.0)
        assert np.max(np.abs(a.y - b.y)) < 1e-6
        assert np.max(np.abs(a.u - b.u)) < 1e-6
        assert np.max(np.abs(b.x_hat - b.x)) < 1e-6


def test_estimation_error_decays_at_observer_poles(eq15):
    m, c = eq15
    obc = MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L, observer_form="compensator")
    e0 = np.array([0.05, -0.03, 0.02, 0.1, 0.0, -0.1])
    run = run_step(obc, 1, 1.0, 1.0, estimation_error=e0)
    e = run.x_hat - run.x
    ALC = m.A - c.L @ m.C
    pred = np.stack([expm(ALC * t) @ e0 for t in run.t[::50]], axis=1)
    assert np.max(np.abs(e[:, ::50] - pred)) < 1e-6
    # the slowest observer pole is -25 1/s: after 1 s the error is down by ~e^-25
    assert np.max(np.abs(e[:, -1])) < 1e-9


def test_nonlinear_zero_reference_holds_equilibrium(equilibrium, cfg):
    m, c = equilibrium
    for cd in (MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm),
               MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm, L=c.L, observer_form="compensator")):
        run = run_step(cd, 1, 0.0, 2.0)
        assert np.max(np.abs(run.x - cd.loop.x0[:, None])) < 1e-9
        assert np.allclose(run.u, cd.loop.u0[:, None], atol=1e-8)


def test_nonlinear_steps_settle(equilibrium, cfg):
    m, c = equilibrium
    ex = exact_step_metrics(*c.sf.closed_loop(m.A, m.B), m.C, np.eye(3))
    for cd in (MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm),
               MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm, L=c.L, observer_form="compensator")):
        sim = simulate_all(cd, 0.05, 5.0)
        for k in (1, 2, 3):
            assert sim.metrics[(k, k)].steady_state_error < 0.01, (cd.name, k)
            assert sim.metrics[(k, k)].settled
            # small steps: the nonlinear arm behaves like its linearization
            assert abs(sim.metrics[(k, k)].settling_time_s - ex[(k, k)].settling_time_s) < 0.05


def test_nonlinear_plant_needs_equilibrium_design(eq15, cfg):
    m, c = eq15
    with pytest.raises(ModelError, match=r"model: the nonlinear plant needs a controller designed at an equilibrium"):
        MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm)
    with pytest.raises(ModelError, match=r"plant: expected one of linear, nonlinear"):
        MakeClosedLoopDiagram(m, c.sf, plant="rigid")


def test_torque_disturbance_input_acts(eq15):
    m, c = eq15
    cd = MakeClosedLoopDiagram(m, c.sf, plant="linear")
    run = run_step(cd, 1, 0.0, 3.0, disturbance=[0.5, 0.0, 0.0])
    # a constant torque on a proportional loop leaves a steady offset
    assert np.max(np.abs(run.y[:, -1])) > 1e-4


def test_graphviz_export(eq15, tmp_path, monkeypatch):
    m, c = eq15
    cd = MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L, observer_form="compensator")
    info = export_graphviz(cd.diagram, tmp_path / "obc")
    text = (tmp_path / "obc.dot").read_text()
    assert "luenberger_observer" in text and "prescaler_G" in text
    # without graphviz: the .dot alone, and a note saying why there is no SVG
    monkeypatch.setattr(shutil, "which", lambda name: None)
    info = export_graphviz(cd.diagram, tmp_path / "nodot")
    assert info["svg"] is None and "graphviz 'dot' not on PATH" in info["note"]


def test_graphviz_export_renders_the_svg(eq15, tmp_path, graphviz):
    m, c = eq15
    cd = MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L, observer_form="compensator")
    info = export_graphviz(cd.diagram, tmp_path / "obc")
    assert info["note"] == "" and info["svg"].read_text().lstrip().startswith(("<?xml", "<svg"))
    assert "luenberger_observer" in info["svg"].read_text()


def test_loggers_on_request_record_what_the_dense_output_gives(eq15_model, eq15_design):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from arm_drake.systems.closed_loop import AddClosedLoop
    from arm_drake.systems.sources import AddLoggers
    from arm_drake.systems.controllers import MakeStateFeedbackController

    builder = DiagramBuilder()
    ctrl = MakeStateFeedbackController(eq15_design.sf, np.zeros(6), np.zeros(3))
    loop = AddClosedLoop(builder, ctrl, plant="linear", model=eq15_model)
    builder.ExportInput(loop.reference, "reference")
    builder.ExportInput(loop.torque_disturbance, "torque_disturbance")
    logs = AddLoggers(builder, loop, 0.01)
    diagram = builder.Build()
    assert set(logs) == {"output", "actuation", "state"} and logs["output"].get_name() == "log_output"
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.GetInputPort("reference").FixValue(ctx, [0.0, 1.0, 0.0])
    diagram.GetInputPort("torque_disturbance").FixValue(ctx, np.zeros(3))
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.AdvanceTo(2.0)
    log = logs["output"].FindLog(ctx)
    dense = run_step(MakeClosedLoopDiagram(eq15_model, eq15_design.sf, plant="linear"), 2, 1.0, 2.0, log_period=0.01)
    assert np.allclose(log.data(), dense.y, atol=1e-7)
    # the reference is an input: u = G r - K x at t = 0 is G r
    assert np.allclose(logs["actuation"].FindLog(ctx).data()[:, 0], eq15_design.sf.G @ [0.0, 1.0, 0.0])


def test_torque_limits_saturate_the_applied_torque(cfg):
    import copy

    from arm_drake.experiments.closed_loops import build_for
    from arm_drake.experiments.simulate import simulate_steps
    from arm_drake.model.plant import MakeArmPlant

    free = simulate_steps(build_for(cfg, "sf", "nonlinear"), cfg)
    limited_cfg = copy.deepcopy(cfg)
    limited_cfg.arm.effort_limits = [9.0, 9.0, 3.0]  # joint 1 holds 7.36 N m of gravity; the step asks more
    cd = build_for(limited_cfg, "sf", "nonlinear")
    assert cd.diagram.HasOutputPort("applied_actuation")
    names = [s.get_name() for s in cd.diagram.GetSystems()]
    assert "torque_saturation" in names
    res = simulate_steps(cd, limited_cfg)
    assert free.limits is None and res.limits["saturated"]
    for run in res.runs:
        assert np.all(np.abs(run.u_applied) <= np.array([9.0, 9.0, 3.0])[:, None] + 1e-12)
    assert np.max(np.abs(res.runs[0].u[0])) > 9.0  # the controller asked joint 1 for more than its limit
    assert res.limits["time_saturated_s"][0] > 0 and res.limits["peak_applied_Nm"][0][0] == pytest.approx(9.0)
    # the Saturation is the one place the limits act: the plant's actuators are unlimited (no <limit effort>)
    plant = MakeArmPlant(limited_cfg.arm)
    assert [plant.GetJointActuatorByName(f"motor{i}_actuator").effort_limit() for i in (1, 2, 3)] == [np.inf] * 3


@pytest.mark.parametrize("controller, exact", [("!PolePlacement {}", False), ("!ComputedTorque {}", True)])
def test_the_applied_torque_of_a_limited_loop_is_the_saturation_port_at_every_sample(controller, exact):
    # u_applied is taken as u clipped to the limits; the same run with the diagram's Saturation port evaluated
    # at every sample (the general path) must give it: bit for bit where u itself came from the diagram
    # (computed torque), to rounding where u came from the affine law's product on the samples
    import dataclasses

    from arm_drake.config import load_scenario
    from arm_drake.experiments.closed_loops import build_for

    s = load_scenario(text=f"arm: {{effort_limits: [9.0, 9.0, 3.0]}}\ndesign: {{controller: {controller}}}")
    cd = build_for(s, "sf", "nonlinear")
    assert cd.loop.applied_is_limited_actuation
    fast = run_step(cd, 1, amplitude=0.3, t_final=1.0)
    cd.loop = dataclasses.replace(cd.loop, applied_is_limited_actuation=False)
    general = run_step(cd, 1, amplitude=0.3, t_final=1.0)
    assert np.array_equal(fast.x, general.x) and np.array_equal(fast.u, general.u)
    assert np.any(np.abs(general.u_applied) >= np.array([9.0, 9.0, 3.0])[:, None])  # the limits are reached
    if exact:
        assert np.array_equal(fast.u_applied, general.u_applied)
    else:
        assert np.allclose(fast.u_applied, general.u_applied, rtol=1e-12, atol=1e-12)


def test_a_loop_with_a_torque_insert_evaluates_its_applied_torque(equilibrium, cfg):
    # an insert between the command and the limits: the applied torque is not the clipped command
    from pydrake.systems.primitives import MatrixGain

    m, c = equilibrium

    def halve(builder, port):
        gain = builder.AddNamedSystem("halve", MatrixGain(0.5 * np.eye(3)))
        builder.Connect(port, gain.get_input_port())
        return gain.get_output_port()

    limits = np.array([4.0, 4.0, 1.0])
    cd = MakeClosedLoopDiagram(m, c.sf, plant="nonlinear", arm=cfg.arm, torque_limits=limits, inserts=[halve])
    assert not cd.loop.applied_is_limited_actuation
    run = run_step(cd, 1, amplitude=0.05, t_final=0.5)
    assert np.allclose(run.u_applied, np.clip(0.5 * run.u, -limits[:, None], limits[:, None]), rtol=1e-9, atol=1e-9)
    assert not np.allclose(run.u_applied, np.clip(run.u, -limits[:, None], limits[:, None]))


def test_a_loop_on_an_estimate_is_named_as_such(eq15):
    # with L the law runs on the observer's estimate: its name says so, not "state_feedback_linear" alone
    m, c = eq15
    assert MakeClosedLoopDiagram(m, c.sf, plant="linear").name == "state_feedback_linear"
    assert MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L).name == "state_feedback_with_estimator_linear"
    assert MakeClosedLoopDiagram(m, c.sf, plant="linear", L=c.L,
                                 observer_form="compensator").name == "observer_compensator_linear"
