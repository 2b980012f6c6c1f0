"""The registries of parts and experiments: one :class:`Part` and one :class:`Experiment` per name.

A part is what an experiment's JSON carries (per design or as a whole), with its
run on each design where it has one (:class:`PartRun`); the report layer draws
its columns and figures (:mod:`arm_drake.report.parts`). An experiment declares
its parts, its constraints (the nonlinear arm only, an executor, perturbed
samples), the loop sections it applies and the function that runs it. :func:`~arm_drake.experiments.suite.run_experiment`, the CLI's
``experiment NAME`` and the report take the experiments from here; a new one
is its run function plus one :func:`register_experiment`.

This module is light (no Drake, no numpy): the CLI reads the names from it
before anything heavy is imported; a run function is named by its module path
and imported on first use.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

from ..errors import ConfigError

@dataclass(frozen=True, kw_only=True)
class PartRun:
    """A part's run on each design of :func:`~arm_drake.experiments.suite.run_cases`.

    Attributes
    ----------
    evaluate : callable
        ``evaluate(entry, runs, case, job, scratch)``: adds the part's JSON to the design's ``entry`` and its
        recorded runs to ``runs``. ``case`` is the design (:class:`~arm_drake.experiments.suite.Case`),
        ``job`` the :class:`~arm_drake.experiments.suite.CasesJob` (``job.prepared[name]``: what ``prepare``
        made), ``scratch`` a dict the parts of one design share (the steps' unlimited run). A simulation that
        fails raises :class:`~arm_drake.errors.SimulationError`: the design's result is the failure.
    prepare : callable, optional
        ``prepare(scenario, plant_kind, model, option) -> picklable``: made once per experiment, before the
        designs run (``option``: what the experiment asked for, ``True`` or a mode such as ``"windup"``).
    finish : callable, optional
        ``finish(payload, job) -> dict``: the experiment-level JSON keys the part adds once every design ran.
    """

    evaluate: Callable
    prepare: Callable | None = None
    finish: Callable | None = None


@dataclass(frozen=True, kw_only=True)
class Part:
    """A part an experiment may declare: what each design's JSON (or the experiment's) carries.

    How a part shows (its columns, tables, figures and settings lines) is its view in the report layer
    (:mod:`arm_drake.report.parts`), whose ``register_part`` adds the part here and its view there: one
    registration.

    Attributes
    ----------
    name : str
        The JSON key and ``payload["parts"]`` entry.
    summary : str
        One line of what the part is.
    run : PartRun or str, optional
        Its run on each design of :func:`~arm_drake.experiments.suite.run_cases` (``"module:NAME"`` is
        imported on first use), or None for a part whose experiment makes its JSON itself.
    """

    name: str
    summary: str = ""
    run: PartRun | str | None = None

    def runner(self) -> PartRun | None:
        """The part's per-design run (imported the first time it is asked for), or None."""
        if self.run is None or isinstance(self.run, PartRun):
            return self.run
        module, _, name = self.run.partition(":")
        return getattr(importlib.import_module(module), name)


_PARTS: dict[str, Part] = {}


def add_part(p: Part) -> Part:
    """Make ``p`` a part experiments may declare (``arm_drake.register_part`` adds its view too).

    Raises
    ------
    ConfigError
        For a name already taken or not an identifier.
    """
    if not (isinstance(p.name, str) and p.name.isidentifier()):
        raise ConfigError(f"part.name: expected a Python identifier (letters, digits, _), got {p.name!r}")
    if p.name in _PARTS:
        raise ConfigError(f"part.name: {p.name!r} is registered already; expected a new name")
    _PARTS[p.name] = p
    return p


def remove_part(name: str) -> None:
    """Forget the part ``name`` (``arm_drake.report.parts.unregister_part`` removes its view too)."""
    _PARTS.pop(name, None)


def part(name: str) -> Part:
    """The registered part ``name``.

    Raises
    ------
    ConfigError
        For a name of no registered part.
    """
    if name not in _PARTS:
        raise ConfigError(f"part: expected one of {', '.join(_PARTS)}, got {name!r}")
    return _PARTS[name]


def part_names() -> tuple[str, ...]:
    """The registered parts, in registration order."""
    return tuple(_PARTS)


@dataclass(frozen=True, kw_only=True)
class Experiment:
    """Everything about one experiment.

    Attributes
    ----------
    name : str
        ``arm-drake experiment NAME`` and the JSON's ``experiment``.
    run : str or callable
        ``run(context) -> ExperimentResult`` (an :class:`~arm_drake.experiments.suite.ExperimentContext`), or
        ``"module:function"`` imported on first use.
    parts : tuple of str
        Registered parts (:func:`part_names`): what each design's JSON carries, the table's columns and the
        figures.
    summary : str
        One line for ``--help``.
    nonlinear_only : str or None
        Why it runs on the nonlinear arm only (``--plant linear`` is refused with it).
    executor : bool
        Its independent work runs on ``--workers`` / ``--scheduler``.
    samples : bool
        It takes ``--samples`` (perturbed arms).
    sections : tuple of str
        The loop sections it applies (``arm.drivetrain``, ``implementation``); a section it does not declare
        is refused when set (:func:`~arm_drake.experiments.closed_loops.check_sections`).
    refuses : dict
        Why it does not apply a loop section (``{"implementation": "takes the margins of the continuous
        loop"}``): the reason the refusal gives.
    """

    name: str
    run: str | Callable
    parts: tuple
    summary: str
    nonlinear_only: str | None = None
    executor: bool = False
    samples: bool = False
    sections: tuple = ()
    refuses: dict = field(default_factory=dict)

    def runner(self) -> Callable:
        """The run function (imported the first time it is asked for)."""
        if callable(self.run):
            return self.run
        module, _, function = self.run.partition(":")
        return getattr(importlib.import_module(module), function)


_EXPERIMENTS: dict[str, Experiment] = {}


def register_experiment(experiment: Experiment) -> Experiment:
    """Register ``experiment``; its name must be new and its parts known.

    Raises
    ------
    ConfigError
        For a name already taken or a part not registered.
    """
    if experiment.name in _EXPERIMENTS:
        raise ConfigError(f"experiment.name: {experiment.name!r} is registered already; expected a new name")
    unknown = [p for p in experiment.parts if p not in _PARTS]
    if unknown:
        raise ConfigError(f"experiment.parts: {unknown[0]!r} is not a part; expected one of {', '.join(_PARTS)}")
    _EXPERIMENTS[experiment.name] = experiment
    return experiment


def unregister_experiment(name: str) -> None:
    """Remove the experiment ``name`` (a test's, say); a name of none is nothing to do."""
    _EXPERIMENTS.pop(name, None)


def experiment_names() -> tuple[str, ...]:
    """The registered experiments, in registration order.

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.experiment_names()[:3]
    ('disturbance', 'integral', 'lqr')
    """
    return tuple(_EXPERIMENTS)


def experiment(name: str) -> Experiment:
    """The experiment ``name``.

    Raises
    ------
    ConfigError
        For a name of no registered experiment.
    """
    if name not in _EXPERIMENTS:
        raise ConfigError(f"experiment: expected one of {', '.join(_EXPERIMENTS)}, got {name!r}")
    return _EXPERIMENTS[name]


_SUITE = "arm_drake.experiments.suite"
# the parts run on each design in this order (the steps' unlimited run first: the limits compare with it)
for _part in (
    Part(name="steps", summary="the three reference steps (9 input-output pairs)", run=f"{_SUITE}:STEPS"),
    Part(name="limits", summary="the steps again with the joint torques limited", run=f"{_SUITE}:LIMITS"),
    Part(name="disturbance", summary="the scenario's joint-torque disturbance", run=f"{_SUITE}:DISTURBANCE"),
    Part(name="noise", summary="seeded measurement and torque noise, K on an observer's estimate",
         run=f"{_SUITE}:NOISE"),
    Part(name="margins", summary="the stability margins of the controller that runs", run=f"{_SUITE}:MARGINS"),
    Part(name="digital", summary="sampled controllers over rates, velocity sources, delays and encoders"),
    Part(name="tracking", summary="the large motion"),
    Part(name="tracking_samples", summary="the large motion on perturbed arms"),
    Part(name="workspace", summary="point-to-point moves over the workspace"),
    Part(name="drivetrain", summary="friction, backlash, elastic joints and motor limits"),
):
    add_part(_part)

# what the built-in experiments apply of the loop sections: the drivetrain (on the nonlinear arm), never the
# sampled controller (each design's continuous controller runs; the digital experiment samples its own)
_CONTINUOUS = ("runs every design's continuous controller (integral action has no sampled form)")
_ARM = {"sections": ("arm.drivetrain", "arm.effort_limits"), "refuses": {"implementation": _CONTINUOUS}}
# the experiments of the unlimited steps alone: the torque-limits experiment runs the designs with limits
_UNLIMITED = {"sections": ("arm.drivetrain",),
              "refuses": {"implementation": _CONTINUOUS,
                          "arm.effort_limits": "runs the steps without torque limits (experiment torque-limits "
                                               "runs every design with them)"}}
_LIMITS = "the torque-limits experiment limits the absolute torque of the nonlinear arm"
for _experiment in (
    Experiment(name="disturbance", **_ARM, run=f"{_SUITE}:run_disturbance", parts=("disturbance",),
               summary="every design under the scenario's joint-torque disturbance"),
    Experiment(name="integral", **_ARM, run=f"{_SUITE}:run_integral", parts=("steps", "disturbance", "limits"),
               summary="integral action beside the report's design, with and without anti-windup"),
    Experiment(name="lqr", **_UNLIMITED, run=f"{_SUITE}:run_lqr", parts=("steps",), summary="LQR beside the report's design"),
    Experiment(name="kalman", **_ARM, run=f"{_SUITE}:run_kalman", parts=("noise",),
               summary="the Kalman filter beside the report's observer, under noise"),
    Experiment(name="decoupling", **_UNLIMITED, run=f"{_SUITE}:run_decoupling", parts=("steps",),
               summary="decoupling beside the report's design"),
    Experiment(name="torque-limits", **_ARM, run=f"{_SUITE}:run_torque_limits", parts=("limits",),
               summary="every design with torque limits", nonlinear_only=_LIMITS, executor=True),
    Experiment(name="compare-designs", **_ARM, run=f"{_SUITE}:run_compare_designs",
               parts=("steps", "disturbance", "noise", "limits"),
               summary="every design through steps, a disturbance, noise and torque limits", executor=True),
    Experiment(name="margins", sections=("design.disturbance_observer",), refuses={"implementation": "takes the margins of the continuous loop",
                                        "arm.drivetrain": "takes the margins with the rigid design model",
                                        "arm.effort_limits": "takes the margins of the linear loop, which has no "
                                                             "torque limits"},
               run=f"{_SUITE}:run_margins", parts=("margins",),
               summary="stability margins of every design alone and with each observer", executor=True),
    Experiment(name="digital", sections=("arm.drivetrain",),
               refuses={"implementation": "sweeps its own sample rates and velocity sources (section digital)",
                        "arm.effort_limits": "sweeps the sampled loops without torque limits"},
               run=f"{_SUITE}:run_digital_experiment", parts=("digital",),
               summary="sampled controllers against the sample rate", executor=True),
    Experiment(name="tracking", **_ARM, run=f"{_SUITE}:run_tracking", parts=("tracking", "tracking_samples"),
               summary="a large motion per design (and on perturbed arms with --samples)", executor=True,
               samples=True),
    Experiment(name="workspace", **_ARM, run=f"{_SUITE}:run_workspace_map", parts=("workspace",),
               summary="the map of point-to-point moves over the workspace", executor=True,
               nonlinear_only="the workspace map moves the nonlinear arm far from its design pose (on the "
                              "linear model every move is the same one scaled)"),
    Experiment(name="drivetrain", sections=("arm.effort_limits",),
               refuses={"implementation": _CONTINUOUS,
                        "arm.drivetrain": "sets each case's drivetrain itself (section drivetrain_experiment)"},
               run="arm_drake.experiments.drivetrain:run_drivetrain_experiment",
               parts=("drivetrain",), executor=True,
               summary="every design with gearbox friction, backlash, elastic joints and motor limits",
               nonlinear_only="the drivetrain acts on the nonlinear arm (the linear plant is the rigid design model)"),
):
    register_experiment(_experiment)


__all__ = ["Experiment", "Part", "PartRun", "add_part", "experiment", "experiment_names", "part", "part_names",
           "remove_part",
           "register_experiment", "unregister_experiment"]
