"""The scenario schema: every configurable value of arm_drake, in one place.

Dataclasses loaded with Drake's ``yaml_load_typed`` (see :mod:`.load`); their
Python defaults are the report's Eq14 and its experiments, and
``arm_drake/config/data/default.yaml`` spells them out with units (a test keeps
the two equal).  Controller kinds are a tagged union of registered schemas
(``!PolePlacement``, ``!Lqr``, ``!Decoupling``, ``!Integral``, see
:data:`CONTROLLER_SCHEMAS`), observers one of ``!Luenberger`` and ``!Kalman``;
each kind's dataclass checks its own values (``validate(path)``).  A new
controller kind registers through ``arm_drake.systems.kinds``.

Physical validation is one pass, :func:`validate`, raising
:class:`~arm_drake.errors.ConfigError` whose message starts with the field's
dotted path (``arm.com_distances[0]: ...``) and says what was expected.

This module is the package's leaf: it imports nothing of arm_drake but its
errors, and of Drake only the ``SimulatorConfig`` struct.
"""


import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional, Union

from pydrake.systems.analysis import SimulatorConfig

from ..errors import ConfigError
from .constants import NUM_JOINTS, POINTS, ROTOR_MODELS, SOURCES  # noqa: F401 (re-exported)

#: Integration schemes accepted by Drake's ``ApplySimulatorConfig`` (1.51; tested: ``convex`` is named by
#: Drake's documentation but refused by it for a plain diagram).
INTEGRATION_SCHEMES = (
    "bogacki_shampine3", "explicit_euler", "implicit_euler", "radau1", "radau3",
    "runge_kutta2", "runge_kutta3", "runge_kutta5", "semi_explicit_euler", "velocity_implicit_euler",
)


def _three(*values):
    return field(default_factory=lambda: list(values))


@dataclass(kw_only=True)
class Arm:
    """Physical parameters of the 3-link arm (index i = joint/link i).

    Attributes
    ----------
    link_lengths : list of 3 float
        a_i, joint i to joint i+1 [m]; > 0.
    com_distances : list of 3 float
        l_i, joint i to the centre of mass of link i along the link [m]; 0 <= l_i <= a_i.
    link_masses : list of 3 float
        m_l,i [kg]; > 0.
    link_inertias : list of 3 float
        I_l,i about the link's centre of mass, about the joint axis [kg m^2]; >= 0
        (the report's m a^2 / 12).
    motor_masses : list of 3 float
        m_m,i, point mass of motor i at joint i [kg]; > 0.
    rotor_inertias : list of 3 float
        I_m,i about the rotor's spin axis [kg m^2]; >= 0 (the report's m_m r^2, r = 0.01 m).
    gear_ratios : list of 3 float
        k_r,i, rotor turns per joint turn [-]; > 0.
    gravity : float
        Magnitude of gravity along -y of the arm's plane [m/s^2]; >= 0.
    rotor_model : str
        ``full``: the report's J_OM (rotor spins at w_prev + k_r qdot_i);
        ``reflected``: Drake's diagonal-only k_r^2 I_m.
    effort_limits : list of 3 float, optional
        Joint torque limits [N m]; > 0. Written into the URDF's ``<limit
        effort>`` (which Drake 1.51's continuous ``MultibodyPlant`` enforces
        on its actuation, tested) and applied by a Drake ``Saturation``
        before the plant, whose output is the applied torque. None: no limits
        (the report has none).
    """

    link_lengths: list[float] = _three(0.5, 0.5, 0.5)
    com_distances: list[float] = _three(0.25, 0.25, 0.25)
    link_masses: list[float] = _three(0.5, 0.5, 0.5)
    link_inertias: list[float] = _three(*(0.5 * 0.5**2 / 12,) * 3)
    motor_masses: list[float] = _three(0.5, 0.5, 0.5)
    rotor_inertias: list[float] = _three(*(0.5 * 0.01**2,) * 3)
    gear_ratios: list[float] = _three(100.0, 100.0, 100.0)
    gravity: float = 9.81
    rotor_model: str = "full"
    effort_limits: Optional[list[float]] = None

    def link_izz_full(self) -> tuple[float, float, float]:
        """Izz of each link body about its centre of mass for the ``full`` rotor model.

        Derivation (report erratum E5, docs/report-errata.md): rotor i spins at ``w_prev + k qdot_i``; its
        kinetic energy ``1/2 I_m (w_prev + k qdot_i)^2`` equals
        ``1/2 [k (k - 1) I_m qdot_i^2 + k I_m w_i^2 + (1 - k) I_m w_prev^2]`` with
        ``w_i = w_prev + qdot_i``.  The first term is Drake's reflected inertia
        with rotor inertia ``(1 - 1/k) I_m``, the second is carried by link i,
        the third by the body holding motor i (link i-1; the base for motor 1,
        where ``w_prev = 0`` and the term vanishes).

        Returns
        -------
        tuple of float
            Izz [kg m^2] of links 1..3.
        """
        k, im = self.gear_ratios, self.rotor_inertias
        out = []
        for i in range(NUM_JOINTS):
            izz = self.link_inertias[i] + k[i] * im[i]
            if i + 1 < NUM_JOINTS:
                izz += (1.0 - k[i + 1]) * im[i + 1]
            out.append(izz)
        return tuple(out)  # type: ignore[return-value]

    def with_rotor_model(self, rotor_model: str) -> "Arm":
        """A copy with another rotor model."""
        return dataclasses.replace(self, rotor_model=rotor_model)


#: The name the rest of the package (and older scripts) use for :class:`Arm`.
ArmParameters = Arm


@dataclass
class OperatingPoint:
    """Operating point of a linearization.

    Attributes
    ----------
    q : list of 3 float
        Joint angles [rad] (theta_1 = -pi/2 hangs link 1 straight down).
    tau : list of 3 float
        Joint torques held at the point [N m] (the report's point uses 0).
    """

    q: list[float] = _three(-math.pi / 2, math.pi / 2, 0.0)
    tau: list[float] = _three(0.0, 0.0, 0.0)


@dataclass
class PolePlacement:
    """The report's controller: poles ``-alpha_k +- j w_k`` (Eq19), w_k from the open loop.

    Attributes
    ----------
    alpha : list of 3 float
        Real-part magnitudes [1/s] (the report's best, Eq19: 5, 7.5, 7.3).
    allow_unstable : bool
        Accept poles with positive real part.
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)
    allow_unstable: bool = False

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.field``."""
        check_alpha(self.alpha, self.allow_unstable, f"{path}.alpha")


@dataclass
class Lqr:
    """LQR state feedback (Drake's ``LinearQuadraticRegulator``), same prescaler.

    Attributes
    ----------
    Q : list of 6 float
        Diagonal of the state weight (the report's Q = I); >= 0.
    R : list of 3 float
        Diagonal of the input weight (the report's R = 0.1 I); > 0.
    """

    Q: list[float] = field(default_factory=lambda: [1.0] * 6)
    R: list[float] = _three(0.1, 0.1, 0.1)

    def validate(self, path: str) -> None:
        """Check the weights; ConfigError naming ``path.Q[i]`` or ``path.R[i]``."""
        check_lqr_weights(self.Q, self.R, 2 * NUM_JOINTS, path)


@dataclass
class Decoupling:
    """State feedback that places the report's poles with each pair on its own joint.

    The arm is fully actuated (the input matrix's lower block is invertible), so
    K can cancel the coupling: joint k then follows its own second-order
    dynamics with the k-th pole pair of the report's pattern, and every
    off-diagonal step response is identically zero.

    Attributes
    ----------
    alpha : list of 3 float
        Real-part magnitudes of the pattern [1/s], as :class:`PolePlacement`'s.
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)

    def validate(self, path: str) -> None:
        """Check the pattern; ConfigError naming ``path.alpha[i]``."""
        check_alpha(self.alpha, False, f"{path}.alpha")


@dataclass(kw_only=True)
class Integral:
    """The report's pole placement augmented with the integral of the tracking error.

    u = u0 + G r - K (x - x0) + Ki z with z' = r - (y - y0): the report's K and
    prescaler G, and Ki placing ``integrator_poles`` on the augmented system.
    A constant disturbance, a parameter error or the nonlinear plant then leave
    no steady-state error.

    Attributes
    ----------
    alpha : list of 3 float
        The report's pattern [1/s].
    integrator_poles : list of 3 float
        The three extra closed-loop poles [1/s]; < 0.
    anti_windup : bool
        With torque limits (``arm.effort_limits``), back-calculation: the
        controller saturates its own command and drives the integral term
        towards the value at which the command sits at the limit.
    tracking_time_s : float
        The back-calculation's time constant T_t [s] (> 0): Ki z' = Ki e +
        (u_sat - u) / T_t.
    method : str
        ``place`` (the report's poles and ``integrator_poles`` on the augmented
        system) or ``lqr`` (Drake's LQR on the augmented system with the
        diagonal weights ``Q`` on [x; z] and ``R``; ``alpha`` and
        ``integrator_poles`` then unused).
    Q : list of 9 float
        >= 0: the report's Q = I on x, 10 on each integrator state.
    R : list of 3 float
        > 0: the report's 0.1.
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)
    integrator_poles: list[float] = _three(-2.0, -2.5, -3.0)
    anti_windup: bool = True
    tracking_time_s: float = 0.1
    method: str = "place"
    Q: list[float] = field(default_factory=lambda: [1.0] * 6 + [10.0] * 3)
    R: list[float] = _three(0.1, 0.1, 0.1)

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.field``."""
        check_alpha(self.alpha, False, f"{path}.alpha")
        check_list(self.integrator_poles, NUM_JOINTS, f"{path}.integrator_poles")
        for i, p in enumerate(self.integrator_poles):
            if p >= 0:
                raise ConfigError(f"{path}.integrator_poles[{i}]: expected a pole < 0 [1/s], got {p}")
        check_positive(self.tracking_time_s, f"{path}.tracking_time_s", "a time constant")
        if self.method not in INTEGRAL_METHODS:
            raise ConfigError(f"{path}.method: expected {' or '.join(INTEGRAL_METHODS)}, got {self.method!r}")
        check_lqr_weights(self.Q, self.R, 3 * NUM_JOINTS, path)


@dataclass
class GravityCompensated:
    """The report's pole placement with the gravity torque of the current pose, g(q), instead of g(q0).

    Attributes
    ----------
    alpha : list of 3 float
        Real-part magnitudes [1/s] of the report's pattern (Eq19), as for ``!PolePlacement``.
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.alpha``."""
        check_alpha(self.alpha, False, f"{path}.alpha")


@dataclass
class ComputedTorque:
    """Computed torque (Drake's ``InverseDynamicsController``) with the report's poles as error dynamics.

    Attributes
    ----------
    alpha : list of 3 float
        Real-part magnitudes [1/s] of joint k's error pole pair (the report's pattern, Eq19).
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.alpha``."""
        check_alpha(self.alpha, False, f"{path}.alpha")


@dataclass
class TimeVaryingLqr(Lqr):
    """Time-varying LQR along the trajectory (Drake's ``FiniteHorizonLinearQuadraticRegulator``).

    About the nominal motion (the trajectory's states and the torques that make the nominal arm follow it)
    the Riccati equation is integrated backward from the end of the run, its final cost the steady LQR's at
    the last waypoint. With no trajectory (a step about the operating point) it is the LQR itself. Its
    weights ``Q``, ``R`` are those of :class:`Lqr` (the report's I and 0.1 I by default).
    """


#: The largest number of scheduling poses of a :class:`GainScheduled` grid (a run designs the ones it visits,
#: about 40 ms apiece; a run across the whole grid would take minutes).
MAX_SCHEDULING_POSES = 20_000


@dataclass
class GainScheduled:
    """The report's pole placement repeated on a grid of poses, its gains interpolated at the current pose.

    At each grid pose p the arm is linearized at rest with u_p = g(p) and the report's pattern placed
    (``K_p``, ``G_p``); the controller applies ``u = u_p + G_p (q_ref - p) - K_p (x - [p; 0])`` with the
    table multilinearly interpolated at p = the measured q (wrapped into [-pi, pi)).

    Attributes
    ----------
    alpha : list of 3 float
        Real-part magnitudes [1/s] of the report's pattern (Eq19) at every pose.
    poses_per_joint : list of 3 int
        Grid breakpoints per joint, evenly spaced over one turn [-pi, pi] (each >= 3; at most
        20 000 poses in all). A pose is designed when a run first comes near it.
    """

    alpha: list[float] = _three(5.0, 7.5, 7.3)
    poses_per_joint: list[int] = _three(25, 25, 25)

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.field``."""
        check_alpha(self.alpha, False, f"{path}.alpha")
        name = f"{path}.poses_per_joint"
        check_list(self.poses_per_joint, NUM_JOINTS, name, "integers")
        for i, n in enumerate(self.poses_per_joint):
            if isinstance(n, bool) or not isinstance(n, int) or n < 3:
                raise ConfigError(f"{name}[{i}]: expected an integer >= 3 (breakpoints over [-pi, pi]), got {n!r}")
        total = math.prod(self.poses_per_joint)
        if total > MAX_SCHEDULING_POSES:
            raise ConfigError(f"{name}: expected at most {MAX_SCHEDULING_POSES} poses in all, got "
                              f"{' x '.join(map(str, self.poses_per_joint))} = {total}")


#: Methods of :class:`Integral`.
INTEGRAL_METHODS = ("place", "lqr")

#: The controller kinds' schemas by name (``pole_placement``: the name in JSON and
#: ``robustness.designs``; the YAML tag is the class name, ``!PolePlacement``).  The
#: first is what an untagged mapping means.  :func:`register_controller_schema` adds
#: one; ``arm_drake.systems.kinds.register_controller_kind`` does that and adds its design
#: and its controller (the built-in schemas are registered here so that a scenario loads
#: without importing the layers above).
CONTROLLER_SCHEMAS: dict = {}

#: Controller kinds, a tagged union in YAML (``controller: !Lqr {}``): the registered schemas.
Controller = Union[PolePlacement, Lqr, Decoupling, Integral, ComputedTorque, GravityCompensated, GainScheduled,
                   TimeVaryingLqr]


@dataclass
class Luenberger:
    """The report's observer: poles at ``factor`` x the controller poles.

    Attributes
    ----------
    factor : float
        > 0 (the report's 5).
    """

    factor: float = 5.0

    def validate(self, path: str) -> None:
        """Check the factor; ConfigError naming ``path.factor``."""
        check_positive(self.factor, f"{path}.factor", "a factor")


@dataclass
class Kalman:
    """Drake's ``SteadyStateKalmanFilter`` gain, with the scenario's ``noise`` intensities.

    W = B diag(noise.process_intensity) B^T (the torque noise enters through B),
    V = diag(noise.measurement_intensity); the filter runs as a Luenberger
    observer with that gain.  No fields of its own: the noise the experiment
    injects is the noise the filter is designed for.
    """

    def validate(self, path: str) -> None:
        """Nothing of its own (``noise`` is checked with the scenario)."""


#: Observer kinds, a tagged union (untagged means ``!Luenberger``).
Observer = Union[Luenberger, Kalman]


@dataclass(kw_only=True)
class Design:
    """Controller and observer design.

    Attributes
    ----------
    controller : a registered controller kind
        ``!PolePlacement`` (default), ``!Lqr``, ``!Decoupling``, ``!Integral``,
        or one registered by a user (see :data:`CONTROLLER_SCHEMAS`).
    observer : Luenberger or Kalman
    estimation_error : list of 6 float
        x_hat(0) - x(0) of the Fig5 variant [rad, rad/s].
    alpha, observer_factor, allow_unstable : optional
        The flat keys of earlier configuration files; :func:`normalize` folds
        them into ``controller`` and ``observer`` and clears them.
    """

    controller: Controller = field(default_factory=PolePlacement)
    observer: Observer = field(default_factory=Luenberger)
    estimation_error: list[float] = field(default_factory=lambda: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    alpha: Optional[list[float]] = None
    observer_factor: Optional[float] = None
    allow_unstable: Optional[bool] = None

    @property
    def pole_placement(self) -> PolePlacement:
        """The controller when it is a :class:`PolePlacement` (the report's search and Fig5 need one).

        Raises
        ------
        ConfigError
            For another controller kind.
        """
        if not isinstance(self.controller, PolePlacement):
            raise ConfigError(
                f"design.controller: expected !PolePlacement for the report's pole pattern, "
                f"got !{type(self.controller).__name__}"
            )
        return self.controller


@dataclass(kw_only=True)
class Search:
    """The report's alpha search.

    Attributes
    ----------
    alpha1, alpha2, alpha3 : list [start, stop, step]
        MATLAB-style ranges [1/s] (the report's 3:0.1:5, 6:0.1:8, 6:0.1:8).
    max_overshoot_pct : float
        Spec on overshoot [%] (5); > 0.
    max_settling_time_s : float
        Spec on the 2 % settling time [s] (3); > 0.
    placement : str
        ``robust`` (the report's: Tits-Yang, as python-control's ``place``) or
        ``decoupling`` (each pole pair on its own joint, closed form: see
        :mod:`arm_drake.design.decoupling`).
    """

    alpha1: list[float] = _three(3.0, 5.0, 0.1)
    alpha2: list[float] = _three(6.0, 8.0, 0.1)
    alpha3: list[float] = _three(6.0, 8.0, 0.1)
    max_overshoot_pct: float = 5.0
    max_settling_time_s: float = 3.0
    placement: str = "robust"

    def grids(self):
        """The three alpha grids (numpy arrays), validated."""
        return tuple(colon_range(*getattr(self, f"alpha{k}"), f"search.alpha{k}") for k in (1, 2, 3))

    def grid_sizes(self) -> tuple[int, int, int]:
        """How many values each grid has, validated, without making them."""
        return tuple(colon_range_size(*getattr(self, f"alpha{k}"), f"search.alpha{k}") for k in (1, 2, 3))


#: Pole placements of the search.
SEARCH_PLACEMENTS = ("robust", "decoupling")

#: Disturbance shapes.
DISTURBANCE_SHAPES = ("step", "pulse", "sine")


@dataclass(kw_only=True)
class Disturbance:
    """A joint-torque disturbance, added to the applied torque (``torque_disturbance``).

    Attributes
    ----------
    shape : str
        ``step`` (from ``start_s`` on), ``pulse`` (``duration_s`` long) or
        ``sine`` (from ``start_s`` on, at ``frequency_hz``).
    joint : int
        1, 2 or 3.
    torque_Nm : float
        Size (the sine's amplitude) [N m].
    start_s, duration_s, frequency_hz : float
        [s], [s] (> 0), [Hz] (> 0).
    """

    shape: str = "step"
    joint: int = 1
    torque_Nm: float = 1.0
    start_s: float = 0.5
    duration_s: float = 0.5
    frequency_hz: float = 1.0


@dataclass(kw_only=True)
class Noise:
    """Gaussian white noise from Drake ``RandomSource`` s (zero-order hold), seeded.

    A continuous white noise of intensity (power spectral density) S is held
    for ``sample_period_s`` = dt with standard deviation sqrt(S / dt) per
    sample, so its spectrum is S up to ~1 / (2 dt).

    Attributes
    ----------
    measurement_intensity : list of 3 float
        On each measured joint angle [rad^2 s]; >= 0 (> 0 for a Kalman filter).
        The default, 1e-9, is 1 mrad standard deviation at 1 ms.
    process_intensity : list of 3 float
        On each joint torque [N^2 m^2 s]; >= 0 (> 0 for a Kalman filter).
        The default, 1e-4, is 0.32 N m standard deviation at 1 ms.
    sample_period_s : float
        dt [s]; > 0.
    seed : int
        Of Drake's ``RandomGenerator``; the same seed gives the same run, bit for bit.
    simulator : SimulatorConfig
        The noise runs' integrator: the random samples restart it every
        ``sample_period_s``, so a low-order scheme is enough (RK3 at 1e-6;
        ``benchmarks/experiments.py`` compares its RMS metrics and its cost
        with RK5 at 1e-9, the README quotes the figures).
    """

    measurement_intensity: list[float] = _three(1e-9, 1e-9, 1e-9)
    process_intensity: list[float] = _three(1e-4, 1e-4, 1e-4)
    sample_period_s: float = 1e-3
    seed: int = 1
    simulator: SimulatorConfig = field(default_factory=lambda: SimulatorConfig(
        integration_scheme="runge_kutta3", accuracy=1e-6, max_step_size=0.1))


def _default_simulator() -> SimulatorConfig:
    # RK5 with error control at a tight accuracy: ~130 steps for a 6 s step
    # response (RK3 needs ~1800); max_step_size only caps a step.
    return SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-9, max_step_size=0.1)


@dataclass(kw_only=True)
class Simulation:
    """Simulator runs.

    Attributes
    ----------
    t_final : float
        Simulated time per step response [s]; > 0.
    log_period : float
        Sample period of the recorded trajectories [s]; > 0, <= t_final.
    nonlinear_step : float
        Reference step on the nonlinear arm [rad]; > 0.
    divergence_bound : float
        A run stops, reported as diverged, once any state leaves its operating
        value by more than this [rad, rad/s]; > 0.
    simulator : SimulatorConfig
        Drake's integrator settings, applied with ``ApplySimulatorConfig``.
    accuracy : float, optional
        Earlier files' flat key; folded into ``simulator.accuracy``.
    """

    t_final: float = 6.0
    log_period: float = 1e-3
    nonlinear_step: float = 0.05
    divergence_bound: float = 1e3
    simulator: SimulatorConfig = field(default_factory=_default_simulator)
    accuracy: Optional[float] = None


#: Distributions of the robustness sweep's relative parameter errors.
UNCERTAINTY_DISTRIBUTIONS = ("uniform", "normal")
#: Arm parameter families the robustness sweep perturbs (per joint, independently).
UNCERTAIN_PARAMETERS = ("link_masses", "motor_masses", "link_lengths", "com_distances", "link_inertias",
                        "rotor_inertias", "gear_ratios")


@dataclass(kw_only=True)
class Uncertainty:
    """Relative spreads of the arm's parameters (0.1 is 10 % of the nominal value), per joint independently.

    ``uniform``: value = nominal (1 + spread U(-1, 1)); ``normal``: nominal (1 +
    spread N(0, 1)).  Values are truncated to physical ones: masses, lengths,
    inertias at 5 % of nominal, a centre of mass inside its (perturbed) link,
    gear ratios at 1; each truncation is counted and reported.

    Attributes
    ----------
    link_masses, motor_masses, link_lengths, com_distances, link_inertias, rotor_inertias, gear_ratios : float
        >= 0.
    distribution : str
        ``uniform`` or ``normal``.
    """

    link_masses: float = 0.1
    motor_masses: float = 0.1
    link_lengths: float = 0.0
    com_distances: float = 0.1
    link_inertias: float = 0.1
    rotor_inertias: float = 0.2
    gear_ratios: float = 0.0
    distribution: str = "uniform"


@dataclass(kw_only=True)
class Robustness:
    """The Monte Carlo robustness sweep (``arm-drake robustness``).

    Attributes
    ----------
    samples : int
        Perturbed arms; > 0.
    seed : int
        Sample k is drawn from (seed, k) alone.
    uncertainty : Uncertainty
    designs : list of str
        Design kinds, designed on the nominal model: ``pole_placement``,
        ``lqr``, ``decoupling``, ``integral``.
    disturbance : bool
        Also run the scenario's disturbance on every sample.
    block : int
        Samples per unit of parallel work (and per results file); > 0.
    simulation : Simulation
        The sweep's runs: a 4 s horizon sampled every 2 ms at accuracy 1e-7,
        cheaper than the 6 s / 1 ms / 1e-9 runs with the same settling times
        to well within the spec's resolution (``benchmarks/robustness.py``
        measures both; the README quotes the figures); a pair that settles
        after 3.6 s, past the 3 s spec anyway, reads as not settled.
    """

    samples: int = 64
    seed: int = 0
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    designs: list[str] = field(default_factory=lambda: ["pole_placement"])
    disturbance: bool = False
    block: int = 8
    simulation: Simulation = field(default_factory=lambda: _robustness_simulation())



def _robustness_simulation() -> Simulation:
    return Simulation(t_final=4.0, log_period=0.002,
                      simulator=SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-7, max_step_size=0.1))


#: Where a sampled state-feedback law gets its joint velocities (``implementation.velocity_source``).
VELOCITY_SOURCES = ("ideal", "difference", "observer")
#: How a sampled controller gets its gain (``implementation.gain``).
SAMPLED_GAINS = ("emulation", "discrete")


@dataclass(kw_only=True)
class Implementation:
    """The controller as it runs on the arm's processor: sampled, delayed, with encoders.

    Attributes
    ----------
    sample_period_s : float or None
        The controller's period T [s]; null: the continuous controller (as everywhere else).
    delay_samples : int
        Whole samples between reading the encoders and applying the torque (computation delay); >= 0.
    encoder_counts_per_rev : int or None
        Counts per revolution of an encoder on each motor shaft; a joint angle is then known to
        2 pi / (counts x gear ratio) rad. Null: exact angles.
    velocity_source : str
        ``ideal`` (the true joint velocities, sampled), ``difference`` (backward difference of the
        measured angles) or ``observer`` (a discrete observer on the measured angles, poles at
        z = exp(s T) of the design's Luenberger poles).
    velocity_filter_hz : float or None
        With ``difference``: a first-order low-pass on the differenced velocity [Hz]; null: none.
    gain : str
        ``emulation`` (the continuous design's K, G) or ``discrete`` (a design on the
        zero-order-hold model: the continuous poles mapped by z = exp(s T), or Drake's
        ``DiscreteTimeLinearQuadraticRegulator`` for LQR).
    """

    sample_period_s: float | None = None
    delay_samples: int = 0
    encoder_counts_per_rev: int | None = None
    velocity_source: str = "ideal"
    velocity_filter_hz: float | None = None
    gain: str = "emulation"


def _digital_rates() -> list:
    return [5.0, 10.0, 20.0, 50.0, 200.0, 1000.0, 5000.0]


@dataclass(kw_only=True)
class Digital:
    """The ``digital`` experiment's sweep.

    Attributes
    ----------
    sample_rates_hz : list of float
        Controller rates [Hz], each > 0 (default 5 Hz to 5 kHz).
    velocity_sources : list of str
        Of ``ideal``, ``difference``, ``observer``.
    designs : list of str
        Registered controller kinds whose law is affine (state feedback): pole placement, LQR, decoupling.
    gain : str
        ``emulation`` or ``discrete`` for every run.
    coarse_rate_hz, coarse_delay_samples, coarse_encoder_counts_per_rev : float, int, int
        The one run with a computation delay and a coarse encoder (differenced velocities, the first design).
    """

    sample_rates_hz: list[float] = field(default_factory=_digital_rates)
    velocity_sources: list[str] = field(default_factory=lambda: list(VELOCITY_SOURCES))
    designs: list[str] = field(default_factory=lambda: ["pole_placement", "lqr"])
    gain: str = "emulation"
    coarse_rate_hz: float = 1000.0
    coarse_delay_samples: int = 1
    coarse_encoder_counts_per_rev: int = 512


def _check_sampling(period, delay, counts, t_final: float, *, period_name: str, delay_name: str,
                    counts_name: str) -> None:
    """A sample period [s] (or None), a delay of whole samples and encoder counts (or None), each ConfigError
    naming its own field (the implementation section's, or the digital experiment's coarse run's)."""
    if period is not None:
        check_positive(period, period_name, "a sample period [s]")
        if period >= t_final:
            raise ConfigError(f"{period_name}: expected a period below simulation.t_final = {t_final} s, got {period}")
        check_run_count(t_final / period, period_name, "controller samples")
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise ConfigError(f"{delay_name}: expected a whole number of samples >= 0, got {delay!r}")
    if delay and period is None:
        raise ConfigError(f"{delay_name}: a delay of whole samples needs {period_name}")
    if period is not None and delay * period >= t_final:
        raise ConfigError(f"{delay_name}: {delay} samples of {period} s are longer than the horizon "
                          f"simulation.t_final = {t_final} s; expected a shorter delay")
    if counts is not None and (isinstance(counts, bool) or not isinstance(counts, int) or counts < 1):
        raise ConfigError(f"{counts_name}: expected a whole number of counts >= 1, got {counts!r}")


def validate_implementation(im: Implementation, path: str, t_final: float) -> None:
    """Check an implementation section; ConfigError naming ``path.<field>``."""
    _check_sampling(im.sample_period_s, im.delay_samples, im.encoder_counts_per_rev, t_final,
                    period_name=f"{path}.sample_period_s", delay_name=f"{path}.delay_samples",
                    counts_name=f"{path}.encoder_counts_per_rev")
    if im.velocity_source not in VELOCITY_SOURCES:
        raise ConfigError(f"{path}.velocity_source: expected one of {', '.join(VELOCITY_SOURCES)}, got "
                          f"{im.velocity_source!r}")
    if im.velocity_filter_hz is not None:
        check_positive(im.velocity_filter_hz, f"{path}.velocity_filter_hz", "a cut-off frequency [Hz]")
    if im.gain not in SAMPLED_GAINS:
        raise ConfigError(f"{path}.gain: expected one of {', '.join(SAMPLED_GAINS)}, got {im.gain!r}")


def validate_digital(dg: Digital, t_final: float) -> None:
    """Check the digital experiment's section; ConfigError naming ``digital.<field>``."""
    rates = list(dg.sample_rates_hz)
    if not rates:
        raise ConfigError("digital.sample_rates_hz: expected at least one rate")
    for i, r in enumerate(rates):
        check_positive(r, f"digital.sample_rates_hz[{i}]", "a rate [Hz]")
        check_run_count(r * t_final, f"digital.sample_rates_hz[{i}]", "controller samples")
    if not dg.velocity_sources or any(v not in VELOCITY_SOURCES for v in dg.velocity_sources):
        raise ConfigError(f"digital.velocity_sources: expected some of {', '.join(VELOCITY_SOURCES)}, got "
                          f"{dg.velocity_sources!r}")
    check_kind_list(dg.designs, "digital.designs")
    if dg.gain not in SAMPLED_GAINS:
        raise ConfigError(f"digital.gain: expected one of {', '.join(SAMPLED_GAINS)}, got {dg.gain!r}")
    check_positive(dg.coarse_rate_hz, "digital.coarse_rate_hz", "a rate [Hz]")
    _check_sampling(1.0 / dg.coarse_rate_hz, dg.coarse_delay_samples, dg.coarse_encoder_counts_per_rev, t_final,
                    period_name="digital.coarse_rate_hz", delay_name="digital.coarse_delay_samples",
                    counts_name="digital.coarse_encoder_counts_per_rev")


#: Reference profiles of a trajectory (``trajectory.profile``).
TRAJECTORY_PROFILES = ("quintic",)


@dataclass(kw_only=True)
class Trajectory:
    """A large motion for the ``tracking`` experiment: waypoints joined rest to rest.

    Attributes
    ----------
    waypoints_rad : list of lists of 3 float
        Joint angles [rad] (report order), the first where the arm starts. Default: from the design pose
        (link 1 hanging, link 2 level) to reaching out and up, joint 1 moving 1.17 rad.
    end_effector_targets_m : list of lists of 3 float or None
        Instead of ``waypoints_rad``: tool poses (x, y, phi) [m, m, rad] in the report's base frame, turned
        into joint angles by closed-form inverse kinematics.
    elbow : str
        ``down`` (q2 >= 0) or ``up`` (q2 <= 0): the inverse kinematics' branch.
    duration_s : float
        Time of each segment [s], > 0.
    profile : str
        ``quintic``: minimum jerk, zero velocity and acceleration at every waypoint.
    hold_s : float
        Time after the last waypoint [s], >= 0.
    designs : list of str
        Registered controller kinds the experiment runs.
    """

    waypoints_rad: list[list[float]] = field(default_factory=lambda: [[-1.5707963267948966, 1.5707963267948966, 0.0],
                                                                    [-0.4, 1.2, -0.6]])
    end_effector_targets_m: list[list[float]] | None = None
    elbow: str = "down"
    duration_s: float = 2.0
    profile: str = "quintic"
    hold_s: float = 1.0
    designs: list[str] = field(default_factory=lambda: ["pole_placement", "gravity_compensated", "computed_torque",
                                                       "gain_scheduled", "time_varying_lqr"])


def validate_trajectory(tr: Trajectory) -> None:
    """Check the trajectory section; ConfigError naming ``trajectory.<field>``."""
    if tr.end_effector_targets_m is not None:
        # (whether each target is in reach is the model layer's inverse kinematics, asked before any run)
        if len(tr.end_effector_targets_m) < 2:
            raise ConfigError("trajectory.end_effector_targets_m: expected at least two targets [x, y, phi]")
        for i, t in enumerate(tr.end_effector_targets_m):
            check_list(t, 3, f"trajectory.end_effector_targets_m[{i}]", "numbers [x m, y m, phi rad]")
    else:
        if len(tr.waypoints_rad) < 2:
            raise ConfigError("trajectory.waypoints_rad: expected at least two waypoints of 3 joint angles")
        for i, w in enumerate(tr.waypoints_rad):
            check_list(w, NUM_JOINTS, f"trajectory.waypoints_rad[{i}]", "joint angles [rad]")
    if tr.elbow not in ("up", "down"):
        raise ConfigError(f"trajectory.elbow: expected up or down, got {tr.elbow!r}")
    check_positive(tr.duration_s, "trajectory.duration_s", "a segment duration [s]")
    check_finite(tr.hold_s, "trajectory.hold_s")
    if tr.hold_s < 0:
        raise ConfigError(f"trajectory.hold_s: expected a time >= 0 s, got {tr.hold_s}")
    if tr.profile not in TRAJECTORY_PROFILES:
        raise ConfigError(f"trajectory.profile: expected one of {', '.join(TRAJECTORY_PROFILES)}, got {tr.profile!r}")
    check_kind_list(tr.designs, "trajectory.designs")


#: The most cells a workspace map may have (each one simulation per design).
MAX_WORKSPACE_CELLS = 10_000


@dataclass(kw_only=True)
class Workspace:
    """The ``workspace`` map: point-to-point moves from the design pose to a grid of targets over q1 and q2.

    A cell meets the spec when every joint's response has an overshoot of at most
    ``search.max_overshoot_pct``, settles within ``search.max_settling_time_s`` (the report's spec) and
    ends within ``max_final_error_pct`` of the cell's largest move of its target (a response that
    settles on the wrong pose does not meet it).

    Attributes
    ----------
    q1_offsets_rad, q2_offsets_rad : list of 2 float
        The targets' range about the design pose (``operating_point.q``) [rad], lower < upper.
    cells : list of 2 int
        Targets per joint over each range, evenly spaced ends included (each >= 2); q3 stays at the
        design pose's. An offset of 0 would be no move: an even count over a symmetric range has none.
    max_final_error_pct : float
        The final error allowed, in % of the cell's largest move; > 0.
    designs : list of str
        Registered controller kinds, designed at the design pose.
    block : int
        Cells per unit of parallel work; > 0.
    simulation : Simulation
        Each move's run (a 4 s horizon sampled every 2 ms at accuracy 1e-7, as the robustness sweep's).
    """

    q1_offsets_rad: list[float] = field(default_factory=lambda: [-1.5, 1.5])
    q2_offsets_rad: list[float] = field(default_factory=lambda: [-1.5, 1.5])
    cells: list[int] = field(default_factory=lambda: [8, 8])
    max_final_error_pct: float = 2.0
    designs: list[str] = field(default_factory=lambda: ["pole_placement", "gravity_compensated", "computed_torque",
                                                       "gain_scheduled"])
    block: int = 8
    simulation: Simulation = field(default_factory=lambda: _robustness_simulation())


def validate_workspace(ws: Workspace) -> None:
    """Check the workspace section; ConfigError naming ``workspace.<field>``."""
    for name in ("q1_offsets_rad", "q2_offsets_rad"):
        lo, hi = check_list(getattr(ws, name), 2, f"workspace.{name}", "offsets [lower, upper] rad")
        if not lo < hi:
            raise ConfigError(f"workspace.{name}: expected lower < upper, got [{lo}, {hi}]")
    check_list(ws.cells, 2, "workspace.cells", "integers (targets over q1, q2)")
    for i, n in enumerate(ws.cells):
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ConfigError(f"workspace.cells[{i}]: expected an integer >= 2 (targets over the range), got {n!r}")
    if ws.cells[0] * ws.cells[1] > MAX_WORKSPACE_CELLS:
        raise ConfigError(f"workspace.cells: expected at most {MAX_WORKSPACE_CELLS} cells, got "
                          f"{ws.cells[0]} x {ws.cells[1]} = {ws.cells[0] * ws.cells[1]}")
    offsets = []
    for name, n in (("q1_offsets_rad", ws.cells[0]), ("q2_offsets_rad", ws.cells[1])):
        lo, hi = getattr(ws, name)
        k = -lo / (hi - lo) * (n - 1)  # where 0 falls on the grid, in steps from its lower end
        offsets.append(lo <= 0 <= hi and abs(k - round(k)) < 1e-9)
    if all(offsets):
        raise ConfigError(f"workspace.cells: the grid {ws.cells[0]} x {ws.cells[1]} over q1_offsets_rad "
                          f"{list(ws.q1_offsets_rad)} and q2_offsets_rad {list(ws.q2_offsets_rad)} has a cell at the "
                          "design pose itself, which is no move; expected a grid that leaves it out (an even count "
                          "over a symmetric range)")
    check_positive(ws.max_final_error_pct, "workspace.max_final_error_pct", "a final error [%]")
    if isinstance(ws.block, bool) or not isinstance(ws.block, int) or ws.block <= 0:
        raise ConfigError(f"workspace.block: expected cells per block > 0, got {ws.block!r}")
    check_kind_list(ws.designs, "workspace.designs")
    _validate_simulation(ws.simulation, "workspace.simulation")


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
    name: str = "default"


# --- the controller kinds' schemas ---------------------------------------------------
def register_controller_schema(name: str, schema: type) -> None:
    """Make ``schema`` (a dataclass with ``validate(self, path)``) the controller kind ``name``.

    Its YAML tag is its class name; the :data:`Controller` union and the
    ``Design.controller`` field's type follow, so ``yaml_load_typed`` and the
    loader's schema walk accept it.  Registering a name again replaces its schema.

    Raises
    ------
    TypeError
        ``schema`` is not a dataclass with a ``validate`` method (a caller's bug).
    """
    if not (dataclasses.is_dataclass(schema) and callable(getattr(schema, "validate", None))):
        raise TypeError(f"{name}: a controller schema is a dataclass with validate(self, path)")
    for other, cls in CONTROLLER_SCHEMAS.items():
        if other != name and cls.__name__ == schema.__name__:
            raise TypeError(f"{name}: the tag !{schema.__name__} is already kind {other!r}")
    CONTROLLER_SCHEMAS[name] = schema
    _controller_union_changed()


def unregister_controller_schema(name: str) -> None:
    """Remove the kind ``name`` (a test's kind, say); the built-in ones stay available to re-register."""
    CONTROLLER_SCHEMAS.pop(name, None)
    _controller_union_changed()


def _controller_union_changed() -> None:
    global Controller
    Controller = Union[tuple(CONTROLLER_SCHEMAS.values())]
    # yaml_load_typed reads dataclasses.fields(); the loader's walk reads the annotations
    Design.__dataclass_fields__["controller"].type = Controller
    Design.__annotations__["controller"] = Controller


def controller_kind_name(spec) -> str:
    """The registered name of a controller spec's kind (``pole_placement`` for a ``PolePlacement``).

    Raises
    ------
    ConfigError
        For an object of no registered kind.
    """
    for name, cls in CONTROLLER_SCHEMAS.items():
        if type(spec) is cls:
            return name
    raise ConfigError(f"design.controller: unknown kind {type(spec).__name__}; expected one of "
                      f"{', '.join('!' + c.__name__ for c in CONTROLLER_SCHEMAS.values())}")


for _name, _schema in (("pole_placement", PolePlacement), ("lqr", Lqr), ("decoupling", Decoupling),
                       ("integral", Integral), ("computed_torque", ComputedTorque),
                       ("gravity_compensated", GravityCompensated), ("gain_scheduled", GainScheduled),
                       ("time_varying_lqr", TimeVaryingLqr)):
    register_controller_schema(_name, _schema)


# --- validation: one pass, dotted paths ---------------------------------------------
def colon_range_size(start: float, stop: float, step: float, name: str) -> int:
    """How many values MATLAB's ``start:step:stop`` has, without making them (a tiny step must cost nothing).

    Raises
    ------
    ConfigError
        For a non-finite value, a non-positive step or an empty range.
    """
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)):
        raise ConfigError(f"{name}: expected finite start, stop, step; got {start}, {stop}, {step}")
    if step <= 0:
        raise ConfigError(f"{name}: expected a step > 0, got {step}")
    if stop < start:
        raise ConfigError(f"{name}: empty search range {start}:{step}:{stop}; expected stop >= start")
    span = (stop - start) / step
    nearest = round(span)
    # a stop on the grid counts, whatever the rounding of the division (relative: large counts too)
    steps = nearest if abs(span - nearest) <= 1e-9 * max(1.0, abs(span)) else math.floor(span)
    return int(steps) + 1


def colon_range(start: float, stop: float, step: float, name: str):
    """MATLAB's ``start:step:stop`` (values rounded to 12 digits so 3:0.1:5 has 21 exact-looking values).

    Raises
    ------
    ConfigError
        For a non-finite value, a non-positive step or an empty range.
    """
    import numpy as np

    n = colon_range_size(start, stop, step, name)
    return np.round(start + step * np.arange(n), 12)


def check_finite(x: float, name: str) -> float:
    """``x`` if finite; else a ConfigError naming ``name``."""
    if not math.isfinite(x):
        raise ConfigError(f"{name}: expected a finite number, got {x!r}")
    return x


def check_list(values: list, n: int, name: str, what: str = "numbers") -> list:
    """``values`` if it has ``n`` finite entries; else a ConfigError naming ``name`` (or ``name[i]``)."""
    if len(values) != n:
        extra = " (one per joint)" if n == NUM_JOINTS else ""
        raise ConfigError(f"{name}: expected a list of {n} {what}{extra}, got {len(values)}")
    for i, v in enumerate(values):
        check_finite(v, f"{name}[{i}]")
    return values


def validate_arm(arm: Arm, p: str = "arm") -> None:
    """Check ``arm``'s physical values (part of :func:`validate`; the URDF generator calls it too)."""
    for f in dataclasses.fields(Arm):
        if f.name not in ("gravity", "rotor_model", "effort_limits"):
            check_list(getattr(arm, f.name), NUM_JOINTS, f"{p}.{f.name}")
    if arm.effort_limits is not None:
        check_list(arm.effort_limits, NUM_JOINTS, f"{p}.effort_limits")
        for i, e in enumerate(arm.effort_limits):
            if e <= 0:
                raise ConfigError(f"{p}.effort_limits[{i}]: expected a torque limit > 0 N m, got {e}")
    check_finite(arm.gravity, f"{p}.gravity")
    checks = (
        ("link_lengths", lambda v: v > 0, "expected a length > 0 m"),
        ("link_masses", lambda v: v > 0, "expected a mass > 0 kg"),
        ("motor_masses", lambda v: v > 0, "expected a mass > 0 kg"),
        ("link_inertias", lambda v: v >= 0, "non-physical inertia; expected >= 0 kg m^2"),
        ("rotor_inertias", lambda v: v >= 0, "non-physical inertia; expected >= 0 kg m^2"),
        ("gear_ratios", lambda v: 0 < v <= MAX_GEAR_RATIO,
         f"expected a gear ratio > 0 and at most {MAX_GEAR_RATIO:.0e} (no gearbox reduces more; beyond it the "
         "rotor's reflected inertia swamps the arm and its dynamics are lost to rounding)"),
    )
    for name, ok, msg in checks:
        for i, v in enumerate(getattr(arm, name)):
            if not ok(v):
                raise ConfigError(f"{p}.{name}[{i}]: {msg}, got {v}")
    for i in range(NUM_JOINTS):
        if not 0.0 <= arm.com_distances[i] <= arm.link_lengths[i]:
            raise ConfigError(
                f"{p}.com_distances[{i}]: centre of mass outside its link; expected "
                f"0 <= l <= a = {arm.link_lengths[i]} m, got {arm.com_distances[i]}"
            )
    if arm.gravity < 0:
        raise ConfigError(f"{p}.gravity: expected a magnitude >= 0 m/s^2, got {arm.gravity}")
    if arm.rotor_model not in ROTOR_MODELS:
        raise ConfigError(f"{p}.rotor_model: expected one of {', '.join(ROTOR_MODELS)}, got {arm.rotor_model!r}")
    if arm.rotor_model == "full":
        # The exact rotor representation (report erratum E5, docs/report-errata.md) moves (1 - k) I_m of
        # rotor i onto the body that carries motor i.  That body must stay
        # physically valid, so check it here rather than let Drake reject it.
        for i, izz in enumerate(arm.link_izz_full()):
            if izz < 0:
                raise ConfigError(
                    f"{p}.link_inertias[{i}]: with rotor_model full, link {i + 1} carries "
                    f"rotor terms that leave it a non-physical inertia {izz:.6g} kg m^2; "
                    "expected I_l + k_r I_m (own rotor) + (1 - k_r) I_m (next rotor) >= 0"
                )
        for i, k in enumerate(arm.gear_ratios):
            if k < 1.0:
                raise ConfigError(
                    f"{p}.gear_ratios[{i}]: rotor_model full is represented in Drake with a reflected "
                    f"inertia k (k - 1) I_m, which needs k >= 1; got {k} (use rotor_model reflected)"
                )


#: The largest ratio of the largest LQR weight to any other positive one.
MAX_WEIGHT_SPAN = 1e12
#: The largest gear ratio of a joint (harmonic drives reach about 160:1, stacked planetary stages a few 1000:1).
MAX_GEAR_RATIO = 1e4


def check_lqr_weights(Q: list, R: list, n: int, path: str) -> None:
    """Diagonal LQR weights: ``n`` entries of Q >= 0, three of R > 0; ConfigError naming ``path.Q[i]``."""
    check_list(Q, n, f"{path}.Q")
    check_list(R, NUM_JOINTS, f"{path}.R")
    for i, q in enumerate(Q):
        if q < 0:
            raise ConfigError(f"{path}.Q[{i}]: expected a weight >= 0 (Q positive semi-definite), got {q}")
    for i, r in enumerate(R):
        if r <= 0:
            raise ConfigError(f"{path}.R[{i}]: expected a weight > 0 (R positive definite), got {r}")
    # The Riccati solution (and the loop it gives) is lost to rounding when the weights span too many decades:
    # say which weight, rather than let the design fail later on a symptom ("a pole at 0").
    largest = max(max(Q), max(R))
    for name, values in (("R", R), ("Q", Q)):
        for i, w in enumerate(values):
            if w > 0 and largest / w > MAX_WEIGHT_SPAN:
                raise ConfigError(f"{path}.{name}[{i}]: {w:g} is {largest / w:.1e} times below the largest weight "
                                  f"{largest:g}; expected weights within {MAX_WEIGHT_SPAN:.0e} of each other (the "
                                  "Riccati solution is lost to rounding beyond)")


def check_kind_list(kinds: list, name: str) -> None:
    """A non-empty list of registered controller kinds, each once; ConfigError naming ``name`` or ``name[i]``."""
    if not kinds:
        raise ConfigError(f"{name}: expected at least one design kind")
    for i, kind in enumerate(kinds):
        if kind not in CONTROLLER_SCHEMAS:
            raise ConfigError(f"{name}[{i}]: expected one of {', '.join(CONTROLLER_SCHEMAS)}, got {kind!r}")
    if len(set(kinds)) != len(kinds):
        raise ConfigError(f"{name}: expected each kind once, got {kinds}")


def check_positive(x: float, name: str, what: str = "a value") -> None:
    """A finite number > 0; ConfigError naming ``name``."""
    check_finite(x, name)
    if x <= 0:
        raise ConfigError(f"{name}: expected {what} > 0, got {x}")


def check_alpha(alpha: list, allow_unstable: bool, name: str) -> None:
    """Three finite real-part magnitudes [1/s], > 0 unless ``allow_unstable``; ConfigError naming ``name``."""
    check_list(alpha, NUM_JOINTS, name)
    for i, a in enumerate(alpha):
        if a <= 0 and not allow_unstable:
            raise ConfigError(
                f"{name}[{i}]: expected alpha > 0 (poles -alpha +- jw in the left half-plane), "
                f"got {a} (allow_unstable: true accepts it)"
            )


def normalize(s: Scenario) -> Scenario:
    """Fold the flat keys of earlier files into their new places (in place), then :func:`validate`.

    ``design.alpha`` / ``design.allow_unstable`` go into a ``PolePlacement``
    controller, ``design.observer_factor`` into the Luenberger observer,
    ``simulation.accuracy`` into ``simulation.simulator.accuracy``.
    """
    d = s.design
    # messages name the key the user wrote
    if d.alpha is not None:
        check_alpha(d.alpha, bool(d.allow_unstable), "design.alpha")
    if d.observer_factor is not None:
        check_positive(d.observer_factor, "design.observer_factor", "a factor")
    if s.simulation.accuracy is not None:
        check_positive(s.simulation.accuracy, "simulation.accuracy")
    if d.alpha is not None or d.allow_unstable is not None:
        pp = d.pole_placement
        if d.alpha is not None:
            pp.alpha = d.alpha
        if d.allow_unstable is not None:
            pp.allow_unstable = d.allow_unstable
    if d.observer_factor is not None:
        d.observer.factor = d.observer_factor
    d.alpha = d.observer_factor = d.allow_unstable = None
    if s.simulation.accuracy is not None:
        s.simulation.simulator.accuracy = s.simulation.accuracy
        s.simulation.accuracy = None
    validate(s)
    return s


#: The most samples a run records, integrator steps its step size forces, or held noise samples it draws: past
#: this a run allocates gigabytes or takes hours, which no scenario means.
MAX_RUN_STEPS = 1_000_000
#: The most samples a robustness sweep keeps (its arrays hold ~9 KB of traces per sample and design).
MAX_SWEEP_SAMPLES = 100_000
#: The slowest real-time rate a simulation may be held to (0: as fast as it can).
MIN_REALTIME_RATE = 0.01


def check_sweep_samples(samples: int, name: str) -> None:
    """``samples`` > 0 and at most :data:`MAX_SWEEP_SAMPLES`; else a ConfigError naming ``name``."""
    if samples <= 0:
        raise ConfigError(f"{name}: expected a number of samples > 0, got {samples}")
    if samples > MAX_SWEEP_SAMPLES:
        raise ConfigError(f"{name}: expected at most {MAX_SWEEP_SAMPLES} samples (the sweep keeps every sample's "
                          f"results in memory), got {samples}")


def check_run_count(count: float, name: str, what: str) -> None:
    """A ConfigError naming ``name`` when a run would need more than :data:`MAX_RUN_STEPS` ``what``."""
    if count > MAX_RUN_STEPS:
        raise ConfigError(f"{name}: gives {count:.3g} {what} per run; expected at most {MAX_RUN_STEPS} "
                          "(a coarser value or a shorter t_final)")


#: The smallest reference step [rad]: a smaller one sits at the integrator's error level (accuracy 1e-9 of
#: states of order 1), and its normalized metrics would be rounding noise divided by the step.
MIN_STEP_RAD = 1e-6


def _validate_simulation(sim: Simulation, p: str) -> None:
    for name in ("t_final", "log_period", "nonlinear_step", "divergence_bound"):
        check_positive(getattr(sim, name), f"{p}.{name}")
    if sim.nonlinear_step < MIN_STEP_RAD:
        raise ConfigError(f"{p}.nonlinear_step: expected a step >= {MIN_STEP_RAD:g} rad (smaller ones are at the "
                          f"integrator's error level), got {sim.nonlinear_step:g}")
    if sim.log_period > sim.t_final:
        raise ConfigError(f"{p}.log_period: expected a period <= {p}.t_final = {sim.t_final} s, got {sim.log_period}")
    check_run_count(sim.t_final / sim.log_period, f"{p}.log_period", "recorded samples")
    _validate_simulator(sim.simulator, f"{p}.simulator", sim.t_final)


def _validate_simulator(sc: SimulatorConfig, p: str, t_final: float) -> None:
    if sc.integration_scheme not in INTEGRATION_SCHEMES:
        raise ConfigError(
            f"{p}.integration_scheme: expected one of {', '.join(INTEGRATION_SCHEMES)}, "
            f"got {sc.integration_scheme!r}"
        )
    check_positive(sc.accuracy, f"{p}.accuracy")
    check_positive(sc.max_step_size, f"{p}.max_step_size")
    check_run_count(t_final / sc.max_step_size, f"{p}.max_step_size", "integrator steps at least")
    check_finite(sc.target_realtime_rate, f"{p}.target_realtime_rate")
    if sc.target_realtime_rate != 0 and not sc.target_realtime_rate >= MIN_REALTIME_RATE:
        raise ConfigError(f"{p}.target_realtime_rate: expected 0 (as fast as it can) or a rate >= "
                          f"{MIN_REALTIME_RATE:g} (a run would take over {t_final / MIN_REALTIME_RATE:g} s), "
                          f"got {sc.target_realtime_rate:g}")


def validate(s: Scenario) -> None:
    """Check every physical value of ``s``; the first problem raises.

    Raises
    ------
    ConfigError
        ``"<dotted.path>: <what was expected>, got <value>"``.
    """
    validate_arm(s.arm)
    check_list(s.operating_point.q, NUM_JOINTS, "operating_point.q")
    check_list(s.operating_point.tau, NUM_JOINTS, "operating_point.tau")

    controller_kind_name(s.design.controller)  # a kind that is registered ...
    s.design.controller.validate("design.controller")  # ... checks its own values
    if type(s.design.observer) not in (Luenberger, Kalman):
        raise ConfigError(f"design.observer: unknown kind {type(s.design.observer).__name__}; "
                          "expected !Luenberger or !Kalman")
    s.design.observer.validate("design.observer")
    check_list(s.design.estimation_error, 2 * NUM_JOINTS, "design.estimation_error", "numbers (x_hat(0) - x(0))")

    for k in (1, 2, 3):
        name = f"search.alpha{k}"
        v = getattr(s.search, name.split(".")[1])
        if len(v) != 3:
            raise ConfigError(f"{name}: expected [start, stop, step], got {v!r}")
    s.search.grid_sizes()  # finite, ordered, a step > 0: checked without making the grids
    for k in (1, 2, 3):
        start = round(getattr(s.search, f"alpha{k}")[0], 12)
        if start <= 0:
            raise ConfigError(
                f"search.alpha{k}: expected a range of alphas > 0 (poles in the left half-plane), starts at {start:g}"
            )
    check_positive(s.search.max_overshoot_pct, "search.max_overshoot_pct")
    check_positive(s.search.max_settling_time_s, "search.max_settling_time_s")
    if s.search.placement not in SEARCH_PLACEMENTS:
        raise ConfigError(f"search.placement: expected one of {', '.join(SEARCH_PLACEMENTS)}, "
                          f"got {s.search.placement!r}")

    sim = s.simulation
    _validate_simulation(sim, "simulation")

    d = s.disturbance
    if d.shape not in DISTURBANCE_SHAPES:
        raise ConfigError(f"disturbance.shape: expected one of {', '.join(DISTURBANCE_SHAPES)}, got {d.shape!r}")
    if d.joint not in (1, 2, 3):
        raise ConfigError(f"disturbance.joint: expected 1, 2 or 3 (a joint of the arm), got {d.joint}")
    check_finite(d.torque_Nm, "disturbance.torque_Nm")
    check_finite(d.start_s, "disturbance.start_s")
    if not 0 <= d.start_s < sim.t_final:
        raise ConfigError(f"disturbance.start_s: expected 0 <= start < simulation.t_final = {sim.t_final} s, "
                          f"got {d.start_s}")
    check_positive(d.duration_s, "disturbance.duration_s")
    check_positive(d.frequency_hz, "disturbance.frequency_hz")
    if d.shape == "sine":  # its source is piecewise linear through 256 samples a period
        check_run_count(256 * d.frequency_hz * (max(sim.t_final, d.start_s) + 1.0), "disturbance.frequency_hz",
                        "source samples")

    nz = s.noise
    kalman = isinstance(s.design.observer, Kalman)
    for name in ("measurement_intensity", "process_intensity"):
        values = check_list(getattr(nz, name), NUM_JOINTS, f"noise.{name}")
        for i, v in enumerate(values):
            if v < 0 or (kalman and v == 0):
                need = "> 0 (the Kalman filter's W, V must be definite)" if kalman else ">= 0"
                raise ConfigError(f"noise.{name}[{i}]: expected an intensity {need}, got {v}")
    check_positive(nz.sample_period_s, "noise.sample_period_s")
    if nz.sample_period_s > sim.t_final:
        raise ConfigError(f"noise.sample_period_s: expected a period <= simulation.t_final = {sim.t_final} s, "
                          f"got {nz.sample_period_s}")
    check_run_count(sim.t_final / nz.sample_period_s, "noise.sample_period_s", "held noise samples")
    if not 0 <= nz.seed < 2**32:
        raise ConfigError(f"noise.seed: expected an integer 0 <= seed < 2^32, got {nz.seed}")
    _validate_simulator(nz.simulator, "noise.simulator", sim.t_final)

    rb = s.robustness
    check_sweep_samples(rb.samples, "robustness.samples")
    if rb.block <= 0:
        raise ConfigError(f"robustness.block: expected samples per block > 0, got {rb.block}")
    if not 0 <= rb.seed < 2**32:
        raise ConfigError(f"robustness.seed: expected an integer 0 <= seed < 2^32, got {rb.seed}")
    for name in UNCERTAIN_PARAMETERS:
        v = getattr(rb.uncertainty, name)
        check_finite(v, f"robustness.uncertainty.{name}")
        if v < 0:
            raise ConfigError(f"robustness.uncertainty.{name}: expected a relative spread >= 0, got {v}")
    if rb.uncertainty.distribution not in UNCERTAINTY_DISTRIBUTIONS:
        raise ConfigError(f"robustness.uncertainty.distribution: expected one of "
                          f"{', '.join(UNCERTAINTY_DISTRIBUTIONS)}, got {rb.uncertainty.distribution!r}")
    check_kind_list(rb.designs, "robustness.designs")
    _validate_simulation(rb.simulation, "robustness.simulation")
    validate_implementation(s.implementation, "implementation", sim.t_final)
    validate_digital(s.digital, sim.t_final)
    validate_trajectory(s.trajectory)
    validate_workspace(s.workspace)
