"""The scenario's closed loops, designed and built: what ``simulate`` and the scripts run.

The loop sections are applied and refused by :mod:`.sections` (``loop_sections``, ``check_sections``), which
:func:`build_for` calls before any design work.
"""

from __future__ import annotations

import dataclasses

from ..config.constants import REPORT_DIAGRAMS
from ..config.schema import Scenario
from ..errors import ConfigError, ModelError
from ..model.linearize import linear_model
from ..systems.diagrams import ControlDiagram, MakeReportDiagram
from ..systems.kinds import design_controller, sampled_design
from .sections import check_sections, loop_sections


def build_for(scenario: Scenario, diagram: str, plant: str, *, source: str = "drake", alpha=None,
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
    check_sections(scenario, "simulate", plant)
    sections = loop_sections(scenario, plant)
    if diagram == "obc" and sections["implementation"] is not None:
        raise ConfigError("implementation: a sampled controller estimates its velocities itself "
                          "(implementation.velocity_source); expected --diagram sf")
    at = at or ("equilibrium" if plant == "nonlinear" else "report")
    model = linear_model(scenario, source, at)
    comp = design_controller(model, scenario.design, alpha=alpha, noise=scenario.noise)
    if sections["implementation"] is not None:
        im = sections["implementation"]
        sf = sampled_design(model, comp.sf, T=im.sample_period_s, gain=im.gain, spec=scenario.design.controller)
        comp = dataclasses.replace(comp, sf=sf)
    return MakeReportDiagram(diagram, model, comp, plant=plant, arm=scenario.arm, **sections)
