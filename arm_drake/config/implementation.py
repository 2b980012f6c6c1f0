"""The ``implementation`` and ``digital`` sections: the controller as it runs on a processor, and the
``digital`` experiment's sweep, with their validation.
"""

from dataclasses import dataclass, field

from ..errors import ConfigError
from .checks import check_positive, check_run_count
from .controllers import check_kind_list


#: Where a sampled state-feedback law gets its joint velocities (``implementation.velocity_source``).
VELOCITY_SOURCES = ("ideal", "difference", "observer")
#: How a sampled controller gets its gain (``implementation.gain``).
SAMPLED_GAINS = ("emulation", "discrete")
#: Where the encoders sit (``implementation.encoders``): the motor shafts (the report's arm), the links
#: (after the gear: the link angle and velocity), or both (the link's angle, the motor's velocity).
ENCODER_SIDES = ("motor", "link", "both")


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
    encoders : str
        Where the encoders sit, continuous or sampled: ``motor`` (on the motor shafts, the default),
        ``link`` (after the gear: the link's angle and velocity) or ``both`` (dual encoders: the link's
        angle, the motor's velocity). On rigid joints the three read the same; on elastic or backlashed
        joints the motor side does not see the deflection nor the play. A link encoder's counts are per
        link revolution (``encoder_counts_per_rev`` without the gear ratio).
    """

    sample_period_s: float | None = None
    delay_samples: int = 0
    encoder_counts_per_rev: int | None = None
    velocity_source: str = "ideal"
    velocity_filter_hz: float | None = None
    gain: str = "emulation"
    encoders: str = "motor"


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


def _check_sampling(period, delay, counts, t_final: float | None, *, period_name: str, delay_name: str,
                    counts_name: str) -> None:
    """A sample period [s] (or None), a delay of whole samples and encoder counts (or None), each ConfigError
    naming its own field (the implementation section's, or the digital experiment's coarse run's); against the
    horizon ``t_final`` too unless it is None (the digital section's, checked by its experiment)."""
    if period is not None:
        check_positive(period, period_name, "a sample period [s]")
        if t_final is not None and period >= t_final:
            raise ConfigError(f"{period_name}: expected a period below simulation.t_final = {t_final} s, got {period}")
        if t_final is not None:
            check_run_count(t_final / period, period_name, "controller samples")
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise ConfigError(f"{delay_name}: expected a whole number of samples >= 0, got {delay!r}")
    if delay and period is None:
        raise ConfigError(f"{delay_name}: a delay of whole samples needs {period_name}")
    if period is not None and t_final is not None and delay * period >= t_final:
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
    if im.encoders not in ENCODER_SIDES:
        raise ConfigError(f"{path}.encoders: expected one of {', '.join(ENCODER_SIDES)}, got {im.encoders!r}")


def check_digital_horizon(dg: Digital, t_final: float) -> None:
    """Every rate samples inside a run of ``t_final`` seconds: checked by the digital experiment before any
    work (not at load, so another command is not refused for the digital section's defaults)."""
    for i, r in enumerate(dg.sample_rates_hz):
        if 1.0 / r >= t_final:  # not one sample inside the run: refused here, not by a design after the sweep
            raise ConfigError(f"digital.sample_rates_hz[{i}]: a sample every {1.0 / r:g} s is not inside the run "
                              f"(simulation.t_final = {t_final:g} s); expected a rate above {1.0 / t_final:g} Hz")
        check_run_count(r * t_final, f"digital.sample_rates_hz[{i}]", "controller samples")
    _check_sampling(1.0 / dg.coarse_rate_hz, dg.coarse_delay_samples, dg.coarse_encoder_counts_per_rev, t_final,
                    period_name="digital.coarse_rate_hz", delay_name="digital.coarse_delay_samples",
                    counts_name="digital.coarse_encoder_counts_per_rev")


def validate_digital(dg: Digital, t_final: float) -> None:
    """Check the digital experiment's section; ConfigError naming ``digital.<field>``."""
    rates = list(dg.sample_rates_hz)
    if not rates:
        raise ConfigError("digital.sample_rates_hz: expected at least one rate")
    for i, r in enumerate(rates):
        check_positive(r, f"digital.sample_rates_hz[{i}]", "a rate [Hz]")
    if not dg.velocity_sources or any(v not in VELOCITY_SOURCES for v in dg.velocity_sources):
        raise ConfigError(f"digital.velocity_sources: expected some of {', '.join(VELOCITY_SOURCES)}, got "
                          f"{dg.velocity_sources!r}")
    check_kind_list(dg.designs, "digital.designs")
    if dg.gain not in SAMPLED_GAINS:
        raise ConfigError(f"digital.gain: expected one of {', '.join(SAMPLED_GAINS)}, got {dg.gain!r}")
    check_positive(dg.coarse_rate_hz, "digital.coarse_rate_hz", "a rate [Hz]")
    _check_sampling(1.0 / dg.coarse_rate_hz, dg.coarse_delay_samples, dg.coarse_encoder_counts_per_rev, None,
                    period_name="digital.coarse_rate_hz", delay_name="digital.coarse_delay_samples",
                    counts_name="digital.coarse_encoder_counts_per_rev")
