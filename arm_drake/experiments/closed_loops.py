"""The scenario's closed loops, designed and built: what ``simulate`` and the scripts run."""

from __future__ import annotations

from ..design.controller import design_controller
from ..errors import ModelError
from ..model.linearize import linear_model
from ..systems.closed_loop import ControlDiagram, MakeReportDiagram


def build_for(scenario, diagram: str, plant: str, source: str = "drake", alpha=None,
              at: str | None = None) -> ControlDiagram:
    """Design the scenario's controller and build the chosen loop.

    By default (``at=None``) the linear plant uses ``source`` at the report's
    point and the nonlinear plant is designed at the gravity-compensated
    equilibrium (report erratum E3, docs/report-errata.md).  ``alpha`` overrides a pole-placement
    controller's alpha.

    Parameters
    ----------
    scenario : Scenario
    diagram : {"sf", "obc"}
    plant : {"linear", "nonlinear"}
    source : str
        Linear model for the linear plant (the nonlinear plant's design model is Drake's).

    Returns
    -------
    ControlDiagram
    """
    if diagram not in ("sf", "obc"):
        raise ModelError(f"diagram: expected 'sf' or 'obc', got {diagram!r}")
    at = at or ("equilibrium" if plant == "nonlinear" else "report")
    model = linear_model(scenario, source, at)
    comp = design_controller(model, scenario.design, alpha, noise=scenario.noise)
    # the limits act on the absolute torque, so only where u is absolute: the nonlinear arm
    limits = scenario.arm.effort_limits if plant == "nonlinear" else None
    return MakeReportDiagram(diagram, plant, model, comp, scenario.arm, torque_limits=limits)
