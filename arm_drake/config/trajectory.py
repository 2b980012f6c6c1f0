"""The ``trajectory`` section: a large motion for the ``tracking`` experiment, with its validation.
"""

from dataclasses import dataclass, field

from ..errors import ConfigError
from .checks import MAX_RUN_STEPS, check_finite, check_list, check_positive
from .constants import NUM_JOINTS
from .controllers import check_kind_list


#: Reference profiles of a trajectory (``trajectory.profile``).
TRAJECTORY_PROFILES = ("quintic",)
#: The shortest segment [s]: a quintic over less asks accelerations of 1e6 rad/s^2 per rad moved, and Drake's
#: polynomial breaks need distinct times far above its epsilon.
MIN_SEGMENT_S = 1e-3
#: The tracking runs' logging period [s] (``arm_drake.experiments.tracking.LOG_PERIOD_S``): what bounds a
#: motion's length through the samples a run may record.
TRACKING_LOG_PERIOD_S = 0.005
#: The longest motion and hold [s]: :data:`MAX_RUN_STEPS` samples of :data:`TRACKING_LOG_PERIOD_S`.
MAX_TOTAL_S = MAX_RUN_STEPS * TRACKING_LOG_PERIOD_S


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
    if tr.duration_s < MIN_SEGMENT_S:
        raise ConfigError(f"trajectory.duration_s: expected a segment of at least {MIN_SEGMENT_S:g} s (a shorter "
                          f"one asks unbounded accelerations), got {tr.duration_s:g}")
    check_finite(tr.hold_s, "trajectory.hold_s")
    if tr.hold_s < 0:
        raise ConfigError(f"trajectory.hold_s: expected a time >= 0 s, got {tr.hold_s}")
    segments = max(len(tr.end_effector_targets_m or tr.waypoints_rad) - 1, 1)
    # before any work: a run records the motion and the hold every TRACKING_LOG_PERIOD_S
    longest = MAX_TOTAL_S
    for name, total in (("duration_s", segments * tr.duration_s), ("hold_s", segments * tr.duration_s + tr.hold_s)):
        if total > longest:
            raise ConfigError(f"trajectory.{name}: the motion and its hold would last {total:.3g} s; expected at "
                              f"most {longest:g} s ({MAX_RUN_STEPS} samples of {TRACKING_LOG_PERIOD_S:g} s)")
    if tr.profile not in TRAJECTORY_PROFILES:
        raise ConfigError(f"trajectory.profile: expected one of {', '.join(TRAJECTORY_PROFILES)}, got {tr.profile!r}")
    check_kind_list(tr.designs, "trajectory.designs")
