"""The arm's ``drivetrain`` section (``arm.drivetrain``): gearbox friction, backlash, joint elasticity and the
motors' electrical limits, all off by default.

The section belongs to the arm because it is the arm's physics: every place that builds the nonlinear arm
(every command, the sweep, the scripts) gets it through
:func:`~arm_drake.systems.plants.AddPlant`.  The design model stays the report's rigid, frictionless arm
driven by ideal torques: a controller is designed on the nominal model and checked on the real one.

Every value is per joint, in joint-side units (after the gear): torques in N m at the joint, angles in rad
of the joint, velocities in rad/s of the joint.
"""


import math
from dataclasses import dataclass, field
from typing import Optional

from ..errors import ConfigError
from .checks import check_finite, check_list
from .constants import NUM_JOINTS


#: The regularization's default width [rad/s]: 2 % of the speeds of the experiments' 0.05 rad steps (about
#: 0.05 rad/s), so the friction is at its Coulomb level wherever a joint really moves. The price of a smooth
#: law: a torque below the level lets the joint creep at up to w_s atanh(tau / F_c) (2.6e-3 rad/s at 99 %);
#: a narrower width sticks harder and makes the dynamics stiffer (1e-4 costs ten times the integrator steps).
DEFAULT_STICTION_VELOCITY = 1e-3


#: The bounds of each drivetrain value, by physics and by work: (low, high, unit, why). Friction of at most
#: 1000 (a hundred times the 7.4 N m that holds the arm); a regularization an integrator steps through (1e-4
#: rad/s already costs ten times the steps); springs that carry the arm's gravity (below 100 N m/rad they
#: fold under it) and that the integrator resolves (above 1e7 N m/rad the motor's mode is faster than 4000
#: rad/s); a motor's constants within a hundred times any industrial one's.
BOUNDS = {
    "viscous_friction_Nm_s_per_rad": (0.0, 1e3, "N m s/rad", "a gearbox's damping"),
    "coulomb_friction_Nm": (0.0, 1e3, "N m", "a gearbox's friction"),
    "stiction_velocity_rad_per_s": (1e-5, 10.0, "rad/s", "a width the integrator steps through"),
    "joint_stiffness_Nm_per_rad": (100.0, 1e7, "N m/rad", "a spring that carries the arm and that the "
                                                          "integrator resolves"),
    "torque_constant_Nm_per_A": (1e-4, 10.0, "N m/A", "a motor's torque constant"),
    "resistance_ohm": (1e-4, 1e3, "ohm", "a motor's winding"),
    "voltage_limit_V": (0.1, 1e4, "V", "an amplifier's supply"),
    "current_limit_A": (1e-3, 1e3, "A", "an amplifier's current limit"),
}


def check_drivetrain_value(field_name: str, v: float, name: str) -> float:
    """``v`` within :data:`BOUNDS` of ``field_name``; else a ConfigError naming ``name``."""
    check_finite(v, name)
    lo, hi, unit, what = BOUNDS[field_name]
    if not v <= hi:
        raise ConfigError(f"{name}: expected {what} of at most {hi:g} {unit}, got {v}")
    if lo > 0 and 0 < v < lo:
        raise ConfigError(f"{name}: expected {what} of at least {lo:g} {unit}, got {v}")
    return v


def _three(*values):
    return field(default_factory=lambda: list(values))


@dataclass(kw_only=True)
class Motor:
    """A brushed DC motor per joint, driven by a voltage-limited, current-limited amplifier.

    The joint torque it can give at joint speed w is
    ``k_r Kt (V - Ke k_r w) / R`` (Ke = Kt in SI units), within ``+-k_r Kt I_max``.

    The defaults are those of a 150 W brushed DC motor at 24 V (the order of Maxon's RE 40 data sheet:
    Kt = 30.2 mN m/A, R = 0.299 ohm, 24 V, about 6 A continuous).

    Attributes
    ----------
    torque_constant_Nm_per_A : list of 3 float
        Kt [N m/A] (also the back-EMF constant Ke [V s/rad]); > 0.
    resistance_ohm : list of 3 float
        Terminal resistance R [ohm]; > 0.
    voltage_limit_V : list of 3 float
        The amplifier's supply V_max [V]; > 0.
    current_limit_A : list of 3 float
        The amplifier's current limit I_max [A]; > 0.
    """

    torque_constant_Nm_per_A: list[float] = _three(0.0302, 0.0302, 0.0302)
    resistance_ohm: list[float] = _three(0.299, 0.299, 0.299)
    voltage_limit_V: list[float] = _three(24.0, 24.0, 24.0)
    current_limit_A: list[float] = _three(6.0, 6.0, 6.0)


@dataclass(kw_only=True)
class Drivetrain:
    """Gearbox friction, backlash, joint elasticity and motor limits of each joint (all off by default).

    Attributes
    ----------
    viscous_friction_Nm_s_per_rad : list of 3 float
        b_i: friction torque -b_i w [N m s/rad] on the motor side of the gear (Drake's joint damping on a
        rigid joint); >= 0.
    coulomb_friction_Nm : list of 3 float
        F_c,i: the Coulomb level [N m]; >= 0.  Regularized as ``-F_c tanh(w / w_s)`` (smooth, so a
        continuous integrator can step through zero velocity): within the stiction velocity the gear
        behaves as a stiff viscous damper of slope F_c / w_s, and a torque below F_c moves the joint only
        at a creep speed below ``w_s atanh(tau / F_c)``.
    stiction_velocity_rad_per_s : list of 3 float
        w_s: the regularization's width [rad/s]; > 0.
    backlash_rad : list of 3 float
        The total play between the motor and the link [rad]; >= 0.  The gear transmits no torque while the
        deflection is inside +-backlash/2 (a dead zone before the mesh's stiffness); it needs
        ``joint_stiffness_Nm_per_rad``.
    joint_stiffness_Nm_per_rad : list of 3 float, optional
        None: rigid joints.  Otherwise the motor (its reflected rotor inertia k_r^2 I_m) and the link are
        separate inertias coupled by a spring of this stiffness [N m/rad] (> 0), and the encoder measures
        the motor side.
    motor : Motor, optional
        None: ideal torque sources.  Otherwise each joint's torque is limited by its motor's
        torque-speed line and current limit.
    """

    viscous_friction_Nm_s_per_rad: list[float] = _three(0.0, 0.0, 0.0)
    coulomb_friction_Nm: list[float] = _three(0.0, 0.0, 0.0)
    stiction_velocity_rad_per_s: list[float] = _three(*(DEFAULT_STICTION_VELOCITY,) * NUM_JOINTS)
    backlash_rad: list[float] = _three(0.0, 0.0, 0.0)
    joint_stiffness_Nm_per_rad: Optional[list[float]] = None
    motor: Optional[Motor] = None

    def elastic(self) -> bool:
        """Whether the motors and links are separate inertias (a joint stiffness is set)."""
        return self.joint_stiffness_Nm_per_rad is not None

    def active(self) -> bool:
        """Whether any effect is on (else the plant is the report's rigid, ideal arm)."""
        return (self.elastic() or self.motor is not None or any(self.viscous_friction_Nm_s_per_rad)
                or any(self.coulomb_friction_Nm) or any(self.backlash_rad))


def validate_drivetrain(d: Drivetrain, rotor_inertias, p: str = "arm.drivetrain") -> None:
    """Check the ``drivetrain`` section (part of :func:`~arm_drake.config.validate_arm`).

    Raises
    ------
    ConfigError
        Naming the field and the expected value.
    """
    rules = (
        ("viscous_friction_Nm_s_per_rad", lambda v: v >= 0, "expected a damping >= 0 N m s/rad"),
        ("coulomb_friction_Nm", lambda v: v >= 0, "expected a friction level >= 0 N m"),
        ("stiction_velocity_rad_per_s", lambda v: v > 0, "expected a regularization width > 0 rad/s"),
        ("backlash_rad", lambda v: 0 <= v < math.pi, "expected a play >= 0 and < pi rad"),
    )
    for name, ok, msg in rules:
        values = check_list(getattr(d, name), NUM_JOINTS, f"{p}.{name}")
        for i, v in enumerate(values):
            if not ok(v):
                raise ConfigError(f"{p}.{name}[{i}]: {msg}, got {v}")
            if name in BOUNDS:
                check_drivetrain_value(name, v, f"{p}.{name}[{i}]")
    for i, (ws, fc) in enumerate(zip(d.stiction_velocity_rad_per_s, d.coulomb_friction_Nm)):
        if fc == 0 and ws != DEFAULT_STICTION_VELOCITY:
            raise ConfigError(f"{p}.stiction_velocity_rad_per_s[{i}]: the width of the Coulomb friction's "
                              f"regularization, and joint {i + 1} has none; expected {p}.coulomb_friction_Nm[{i}] "
                              f"> 0 N m, or the default {DEFAULT_STICTION_VELOCITY} rad/s")
    if d.joint_stiffness_Nm_per_rad is not None:
        for i, v in enumerate(check_list(d.joint_stiffness_Nm_per_rad, NUM_JOINTS, f"{p}.joint_stiffness_Nm_per_rad")):
            if v <= 0:
                raise ConfigError(f"{p}.joint_stiffness_Nm_per_rad[{i}]: expected a stiffness > 0 N m/rad "
                                  f"(null for rigid joints), got {v}")
            check_drivetrain_value("joint_stiffness_Nm_per_rad", v, f"{p}.joint_stiffness_Nm_per_rad[{i}]")
        for i, im in enumerate(rotor_inertias):
            if im <= 0:
                raise ConfigError(f"arm.rotor_inertias[{i}]: an elastic joint's motor side is the rotor's "
                                  f"inertia; expected > 0 kg m^2 with {p}.joint_stiffness_Nm_per_rad, got {im}")
    elif any(d.backlash_rad):
        i = next(i for i, b in enumerate(d.backlash_rad) if b)
        raise ConfigError(f"{p}.backlash_rad[{i}]: the play sits before the gear mesh's stiffness; expected "
                          f"{p}.joint_stiffness_Nm_per_rad set (a list of 3 stiffnesses > 0 N m/rad)")
    if d.motor is not None:
        m, q = d.motor, f"{p}.motor"
        for name, unit in (("torque_constant_Nm_per_A", "N m/A"), ("resistance_ohm", "ohm"),
                           ("voltage_limit_V", "V"), ("current_limit_A", "A")):
            for i, v in enumerate(check_list(getattr(m, name), NUM_JOINTS, f"{q}.{name}")):
                check_finite(v, f"{q}.{name}[{i}]")
                if v <= 0:
                    raise ConfigError(f"{q}.{name}[{i}]: expected a value > 0 {unit}, got {v}")
                check_drivetrain_value(name, v, f"{q}.{name}[{i}]")


__all__ = ["BOUNDS", "DEFAULT_STICTION_VELOCITY", "Drivetrain", "Motor", "check_drivetrain_value",
           "validate_drivetrain"]
