"""The ``arm`` and ``operating_point`` sections: the arm's physical parameters and its pose, with their
validation.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional

from ..errors import ConfigError
from .checks import MAX_GEAR_RATIO, check_finite, check_list
from .constants import NUM_JOINTS, ROTOR_MODELS
from .drivetrain import Drivetrain, validate_drivetrain


def three(*values):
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
    drivetrain : Drivetrain
        Gearbox friction, backlash, joint elasticity and motor limits of the nonlinear arm (all off by
        default; see :mod:`arm_drake.config.drivetrain`).  The design model ignores it.
    """

    link_lengths: list[float] = three(0.5, 0.5, 0.5)
    com_distances: list[float] = three(0.25, 0.25, 0.25)
    link_masses: list[float] = three(0.5, 0.5, 0.5)
    link_inertias: list[float] = three(*(0.5 * 0.5**2 / 12,) * 3)
    motor_masses: list[float] = three(0.5, 0.5, 0.5)
    rotor_inertias: list[float] = three(*(0.5 * 0.01**2,) * 3)
    gear_ratios: list[float] = three(100.0, 100.0, 100.0)
    gravity: float = 9.81
    rotor_model: str = "full"
    effort_limits: Optional[list[float]] = None
    drivetrain: Drivetrain = field(default_factory=Drivetrain)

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

    q: list[float] = three(-math.pi / 2, math.pi / 2, 0.0)
    tau: list[float] = three(0.0, 0.0, 0.0)


def validate_arm(arm: Arm, p: str = "arm") -> None:
    """Check ``arm``'s physical values (part of :func:`validate`; the URDF generator calls it too)."""
    for f in dataclasses.fields(Arm):
        if f.name not in ("gravity", "rotor_model", "effort_limits", "drivetrain"):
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
    validate_drivetrain(arm.drivetrain, arm.rotor_inertias, f"{p}.drivetrain")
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


def validate_operating_point(op: OperatingPoint) -> None:
    """Check the ``operating_point`` section."""
    check_list(op.q, NUM_JOINTS, "operating_point.q")
    check_list(op.tau, NUM_JOINTS, "operating_point.tau")
