import dataclasses

import numpy as np
import pytest
from conftest import rel_err
from pydrake.systems.framework import OutputPortSelection
from pydrake.systems.primitives import Linearize

from arm_drake.config import OperatingPoint
from arm_drake.errors import ModelError
from arm_drake.model import report_data
from arm_drake.model.linearize import (
    linear_model,
    linearize_drake,
    linearize_symbolic,
    output_matrix,
)
from arm_drake.model.plant import MakeArmPlant


@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_symbolic_equals_drake_at_report_point(cfg, rotor_model):
    arm = cfg.arm.with_rotor_model(rotor_model)
    q0, tau0 = cfg.operating_point.q, cfg.operating_point.tau
    d = linearize_drake(arm, q0, tau0, "report")
    s = linearize_symbolic(arm, q0, tau0, "report")
    assert rel_err(s.A, d.A) < 1e-9
    assert rel_err(s.B, d.B) < 1e-9
    assert rel_err(s.f0, d.f0) < 1e-9


@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_symbolic_equals_drake_at_random_points(cfg, rotor_model):
    arm = cfg.arm.with_rotor_model(rotor_model)
    rng = np.random.default_rng(2024)
    for k in range(22):
        q0 = rng.uniform(-np.pi, np.pi, 3)
        tau0 = rng.uniform(-5, 5, 3) if k % 2 else np.zeros(3)
        d = linearize_drake(arm, q0, tau0, "report")
        s = linearize_symbolic(arm, q0, tau0, "report")
        assert rel_err(s.A, d.A) < 1e-9, (q0, tau0)
        assert rel_err(s.B, d.B) < 1e-9
        assert rel_err(s.f0, d.f0) < 1e-9
        assert np.allclose(d.u0, tau0)


def test_report_point_is_not_an_equilibrium(cfg):
    # E3: Drake's Linearize refuses the report's point with tau = 0 ...
    plant = MakeArmPlant(cfg.arm)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, cfg.operating_point.q)
    plant.get_actuation_input_port().FixValue(ctx, np.zeros(3))
    with pytest.raises(RuntimeError, match="equilibrium"):
        Linearize(plant, ctx, plant.get_actuation_input_port().get_index(), OutputPortSelection.kNoOutput, 1e-6)
    # ... and the Taylor expansion reports the drift instead of hiding it.
    m = linear_model(cfg, "drake", "report")
    assert not m.is_equilibrium()
    assert np.max(np.abs(m.f0[3:])) > 1.0
    assert np.all(m.f0[:3] == 0)


def test_equilibrium_linearization(cfg):
    m = linear_model(cfg, "drake", "equilibrium")
    s = linear_model(cfg, "symbolic", "equilibrium")
    assert m.is_equilibrium() and np.all(m.f0 == 0)
    assert rel_err(s.A, m.A) < 1e-9 and rel_err(s.B, m.B) < 1e-9
    assert np.max(np.abs(s.f0)) < 1e-12
    # u0 = g(q0) is the torque that holds the arm: links 2 and 3 horizontal (lever
    # a2 + l3 etc.), link 1 vertical.  Check against a hand statics calculation.
    a, lc, ml, mm, g0 = 0.5, 0.25, 0.5, 0.5, 9.81
    tau3 = ml * g0 * lc
    tau2 = ml * g0 * lc + (ml + mm) * g0 * a + tau3
    assert m.u0 == pytest.approx([tau2, tau2, tau3], rel=1e-12)


def test_eq15_source(cfg):
    m = linear_model(cfg, "eq15", "report")
    assert np.array_equal(m.A, report_data.EQ15_A) and np.array_equal(m.B, report_data.EQ15_B)
    assert np.array_equal(m.C, output_matrix())
    assert np.all(np.isfinite(m.f0))
    with pytest.raises(ModelError, match=r"at: the report prints Eq15 only at its own point"):
        linear_model(cfg, "eq15", "equilibrium")


def test_as_printed_source_close_to_eq15(cfg):
    m = linear_model(cfg, "symbolic-as-printed", "report")
    assert rel_err(m.A, report_data.EQ15_A) < 5e-6
    assert rel_err(m.B, report_data.EQ15_B) < 5e-6


def test_configured_torque_is_used(cfg):
    op = OperatingPoint(q=cfg.operating_point.q, tau=(1.0, 2.0, 0.5))
    c2 = dataclasses.replace(cfg, operating_point=op)
    m = linear_model(c2, "drake", "report")
    assert m.u0 == pytest.approx([1.0, 2.0, 0.5])
    assert not np.allclose(m.A, linear_model(cfg, "drake", "report").A)


def test_bad_source_and_point(cfg):
    with pytest.raises(ModelError, match=r"source: expected one of eq15, symbolic-as-printed, symbolic, drake"):
        linear_model(cfg, "matlab")
    with pytest.raises(ModelError, match=r"at: expected one of report, equilibrium"):
        linear_model(cfg, "drake", "rest")
