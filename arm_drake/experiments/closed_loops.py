"""The scenario's closed loops, designed and built: what ``simulate`` and the scripts run.

The sections of a scenario that bear on a loop are applied here, in one place:
:func:`loop_sections` gives the :func:`~arm_drake.MakeClosedLoopDiagram`
keywords they set (``arm.effort_limits`` as torque limits on the nonlinear
arm, ``implementation`` as a sampled controller), and :func:`check_sections`
refuses, in one line naming the section, a section set for a command that
does not honour it. Every command and the API's convenience functions call
both before any work.
"""

from __future__ import annotations

import dataclasses

from ..errors import ConfigError, ModelError
from ..model.linearize import linear_model
from ..systems.diagrams import REPORT_DIAGRAMS, ControlDiagram, MakeReportDiagram
from ..systems.kinds import design_controller, sampled_design


#: What each command does with a loop section it does not apply, when the section is set: the reason.
_NOT_HONOURED = {
    "implementation": {
        "compare": "draws the report's continuous Fig5",
        "reproduce": "reproduces the report's continuous design",
        "robustness": "sweeps the continuous loop over perturbed arms",
        "experiment digital": "sweeps its own sample rates and velocity sources (section digital)",
        "experiment margins": "takes the margins of the continuous loop",
        "experiment": "runs every design's continuous controller (integral action has no sampled form)",
        "excite": "tracks its motion with a continuous controller",
    },
}
#: The commands that run no nonlinear arm, so cannot apply ``arm.drivetrain``: the reason.
_NO_DRIVETRAIN = {
    "compare": "draws the report's Fig5 on the linear design model",
    "search": "searches the pole patterns on the linear design model",
    "reproduce": "reproduces the report's rigid, ideal arm",
    "experiment margins": "takes the margins with the rigid design model",
    "experiment drivetrain": "sets each case's drivetrain itself (section drivetrain_experiment)",
}
#: The commands that apply ``implementation``: their loops run the sampled controller.
SAMPLED_COMMANDS = ("simulate", "animate")


def implementation_of(scenario):
    """The scenario's ``implementation`` when it samples the controller (a ``sample_period_s``), else None."""
    im = scenario.implementation
    return im if im.sample_period_s is not None else None


def check_sections(scenario, command: str, plant: str | None = None) -> None:
    """A one-line ConfigError when a section that bears on the loop is set for a command that does not apply it.

    ``arm.drivetrain`` acts on the nonlinear arm only: it is refused for the linear plant and for the
    commands that run none.

    Parameters
    ----------
    scenario : Scenario
    command : str
        ``simulate``, ``animate``, ``compare``, ``search``, ``reproduce``, ``robustness`` or ``experiment NAME``.
    plant : {"linear", "nonlinear"}, optional
        The plant the command runs, where the user chooses it.

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.load_scenario(text="implementation: {sample_period_s: 0.01}")
    >>> ad.check_sections(s, "simulate")
    >>> ad.check_sections(s, "compare")
    Traceback (most recent call last):
    ...
    arm_drake.errors.ConfigError: implementation: compare draws the report's continuous Fig5; expected implementation.sample_period_s: null (the sampled controller runs in simulate, animate and experiment digital)
    """
    if scenario.arm.drivetrain.active():
        why = _NO_DRIVETRAIN.get(command) or ("runs the linear plant, the rigid design model" if plant == "linear"
                                              else None)
        if why is not None:
            raise ConfigError(f"arm.drivetrain: {command} {why}; expected the drivetrain off (its effects act on the "
                              "nonlinear arm: simulate --plant nonlinear, the experiments, robustness)")
    sampled = implementation_of(scenario) is not None and command in SAMPLED_COMMANDS
    if scenario.arm.drivetrain.motor is not None and (sampled or command == "experiment digital"):
        # the sampled loop's log holds its hold's torque, which the motors' limits act on after it
        raise ConfigError(f"arm.drivetrain.motor: {command} runs a sampled controller, whose log records the torque "
                          "it commands, not what the motors give; expected arm.drivetrain.motor: null")
    if implementation_of(scenario) is None or command in SAMPLED_COMMANDS:
        return
    reasons = _NOT_HONOURED["implementation"]
    why = reasons.get(command) or reasons.get(command.partition(" ")[0]) or "does not run a sampled controller"
    raise ConfigError(f"implementation: {command} {why}; expected implementation.sample_period_s: null (the "
                      f"sampled controller runs in {', '.join(SAMPLED_COMMANDS)} and experiment digital)")


def loop_sections(scenario, plant: str) -> dict:
    """The keywords of :func:`~arm_drake.MakeClosedLoopDiagram` that the scenario's loop sections set.

    ``torque_limits``: ``arm.effort_limits`` on the nonlinear arm (the limits act on the absolute torque, so
    only where u is absolute); ``implementation``: the sampled controller, where one is set.
    """
    return {"torque_limits": scenario.arm.effort_limits if plant == "nonlinear" else None,
            "implementation": implementation_of(scenario)}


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
