"""The ``robustness`` section: the Monte Carlo sweep over parameter errors, with its validation.
"""

from dataclasses import dataclass, field

from ..errors import ConfigError
from .checks import check_finite, check_sweep_samples
from .controllers import check_kind_list
from .simulation import Simulation, sweep_simulation, validate_simulation


#: Distributions of the robustness sweep's relative parameter errors.
UNCERTAINTY_DISTRIBUTIONS = ("uniform", "normal")
#: Arm parameter families the robustness sweep perturbs (per joint, independently).
#: The drivetrain's values a sweep perturbs (of ``arm.drivetrain``): last, so a sweep without them draws
#: the same arms as before they were added.
DRIVETRAIN_PARAMETERS = ("viscous_friction_Nm_s_per_rad", "coulomb_friction_Nm", "backlash_rad")
UNCERTAIN_PARAMETERS = ("link_masses", "motor_masses", "link_lengths", "com_distances", "link_inertias",
                        "rotor_inertias", "gear_ratios", *DRIVETRAIN_PARAMETERS)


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
    viscous_friction_Nm_s_per_rad, coulomb_friction_Nm, backlash_rad : float
        >= 0: of ``arm.drivetrain`` (a value the arm does not have, 0, stays 0).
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
    viscous_friction_Nm_s_per_rad: float = 0.0
    coulomb_friction_Nm: float = 0.0
    backlash_rad: float = 0.0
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
    simulation: Simulation = field(default_factory=lambda: sweep_simulation())


#: The largest relative spread: beyond it a sample is not a perturbation of this arm (a spread of 1e300 made
#: infinite parameters, whose runs' NaN were counted as diverged arms).
MAX_SPREAD = 10.0


def validate_robustness(rb: Robustness) -> None:
    """Check the ``robustness`` section."""
    check_sweep_samples(rb.samples, "robustness.samples")
    if rb.block <= 0:
        raise ConfigError(f"robustness.block: expected samples per block > 0, got {rb.block}")
    if not 0 <= rb.seed < 2**32:
        raise ConfigError(f"robustness.seed: expected an integer 0 <= seed < 2^32, got {rb.seed}")
    for name in UNCERTAIN_PARAMETERS:
        v = getattr(rb.uncertainty, name)
        check_finite(v, f"robustness.uncertainty.{name}")
        if not 0 <= v <= MAX_SPREAD:
            raise ConfigError(f"robustness.uncertainty.{name}: expected a relative spread >= 0 and at most "
                              f"{MAX_SPREAD:g} (a sample up to {MAX_SPREAD + 1:g} times the nominal value), got {v}")
    if rb.uncertainty.distribution not in UNCERTAINTY_DISTRIBUTIONS:
        raise ConfigError(f"robustness.uncertainty.distribution: expected one of "
                          f"{', '.join(UNCERTAINTY_DISTRIBUTIONS)}, got {rb.uncertainty.distribution!r}")
    check_kind_list(rb.designs, "robustness.designs")
    validate_simulation(rb.simulation, "robustness.simulation")
