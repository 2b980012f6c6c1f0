"""The scenario schema: the sections of arm_drake's configuration, assembled into one :class:`Scenario`.

Dataclasses loaded by the rules of Drake's ``yaml_load_typed`` (see :mod:`.load`); their
Python defaults are the report's Eq14 and its experiments, and
``arm_drake/config/data/default.yaml`` spells them out with units (a test keeps
the two equal). Each section's schema lives beside its validation, one module
a section: :mod:`.arm` (``arm``, ``operating_point``), :mod:`.design` (the
controller, a tagged union of the kinds' schemas in :mod:`.controllers`, and
the observer), :mod:`.search`, :mod:`.simulation`, :mod:`.disturbance`
(``disturbance``, ``noise``), :mod:`.robustness`, :mod:`.implementation`
(``implementation``, ``digital``), :mod:`.trajectory` and :mod:`.workspace`;
the shared checks are in :mod:`.checks`. A new controller kind registers
through ``arm_drake.systems.kinds``.

:func:`validate` runs every section's validation, raising
:class:`~arm_drake.errors.ConfigError` whose message starts with the field's
dotted path (``arm.com_distances[0]: ...``) and says what was expected. The
names of the section modules are re-exported here.

The configuration layer imports nothing of arm_drake but its errors, and nothing of Drake: its
``SimulatorConfig`` is a copy of Drake's struct, field for field (a test compares them).
"""

from dataclasses import dataclass, field

from . import design as _design_section
from .drivetrain import Drivetrain, Motor, validate_drivetrain
from ..errors import ConfigError
from .robustness import DRIVETRAIN_PARAMETERS
from .drivetrain_experiment import DrivetrainExperiment, validate_drivetrain_experiment
from .identification import Identification, validate_identification
from .arm import Arm, ArmParameters, OperatingPoint, three, validate_arm, validate_operating_point
from .checks import (
    MAX_GEAR_RATIO,
    MAX_RUN_STEPS,
    MAX_SWEEP_SAMPLES,
    MAX_WEIGHT_SPAN,
    MIN_REALTIME_RATE,
    check_alpha,
    check_finite,
    check_list,
    check_lqr_weights,
    check_positive,
    check_run_count,
    check_sweep_samples,
    colon_range,
    colon_range_size,
)
from .constants import NUM_JOINTS, POINTS, ROTOR_MODELS, SOURCES
from .controllers import (
    CONTROLLER_SCHEMAS,
    INTEGRAL_METHODS,
    MAX_SCHEDULING_POSES,
    ComputedTorque,
    Decoupling,
    GainScheduled,
    GravityCompensated,
    Integral,
    Lqr,
    PolePlacement,
    TimeVaryingLqr,
    check_kind_list,
    controller_kind_name,
)
from .design import (
    Design,
    Kalman,
    Luenberger,
    Observer,
    register_controller_schema,
    unregister_controller_schema,
    validate_design,
)
from .disturbance import DISTURBANCE_SHAPES, Disturbance, Noise, validate_disturbance, validate_noise
from .implementation import (
    SAMPLED_GAINS,
    VELOCITY_SOURCES,
    Digital,
    Implementation,
    validate_digital,
    validate_implementation,
)
from .remedies import DisturbanceObserver, FrictionCompensation
from .robustness import UNCERTAIN_PARAMETERS, UNCERTAINTY_DISTRIBUTIONS, Robustness, Uncertainty, validate_robustness
from .search import SEARCH_PLACEMENTS, Search, validate_search
from .simulation import (
    INTEGRATION_SCHEMES,
    MIN_STEP_RAD,
    Simulation,
    sweep_simulation,
    validate_simulation,
    validate_simulator,
)
from .trajectory import TRAJECTORY_PROFILES, Trajectory, validate_trajectory
from .workspace import MAX_WORKSPACE_CELLS, Workspace, validate_workspace


def __getattr__(name):
    # the controller union changes as kinds register: read it where it is kept
    if name == "Controller":
        return _design_section.Controller
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(kw_only=True)
class Scenario:
    """A whole configuration: what to model, design, search and simulate.

    Attributes
    ----------
    arm, operating_point, design, search, simulation
        The sections.
    disturbance : Disturbance
        The disturbance experiment's disturbance.
    noise : Noise
        The noise of the Kalman experiment (and the Kalman filter's W, V).
    robustness : Robustness
        The Monte Carlo sweep over parameter errors.
    drivetrain_experiment : DrivetrainExperiment
        The drivetrain experiment's cases and sweeps (the arm's own drivetrain is ``arm.drivetrain``).
    identification : Identification
        ``excite`` and ``identify``: the exciting motion, the log's noise, the fit.
    name : str
        Where it came from (set by the loader: ``default``, a path, ``path:Scenario``).
    """

    arm: Arm = field(default_factory=Arm)
    operating_point: OperatingPoint = field(default_factory=OperatingPoint)
    design: Design = field(default_factory=Design)
    search: Search = field(default_factory=Search)
    simulation: Simulation = field(default_factory=Simulation)
    disturbance: Disturbance = field(default_factory=Disturbance)
    noise: Noise = field(default_factory=Noise)
    robustness: Robustness = field(default_factory=Robustness)
    implementation: Implementation = field(default_factory=Implementation)
    digital: Digital = field(default_factory=Digital)
    trajectory: Trajectory = field(default_factory=Trajectory)
    workspace: Workspace = field(default_factory=Workspace)
    drivetrain_experiment: DrivetrainExperiment = field(default_factory=DrivetrainExperiment)
    identification: Identification = field(default_factory=Identification)
    name: str = "default"


def normalize(s: Scenario) -> Scenario:
    """Fold the flat keys of earlier files into their new places (in place), then :func:`validate`.

    ``design.alpha`` / ``design.allow_unstable`` go into a ``PolePlacement``
    controller, ``design.observer_factor`` into the Luenberger observer,
    ``accuracy`` of every simulation section (``simulation``, ``robustness.simulation``,
    ``workspace.simulation``) into its ``simulator.accuracy``.
    """
    d = s.design
    simulations = (("simulation", s.simulation), ("robustness.simulation", s.robustness.simulation),
                   ("workspace.simulation", s.workspace.simulation))
    # messages name the key the user wrote
    if d.alpha is not None:
        check_alpha(d.alpha, bool(d.allow_unstable), "design.alpha")
    if d.observer_factor is not None:
        check_positive(d.observer_factor, "design.observer_factor", "a factor")
    for path, sim in simulations:
        if sim.accuracy is not None:
            check_positive(sim.accuracy, f"{path}.accuracy")
    if d.alpha is not None or d.allow_unstable is not None:
        pp = d.pole_placement
        if d.alpha is not None:
            pp.alpha = d.alpha
        if d.allow_unstable is not None:
            pp.allow_unstable = d.allow_unstable
    if d.observer_factor is not None:
        d.observer.factor = d.observer_factor
    d.alpha = d.observer_factor = d.allow_unstable = None
    for _, sim in simulations:
        if sim.accuracy is not None:
            sim.simulator.accuracy = sim.accuracy
            sim.accuracy = None
    validate(s)
    return s


def validate(s: Scenario) -> None:
    """Check every section of ``s`` with its own validation; the first problem raises.

    Raises
    ------
    ConfigError
        ``"<dotted.path>: <what was expected>, got <value>"``.
    """
    validate_arm(s.arm)
    validate_operating_point(s.operating_point)
    validate_design(s.design)
    validate_search(s.search)
    validate_simulation(s.simulation, "simulation")
    t_final = s.simulation.t_final  # the step runs' horizon: the disturbance, the noise and sampling fit in it
    validate_disturbance(s.disturbance, t_final)
    validate_noise(s.noise, t_final, kalman=isinstance(s.design.observer, Kalman))
    validate_robustness(s.robustness)
    for name in DRIVETRAIN_PARAMETERS:  # a spread of an effect the arm does not have would perturb nothing
        if getattr(s.robustness.uncertainty, name) > 0 and not any(getattr(s.arm.drivetrain, name)):
            raise ConfigError(f"robustness.uncertainty.{name}: spreads arm.drivetrain.{name}, which is 0 on every "
                              f"joint; expected 0, or arm.drivetrain.{name} set")
    validate_implementation(s.implementation, "implementation", t_final)
    validate_digital(s.digital, t_final)
    validate_trajectory(s.trajectory)
    validate_workspace(s.workspace)
    validate_drivetrain_experiment(s.drivetrain_experiment)
    validate_identification(s.identification)


__all__ = [
    "DisturbanceObserver", "FrictionCompensation", "Arm", "ArmParameters", "CONTROLLER_SCHEMAS", "ComputedTorque", "Decoupling", "Design", "Digital", "Drivetrain", "DrivetrainExperiment",
    "Motor", "validate_drivetrain", "validate_drivetrain_experiment", "Identification", "validate_identification",
    "DISTURBANCE_SHAPES", "Disturbance", "GainScheduled", "GravityCompensated", "Implementation",
    "INTEGRAL_METHODS", "INTEGRATION_SCHEMES", "Integral", "Kalman", "Lqr", "Luenberger", "MAX_GEAR_RATIO",
    "MAX_RUN_STEPS", "MAX_SCHEDULING_POSES", "MAX_SWEEP_SAMPLES", "MAX_WEIGHT_SPAN", "MAX_WORKSPACE_CELLS",
    "MIN_REALTIME_RATE", "MIN_STEP_RAD", "NUM_JOINTS", "Noise", "Observer", "OperatingPoint", "POINTS",
    "PolePlacement", "ROTOR_MODELS", "Robustness", "SAMPLED_GAINS", "SEARCH_PLACEMENTS", "SOURCES", "Scenario",
    "Search", "Simulation", "TRAJECTORY_PROFILES", "TimeVaryingLqr", "Trajectory", "UNCERTAIN_PARAMETERS",
    "UNCERTAINTY_DISTRIBUTIONS", "Uncertainty", "VELOCITY_SOURCES", "Workspace", "check_alpha", "check_finite",
    "check_kind_list", "check_list", "check_lqr_weights", "check_positive", "check_run_count",
    "check_sweep_samples", "colon_range", "colon_range_size", "controller_kind_name", "normalize",
    "register_controller_schema", "sweep_simulation", "three", "unregister_controller_schema", "validate",
    "validate_arm", "validate_design", "validate_digital", "validate_disturbance", "validate_implementation",
    "validate_noise", "validate_operating_point", "validate_robustness", "validate_search", "validate_simulation",
    "validate_simulator", "validate_trajectory", "validate_workspace",
]
