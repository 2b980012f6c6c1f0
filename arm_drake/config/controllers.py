"""The controller kinds' schemas (``!PolePlacement``, ``!Lqr``, ...), each checking its own values, and the
registry of schemas by kind name.
"""

import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from .arm import three
from .checks import check_alpha, check_list, check_lqr_weights, check_positive
from .constants import NUM_JOINTS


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

    alpha: list[float] = three(5.0, 7.5, 7.3)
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
    R: list[float] = three(0.1, 0.1, 0.1)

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

    alpha: list[float] = three(5.0, 7.5, 7.3)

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

    alpha: list[float] = three(5.0, 7.5, 7.3)
    integrator_poles: list[float] = three(-2.0, -2.5, -3.0)
    anti_windup: bool = True
    tracking_time_s: float = 0.1
    method: str = "place"
    Q: list[float] = field(default_factory=lambda: [1.0] * 6 + [10.0] * 3)
    R: list[float] = three(0.1, 0.1, 0.1)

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

    alpha: list[float] = three(5.0, 7.5, 7.3)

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

    alpha: list[float] = three(5.0, 7.5, 7.3)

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

    alpha: list[float] = three(5.0, 7.5, 7.3)
    poses_per_joint: list[int] = three(25, 25, 25)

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


#: The built-in kinds' schemas by name, in the order the experiments run them (``pole_placement``: the name in
#: JSON and ``robustness.designs``; the YAML tag is the class name, ``!PolePlacement``). The configuration
#: knows them statically, so a scenario loads without importing the layers above it (or Drake); the kinds
#: themselves (``arm_drake.systems.kinds``) register the same schemas with their designs and controllers.
BUILTIN_SCHEMAS = {"pole_placement": PolePlacement, "lqr": Lqr, "decoupling": Decoupling, "integral": Integral,
                   "computed_torque": ComputedTorque, "gravity_compensated": GravityCompensated,
                   "gain_scheduled": GainScheduled, "time_varying_lqr": TimeVaryingLqr}

#: The registered kinds' schemas by name: the built-in ones, then the users' (a plugin's
#: ``arm_drake.systems.kinds.register_controller_kind``, through
#: :func:`arm_drake.config.design.register_controller_schema`). The first is what an untagged mapping means.
CONTROLLER_SCHEMAS: dict = {}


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


def check_kind_list(kinds: list, name: str) -> None:
    """A non-empty list of registered controller kinds, each once; ConfigError naming ``name`` or ``name[i]``."""
    if not kinds:
        raise ConfigError(f"{name}: expected at least one design kind")
    for i, kind in enumerate(kinds):
        if kind not in CONTROLLER_SCHEMAS:
            raise ConfigError(f"{name}[{i}]: expected one of {', '.join(CONTROLLER_SCHEMAS)}, got {kind!r}")
    if len(set(kinds)) != len(kinds):
        raise ConfigError(f"{name}: expected each kind once, got {kinds}")
