"""The report's gains with gravity compensated at the current pose.

``u = g(q) + G r - K (x - x0)``: the pole placement design of the operating
point, but the constant holding torque u0 = g(q0) replaced by Drake's
``InverseDynamics`` in gravity-compensation mode on the arm's own plant, so a
large motion does not leave the arm carrying the wrong pose's gravity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain

from ...config import GravityCompensated, PolePlacement
from ...design.placement import StateFeedbackDesign, prescaler
from ...errors import ModelError
from ...model.plant import MakeArmPlant, arm_indexing
from ..controllers import MakeStateFeedbackController
from .pole_placement import design as pole_placement_design
from .registry import ControllerKind


def without_gravity_stiffness(A) -> np.ndarray:
    """A with its lower-left block (-M^-1 dg/dq at rest) zeroed: the linear model once g(q) is cancelled."""
    A0 = np.array(A, dtype=float)
    A0[3:, :3] = 0.0
    return A0


@dataclass(frozen=True, kw_only=True)
class GravityCompensatedDesign(StateFeedbackDesign):
    """The report's K with gravity cancelled: its loop is A0 - B K (``poles``), not A - B K."""

    def loop_poles(self, A, B) -> np.ndarray:
        """The loop's poles once g(q) is cancelled: eig(A0 - B K), A0 without the gravity stiffness."""
        return np.linalg.eigvals(without_gravity_stiffness(A) - np.asarray(B, dtype=float) @ self.K)


def design(model, spec: GravityCompensated):
    """The report's pole-placement K; G and the poles of the loop it makes once gravity is compensated.

    With g(q) cancelled the linear model loses its gravity stiffness (the lower-left block of A, -M^-1 dg/dq
    at rest): the loop is A0 - B K with that block zeroed, and G = inv(dcgain) is taken on it, so the arm
    comes to rest on the reference (the report's G, made for A - B K, would leave an offset).
    """
    base = pole_placement_design(model, PolePlacement(alpha=list(spec.alpha)))
    Acl = without_gravity_stiffness(model.A) - np.asarray(model.B) @ base.K
    return GravityCompensatedDesign(K=base.K, G=prescaler(Acl, model.B, model.C), poles=np.linalg.eigvals(Acl),
                                    alpha=base.alpha, placement=base.placement + ", gravity compensated at the "
                                    "current pose")


def MakeGravityCompensatedController(design, *, x0, arm, name: str = "gravity_compensated"):
    """``u = g(q) + G r - K (x - x0)``; inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s]; output ``actuation`` [N m].

    ``g(q)`` is Drake's ``InverseDynamics`` (gravity compensation) on a plant of ``arm``, evaluated at the
    measured state (report order in, report order out).
    """
    if arm is None:
        raise ModelError("arm: gravity compensation builds the arm's own plant; expected the arm's parameters")
    plant = MakeArmPlant(arm)
    S = arm_indexing(plant).state_selector
    builder = DiagramBuilder()
    law = builder.AddNamedSystem("state_feedback", MakeStateFeedbackController(design, x0, np.zeros(3)))
    to_plant = builder.AddNamedSystem("state_to_plant_order", MatrixGain(S.T))
    gravity = builder.AddNamedSystem("gravity_compensation", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(to_plant.get_output_port(), gravity.get_input_port_estimated_state())
    to_report = builder.AddNamedSystem("gravity_to_report_order", MatrixGain(S[3:, plant.num_positions():]))
    builder.Connect(gravity.get_output_port_generalized_force(), to_report.get_input_port())
    total = builder.AddNamedSystem("torque_sum", Adder(2, 3))
    builder.Connect(law.GetOutputPort("actuation"), total.get_input_port(0))
    builder.Connect(to_report.get_output_port(), total.get_input_port(1))
    builder.ExportInput(law.GetInputPort("reference"), "reference")
    builder.ExportInput(law.GetInputPort("estimated_state"), "estimated_state")
    builder.ConnectInput("estimated_state", to_plant.get_input_port())  # the same exported input feeds both
    builder.ExportOutput(total.get_output_port(), "actuation")
    diagram = builder.Build()
    diagram.set_name(name)
    # InverseDynamics keeps a pointer to the plant without owning it: the controller holds the plant alive
    diagram.arm_plant = plant
    return diagram


def make_controller(design, *, C, x0, u0, torque_limits=None, arm=None):
    """:func:`MakeGravityCompensatedController`."""
    return MakeGravityCompensatedController(design, x0=x0, arm=arm)


KIND = ControllerKind(name="gravity_compensated", schema=GravityCompensated, design=design,
                      make_controller=make_controller, affine=False, needs_arm=True)
