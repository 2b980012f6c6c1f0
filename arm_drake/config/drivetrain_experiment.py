"""The ``drivetrain_experiment`` section: the cases and sweeps of ``arm-drake experiment drivetrain``, with
its validation (the arm's own drivetrain is :mod:`.drivetrain`).
"""

import math
from dataclasses import dataclass, field
from typing import Optional

from ..errors import ConfigError
from .checks import check_finite
from .constants import NUM_JOINTS
from .controllers import CONTROLLER_SCHEMAS, check_kind_list
from .drivetrain import DEFAULT_STICTION_VELOCITY, Drivetrain, Motor, check_drivetrain_value, validate_drivetrain
from .remedies import MAX_FRICTION_SCALE, Remedy, default_remedies
from .simulation import Simulation, sweep_simulation, validate_simulation


def _drivetrain_simulation():
    sim = sweep_simulation()
    return Simulation(t_final=6.0, log_period=sim.log_period, simulator=sim.simulator)


@dataclass(kw_only=True)
class DrivetrainExperiment:
    """``arm-drake experiment drivetrain``: the designs on the arm with each drivetrain effect, then all.

    Each case sets one effect on every joint (the same value on each) over the scenario's ideal arm; ``all``
    sets them together (its spring is ``joint_stiffness_Nm_per_rad``).  Each sweep varies one effect's value
    to find where each design stops meeting the spec.  The defaults are typical values, each with its reason:

    - friction: 0.5 N m Coulomb and 0.2 N m s/rad viscous at the joint, a few percent of the 7.4 N m that
      holds joint 1 at the design pose, the order of a small planetary gearhead's no-load running torque
      seen at its output;
    - backlash: 0.5 deg = 0.0087 rad, a low-cost planetary gearhead's (precision ones have under 0.1 deg);
    - elasticity: 5000 N m/rad, the order of a size-14 to size-17 harmonic drive's torsional stiffness;
    - motor limits: :class:`Motor`'s defaults (a 150 W brushed DC motor at 24 V, 6 A).

    Attributes
    ----------
    viscous_friction_Nm_s_per_rad, coulomb_friction_Nm : float
        The friction case's values (>= 0; the Coulomb level > 0).
    stiction_velocity_rad_per_s : float
        The Coulomb friction's regularization width [rad/s] (> 0).
    backlash_rad : float
        The backlash case's total play (> 0, < pi).
    mesh_stiffness_Nm_per_rad : float
        The backlash case's gear mesh beyond the play [N m/rad] (> 0): stiff, so the case shows the play.
    joint_stiffness_Nm_per_rad : float
        The elasticity case's spring [N m/rad] (> 0).
    motor : Motor
        The motor-limits case's motors.
    designs : list of str, optional
        The registered controller kinds each case runs, designed on the nominal arm at the gravity-compensated
        equilibrium; None (the default): every registered kind.
    remedies : list of Remedy
        Designs with remedies (friction compensation, a disturbance observer, the encoders' side), each run
        on every case beside ``designs`` (at most 32): by default each remedy on pole placement and on
        integral action.
    sweep_designs : list of str
        The kinds each sweep runs (they run the cases too): the report's pole placement and integral action,
        whose stiction and hunting the sweeps are for.
    coulomb_sweep_Nm, backlash_sweep_rad, stiffness_sweep_Nm_per_rad, current_limit_sweep_A : list of float
        The values each sweep runs (each > 0, at most 16): one effect at a time at each value (the backlash
        sweep on the mesh stiffness, the current-limit sweep on the case's motor).
    friction_scale_sweep : list of float
        The factors (> 0, at most 10; at most 16) the friction sweep scales each friction-compensating remedy's
        model by (its ``scale``), on the friction case, for the remedies of the swept kinds: what a wrong
        model costs.
    max_final_error_pct : float
        A pair meets the spec when it also ends within this % of the step of its target (> 0): friction
        can stop a joint short of its target and still "settle".
    limit_cycle_amplitude_rad : float
        The smallest oscillation over the run's last quarter counted as a limit cycle [rad] (> 0).
    simulation : Simulation
        Each run (6 s, RK5 at 1e-7: the elastic joints' resonance makes 1e-9 costly).
    """

    viscous_friction_Nm_s_per_rad: float = 0.2
    coulomb_friction_Nm: float = 0.5
    stiction_velocity_rad_per_s: float = DEFAULT_STICTION_VELOCITY
    backlash_rad: float = 0.0087
    mesh_stiffness_Nm_per_rad: float = 20000.0
    joint_stiffness_Nm_per_rad: float = 5000.0
    motor: Motor = field(default_factory=Motor)
    designs: Optional[list[str]] = None
    remedies: list[Remedy] = field(default_factory=default_remedies)
    sweep_designs: list[str] = field(default_factory=lambda: ["pole_placement", "integral"])
    coulomb_sweep_Nm: list[float] = field(default_factory=lambda: [0.01, 0.03, 0.1, 0.3, 1.0])
    backlash_sweep_rad: list[float] = field(default_factory=lambda: [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01])
    stiffness_sweep_Nm_per_rad: list[float] = field(default_factory=lambda: [50000.0, 20000.0, 10000.0, 5000.0,
                                                                             2000.0, 1000.0])
    current_limit_sweep_A: list[float] = field(default_factory=lambda: [6.0, 3.0, 1.5])
    friction_scale_sweep: list[float] = field(default_factory=lambda: [0.5, 0.8, 1.25, 2.0])
    max_final_error_pct: float = 2.0
    limit_cycle_amplitude_rad: float = 1e-4
    simulation: Simulation = field(default_factory=_drivetrain_simulation)


#: The experiment's values that are drivetrain values, with the drivetrain's bounds (:data:`BOUNDS`).
_BOUNDED = {"viscous_friction_Nm_s_per_rad": "viscous_friction_Nm_s_per_rad",
            "coulomb_friction_Nm": "coulomb_friction_Nm", "stiction_velocity_rad_per_s": "stiction_velocity_rad_per_s",
            "mesh_stiffness_Nm_per_rad": "joint_stiffness_Nm_per_rad",
            "joint_stiffness_Nm_per_rad": "joint_stiffness_Nm_per_rad",
            "coulomb_sweep_Nm": "coulomb_friction_Nm", "stiffness_sweep_Nm_per_rad": "joint_stiffness_Nm_per_rad",
            "current_limit_sweep_A": "current_limit_A"}

#: The most values a drivetrain sweep may have (each one run per design and step).
MAX_SWEEP_VALUES = 16
#: The most remedy designs (each one runs every case).
MAX_REMEDIES = 32


def validate_drivetrain_experiment(e: DrivetrainExperiment, p: str = "drivetrain_experiment") -> None:
    """Check the ``drivetrain_experiment`` section; ConfigError naming the field."""
    for name, lo, strict, unit in (("viscous_friction_Nm_s_per_rad", 0.0, False, "N m s/rad"),
                                   ("coulomb_friction_Nm", 0.0, True, "N m"),
                                   ("stiction_velocity_rad_per_s", 0.0, True, "rad/s"),
                                   ("backlash_rad", 0.0, True, "rad"),
                                   ("mesh_stiffness_Nm_per_rad", 0.0, True, "N m/rad"),
                                   ("joint_stiffness_Nm_per_rad", 0.0, True, "N m/rad"),
                                   ("max_final_error_pct", 0.0, True, "%"),
                                   ("limit_cycle_amplitude_rad", 0.0, True, "rad")):
        v = check_finite(getattr(e, name), f"{p}.{name}")
        if v < lo or (strict and v == lo):
            raise ConfigError(f"{p}.{name}: expected a value {'>' if strict else '>='} {lo:g} {unit}, got {v}")
        if name in _BOUNDED:
            check_drivetrain_value(_BOUNDED[name], v, f"{p}.{name}")
    if e.backlash_rad >= math.pi:
        raise ConfigError(f"{p}.backlash_rad: expected a play < pi rad, got {e.backlash_rad}")
    validate_drivetrain(Drivetrain(motor=e.motor), [1.0] * NUM_JOINTS, p)
    if e.designs is not None:
        check_kind_list(e.designs, f"{p}.designs")
    check_kind_list(e.sweep_designs, f"{p}.sweep_designs")
    values = e.friction_scale_sweep
    if len(values) > MAX_SWEEP_VALUES:
        raise ConfigError(f"{p}.friction_scale_sweep: expected at most {MAX_SWEEP_VALUES} values, got {len(values)}")
    for i, v in enumerate(values):
        check_finite(v, f"{p}.friction_scale_sweep[{i}]")
        if not 0 < v <= MAX_FRICTION_SCALE:
            raise ConfigError(f"{p}.friction_scale_sweep[{i}]: expected a factor > 0 and <= {MAX_FRICTION_SCALE:g}, "
                              f"got {v}")
    if len(e.remedies) > MAX_REMEDIES:
        raise ConfigError(f"{p}.remedies: expected at most {MAX_REMEDIES} designs, got {len(e.remedies)}")
    names = set()
    for i, remedy in enumerate(e.remedies):
        if remedy.kind not in CONTROLLER_SCHEMAS:
            raise ConfigError(f"{p}.remedies[{i}].kind: expected one of {', '.join(CONTROLLER_SCHEMAS)}, got "
                              f"{remedy.kind!r}")
        remedy.validate(f"{p}.remedies[{i}]")
        if remedy.name in names:
            raise ConfigError(f"{p}.remedies[{i}]: expected each design once, got {remedy.name} again")
        names.add(remedy.name)
    for name in ("coulomb_sweep_Nm", "backlash_sweep_rad", "stiffness_sweep_Nm_per_rad", "current_limit_sweep_A"):
        values = getattr(e, name)
        if not 1 <= len(values) <= MAX_SWEEP_VALUES:
            raise ConfigError(f"{p}.{name}: expected 1 to {MAX_SWEEP_VALUES} values, got {len(values)}")
        for i, v in enumerate(values):
            check_finite(v, f"{p}.{name}[{i}]")
            if v <= 0 or (name == "backlash_sweep_rad" and v >= math.pi):
                raise ConfigError(f"{p}.{name}[{i}]: expected a value > 0{' and < pi' if 'backlash' in name else ''}, "
                                  f"got {v}")
            if name in _BOUNDED:
                check_drivetrain_value(_BOUNDED[name], v, f"{p}.{name}[{i}]")
    validate_simulation(e.simulation, f"{p}.simulation")


__all__ = ["DrivetrainExperiment", "MAX_REMEDIES", "MAX_SWEEP_VALUES", "validate_drivetrain_experiment"]
