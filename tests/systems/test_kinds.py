"""The controller-kind registry: a kind defined here, in the test file only, runs end to end."""

from dataclasses import dataclass

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.config import load_scenario


@dataclass
class DoubleGainLqr:
    """LQR with its state gain doubled (a deliberately stiff controller), rho scaling R."""

    rho: float = 0.1

    def validate(self, path):
        ad.check_positive(self.rho, f"{path}.rho", "a weight")


def _design(model, spec):
    lqr = ad.lqr_gain(model.A, model.B, np.eye(6), spec.rho * np.eye(3))[0]
    K = 2.0 * lqr
    Acl = np.asarray(model.A) - np.asarray(model.B) @ K
    return ad.StateFeedbackDesign(K=K, G=ad.prescaler(Acl, model.B, model.C), poles=np.linalg.eigvals(Acl),
                                  placement="twice an LQR gain (test kind)")


@pytest.fixture
def double_lqr():
    kind = ad.register_controller_kind(ad.ControllerKind(
        name="double_lqr", schema=DoubleGainLqr, design=_design,
        entries=lambda model, spec, sf: {"rho": spec.rho}))
    try:
        yield kind
    finally:
        ad.unregister_controller_kind("double_lqr")


def test_a_kind_from_a_test_file_loads_validates_designs_simulates_and_runs_an_experiment(double_lqr):
    s = load_scenario(text="design: {controller: !DoubleGainLqr {rho: 0.2}}")
    assert isinstance(s.design.controller, DoubleGainLqr) and s.design.controller.rho == 0.2
    with pytest.raises(ad.ConfigError, match=r"design\.controller\.rho: expected a weight > 0, got -1"):
        load_scenario(text="design: {controller: !DoubleGainLqr {rho: -1}}")
    with pytest.raises(ad.ConfigError, match=r"design\.controller\.gain: unknown key; expected one of rho"):
        load_scenario(text="design: {controller: !DoubleGainLqr {gain: 1}}")

    # simulate: the kind's design, its default (affine) controller, on the nonlinear arm
    model = ad.linear_model(s, "drake", "equilibrium")
    comp = ad.design_controller(model, s.design, noise=s.noise)
    assert comp.sf.kind == "double_lqr"
    full = ad.lqr_gain(model.A, model.B, np.eye(6), 0.2 * np.eye(3))[0]
    assert np.allclose(comp.sf.K, 2.0 * full)  # its own design, not a built-in one
    res = ad.simulate_steps(ad.build_for(s, "sf", "nonlinear"), s)
    assert res.metrics[(1, 1)].settled and abs(res.metrics[(1, 1)].steady_state_error) < 0.05

    # an experiment that runs every design runs it, with its JSON entries
    out = ad.run_experiment("disturbance", s).payload
    names = [d["name"] for d in out["designs"]]
    assert names == list(ad.controller_kinds()) and names[-1] == "double_lqr"
    mine = out["designs"][-1]
    assert mine["kind"] == "double_lqr" and mine["rho"] == 0.2 and "test kind" in mine["placement"]
    # stiffer than the plain LQR: a smaller deviation under the same disturbance
    lqr = out["designs"][1]
    assert max(mine["disturbance"]["peak_deviation_rad"]) < max(lqr["disturbance"]["peak_deviation_rad"])

    # and the sweep accepts its name
    s.robustness.designs = ["double_lqr"]
    ad.validate(s)


def test_unregistered_kinds_are_config_errors(double_lqr):
    ad.unregister_controller_kind("double_lqr")
    with pytest.raises(ad.ConfigError, match=r"design\.controller: unknown kind !DoubleGainLqr; expected one of "
                                             r"!PolePlacement, !Lqr, !Decoupling, !Integral"):
        load_scenario(text="design: {controller: !DoubleGainLqr {}}")
    s = ad.default_scenario()
    s.design.controller = DoubleGainLqr()  # set from Python, never registered: a ConfigError, not AttributeError
    with pytest.raises(ad.ConfigError, match=r"design\.controller: unknown kind DoubleGainLqr; expected one of"):
        ad.validate(s)
    s = ad.default_scenario()
    s.robustness.designs = ["double_lqr"]
    with pytest.raises(ad.ConfigError, match=r"robustness\.designs\[0\]: expected one of pole_placement, lqr, "
                                             r"decoupling, integral, computed_torque, gravity_compensated, gain_scheduled, time_varying_lqr, got 'double_lqr'"):
        ad.validate(s)
    with pytest.raises(ad.ConfigError, match=r"kind: expected one of pole_placement, lqr, decoupling, integral, "
                                             r"computed_torque, gravity_compensated, gain_scheduled, time_varying_lqr, got 'double_lqr'"):
        ad.controller_kind("double_lqr")


def test_a_schema_without_validate_is_refused():
    @dataclass
    class NoCheck:
        pass

    with pytest.raises(TypeError, match=r"no_check: a controller schema is a dataclass with validate"):
        ad.register_controller_kind(ad.ControllerKind(name="no_check", schema=NoCheck, design=_design))
    assert "no_check" not in ad.controller_kinds()


def test_every_builtin_kind_declares_its_controller_and_poles(cfg):
    model = ad.linear_model(cfg, "drake", "equilibrium")
    for name in ad.controller_kinds():
        sf = ad.design_state_feedback_of(model, ad.spec_for(name, cfg))
        assert sf.kind == name
        ctrl, affine = ad.MakeControllerFor(sf, C=model.C, x0=model.x0, u0=model.u0, arm=cfg.arm)
        assert ctrl.HasInputPort("reference") and ctrl.HasInputPort("estimated_state") and ctrl.HasOutputPort("actuation")
        assert affine is ad.controller_kind(name).affine
        poles = ad.closed_loop_poles(model, sf)
        assert np.all(poles.real < 0), name


def test_a_plain_diagram_is_a_domain_error(cfg):
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    builder = DiagramBuilder()
    builder.AddSystem(ConstantVectorSource([0.0]))
    with pytest.raises(ad.SimulationError, match=r"diagram: expected a ControlDiagram \(from "
                                                 r"arm_drake.MakeClosedLoopDiagram\), got Diagram"):
        ad.simulate_steps(builder.Build(), cfg)
