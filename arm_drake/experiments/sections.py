"""The scenario's loop sections, applied and refused in one place (light: no Drake, so a command refuses a
section before anything heavy is imported).

:func:`loop_sections` gives the :func:`~arm_drake.MakeClosedLoopDiagram` keywords the sections set
(``arm.effort_limits`` as torque limits on the nonlinear arm, ``implementation`` as a sampled controller), and
:func:`check_sections` refuses, in one line naming the section, a section set for a command that does not
declare it (an experiment declares the sections it applies where it is registered, the other commands in
:data:`COMMAND_SECTIONS`). Every command and the API's convenience functions call both before any work.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config.schema import Scenario
from ..errors import ConfigError
from .registry import experiment


@dataclass(frozen=True)
class Sections:
    """What a command applies of the loop sections (:data:`LOOP_SECTIONS`), and why it does not apply the others.

    An experiment declares the same on its :class:`~arm_drake.experiments.registry.Experiment` (``sections``,
    ``refuses``); a section that a command or experiment does not declare is refused when it is set.
    """

    applies: tuple = ()
    refuses: dict = field(default_factory=dict)


def implementation_of(scenario: Scenario):
    """The scenario's ``implementation`` when it samples the controller (a ``sample_period_s``), else None."""
    im = scenario.implementation
    return im if im.sample_period_s is not None else None


#: What the commands that are not experiments apply (the experiments declare theirs where they are registered).
#: The remedies a loop composes around its kind (``design.friction_compensation``,
#: ``design.disturbance_observer``, ``implementation.encoders``).
REMEDIES = ("design.friction_compensation", "design.disturbance_observer", "implementation.encoders")

COMMAND_SECTIONS = {
    "simulate": Sections(("arm.drivetrain", "implementation", "arm.effort_limits", *REMEDIES)),
    "animate": Sections(("arm.drivetrain", "implementation", "arm.effort_limits", *REMEDIES)),
    "robustness": Sections(("arm.drivetrain",), {
        "implementation": "sweeps the continuous loop over perturbed arms",
        "arm.effort_limits": "sweeps the loop without torque limits (they would hide the parameter errors' effect)"}),
    "excite": Sections(("arm.drivetrain", "arm.effort_limits"),
                       {"implementation": "tracks its motion with a continuous controller"}),
    "compare": Sections((), {"implementation": "draws the report's continuous Fig5",
                             "arm.drivetrain": "draws the report's Fig5 on the linear design model",
                             "arm.effort_limits": "draws the report's Fig5 on the linear design model"}),
    "search": Sections((), {"arm.drivetrain": "searches the pole patterns on the linear design model",
                            "arm.effort_limits": "searches the pole patterns on the linear design model"}),
    "reproduce": Sections((), {"implementation": "reproduces the report's continuous design",
                               "arm.drivetrain": "reproduces the report's rigid, ideal arm",
                               "arm.effort_limits": "reproduces the report's arm, which has no torque limits"}),
}


def _sampled_where() -> str:
    runs = [c for c, d in COMMAND_SECTIONS.items() if "implementation" in d.applies]
    return f"{', '.join(runs)} and experiment digital"


#: The loop sections: whether the scenario sets it, what a refusal expects instead, and why a command that
#: declares nothing of it refuses it.
LOOP_SECTIONS = {
    "arm.drivetrain": (lambda s: s.arm.drivetrain.active(),
                       lambda: "expected the drivetrain off (its effects act on the nonlinear arm: simulate --plant "
                               "nonlinear, the experiments, robustness)", "does not apply it"),
    "implementation": (lambda s: implementation_of(s) is not None,
                       lambda: "expected implementation.sample_period_s: null (the sampled controller runs in "
                               f"{_sampled_where()})", "does not run a sampled controller"),
    "arm.effort_limits": (lambda s: s.arm.effort_limits is not None,
                          lambda: "expected arm.effort_limits: null (the torque limits act on the nonlinear arm "
                                  "in simulate, animate, excite and the experiments that declare them)",
                          "does not apply them"),
    "design.friction_compensation": (lambda s: s.design.friction_compensation is not None,
                                     lambda: "expected design.friction_compensation: null (it runs in simulate and "
                                             "animate; experiment drivetrain runs drivetrain_experiment.remedies)",
                                     "does not apply it"),
    "design.disturbance_observer": (lambda s: s.design.disturbance_observer is not None,
                                    lambda: "expected design.disturbance_observer: null (it runs in simulate and "
                                            "animate; experiment drivetrain runs drivetrain_experiment.remedies)",
                                    "does not apply it"),
    "implementation.encoders": (lambda s: s.implementation.encoders != "motor",
                                lambda: "expected implementation.encoders: motor (the encoders' side acts on the "
                                        "drivetrain in simulate and animate; experiment drivetrain runs "
                                        "drivetrain_experiment.remedies)",
                                "does not apply it"),
}
#: Why the linear plant refuses a section that acts on the nonlinear arm only.
_NONLINEAR_ONLY = {"arm.drivetrain": "runs the linear plant, the rigid design model",
                   "design.friction_compensation": "runs the linear plant, the frictionless design model",
                   "implementation.encoders": "runs the linear plant, whose joints are rigid (no side to choose)",
                   "arm.effort_limits": "runs the linear plant, whose torque is relative to u0 (the limits act on "
                                        "the absolute torque of the nonlinear arm)"}


def declared_sections(command: str) -> Sections:
    """What ``command`` (``simulate``, ..., or ``experiment NAME``) declares of the loop sections: a registered
    experiment's declaration, a command's of :data:`COMMAND_SECTIONS`, or nothing (every section refused)."""
    name = command.partition("experiment ")[2] if command.startswith("experiment ") else None
    if name is not None:
        exp = experiment(name)
        return Sections(tuple(exp.sections), dict(exp.refuses))
    return COMMAND_SECTIONS.get(command, Sections())


def check_sections(scenario: Scenario, command: str, plant: str | None = None) -> None:
    """A one-line ConfigError when a loop section is set for a command that does not apply it.

    What a command applies is its declaration (:func:`declared_sections`): an experiment's on its
    registration, a command's in :data:`COMMAND_SECTIONS`; a section it does not declare is refused, with
    the reason it declares or a general one. ``arm.drivetrain`` and ``arm.effort_limits`` act on the
    nonlinear arm only: they are refused for the linear plant too. ``arm.effort_limits`` act in one way, the
    loop's ``Saturation`` (:func:`loop_sections`' ``torque_limits``; the URDF has no ``<limit effort>``), so
    the applied torque is a port and a run without limits needs no other arm.

    Parameters
    ----------
    scenario : Scenario
    command : str
        ``simulate``, ``animate``, ``compare``, ``search``, ``reproduce``, ``robustness``, ``excite`` or
        ``experiment NAME``.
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
    declared = declared_sections(command)
    for section, (is_set, expected, default_reason) in LOOP_SECTIONS.items():
        if not is_set(scenario):
            continue
        if section in declared.applies:
            if section in _NONLINEAR_ONLY and plant == "linear":
                raise ConfigError(f"{section}: {command} {_NONLINEAR_ONLY[section]}; {expected()}")
            continue
        raise ConfigError(f"{section}: {command} {declared.refuses.get(section, default_reason)}; {expected()}")
    sampled = implementation_of(scenario) is not None and "implementation" in declared.applies
    if scenario.arm.drivetrain.motor is not None and (sampled or command == "experiment digital"):
        # the sampled loop's log holds its hold's torque, which the motors' limits act on after it
        raise ConfigError(f"arm.drivetrain.motor: {command} runs a sampled controller, whose log records the torque "
                          "it commands, not what the motors give; expected arm.drivetrain.motor: null")


def loop_sections(scenario: Scenario, plant: str) -> dict:
    """The keywords of :func:`~arm_drake.MakeClosedLoopDiagram` that the scenario's loop sections set.

    ``torque_limits``: ``arm.effort_limits`` on the nonlinear arm (the limits act on the absolute torque, so
    only where u is absolute); ``implementation``: the sampled controller, where one is set; the remedies
    (:data:`REMEDIES`): ``encoders`` on the nonlinear arm, ``friction_compensation`` and
    ``disturbance_observer`` of the ``design`` section.
    """
    nonlinear = plant == "nonlinear"
    return {"torque_limits": scenario.arm.effort_limits if nonlinear else None,
            "implementation": implementation_of(scenario),
            "encoders": scenario.implementation.encoders if nonlinear else "motor",
            "friction_compensation": scenario.design.friction_compensation if nonlinear else None,
            "disturbance_observer": scenario.design.disturbance_observer}


__all__ = ["COMMAND_SECTIONS", "LOOP_SECTIONS", "REMEDIES", "Sections", "check_sections", "declared_sections",
           "implementation_of", "loop_sections"]
