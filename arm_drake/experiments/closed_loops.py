"""The scenario's closed loops, designed and built: what ``simulate`` and the scripts run."""

from __future__ import annotations

from ..errors import ModelError
from ..model.linearize import linear_model
from ..systems.diagrams import REPORT_DIAGRAMS, ControlDiagram, MakeReportDiagram
from ..systems.kinds import design_controller


def build_for(scenario, diagram: str, plant: str, *, source: str = "drake", alpha=None,
              at: str | None = None) -> ControlDiagram:
    """Design the scenario's controller and build the chosen loop.

    By default (``at=None``) the linear plant uses ``source`` at the report's
    point and the nonlinear plant is designed at the gravity-compensated
    equilibrium (report erratum E3).  ``alpha`` replaces the controller's pole pattern.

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

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.build_for(ad.default_scenario(), "obc", "linear", source="eq15").name
    'observer_compensator_linear'
    """
    if diagram not in REPORT_DIAGRAMS:  # before any design work
        raise ModelError(f"diagram: expected one of {', '.join(REPORT_DIAGRAMS)}, got {diagram!r}")
    at = at or ("equilibrium" if plant == "nonlinear" else "report")
    model = linear_model(scenario, source, at)
    comp = design_controller(model, scenario.design, alpha=alpha, noise=scenario.noise)
    # the limits act on the absolute torque, so only where u is absolute: the nonlinear arm
    limits = scenario.arm.effort_limits if plant == "nonlinear" else None
    return MakeReportDiagram(diagram, model, comp, plant=plant, arm=scenario.arm, torque_limits=limits)
