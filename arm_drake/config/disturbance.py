"""The ``disturbance`` and ``noise`` sections: what acts on the loop from outside, with their validation.
"""

from dataclasses import dataclass, field

from ..errors import ConfigError
from .arm import three
from .checks import check_finite, check_list, check_positive, check_run_count
from .constants import NUM_JOINTS
from .simulation import SimulatorConfig, validate_simulator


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

    measurement_intensity: list[float] = three(1e-9, 1e-9, 1e-9)
    process_intensity: list[float] = three(1e-4, 1e-4, 1e-4)
    sample_period_s: float = 1e-3
    seed: int = 1
    simulator: SimulatorConfig = field(default_factory=lambda: SimulatorConfig(
        integration_scheme="runge_kutta3", accuracy=1e-6, max_step_size=0.1))


def validate_disturbance(d: Disturbance, t_final: float) -> None:
    """Check the ``disturbance`` section for runs of ``t_final`` seconds."""
    if d.shape not in DISTURBANCE_SHAPES:
        raise ConfigError(f"disturbance.shape: expected one of {', '.join(DISTURBANCE_SHAPES)}, got {d.shape!r}")
    if d.joint not in (1, 2, 3):
        raise ConfigError(f"disturbance.joint: expected 1, 2 or 3 (a joint of the arm), got {d.joint}")
    check_finite(d.torque_Nm, "disturbance.torque_Nm")
    check_finite(d.start_s, "disturbance.start_s")
    if d.start_s < 0:
        raise ConfigError(f"disturbance.start_s: expected a start >= 0 s, got {d.start_s}")
    check_positive(d.duration_s, "disturbance.duration_s")
    check_positive(d.frequency_hz, "disturbance.frequency_hz")
    if d.shape == "sine":  # its source is piecewise linear through 256 samples a period
        check_run_count(256 * d.frequency_hz * (d.start_s + 1.0), "disturbance.frequency_hz", "source samples")


def check_noise_horizon(nz: Noise, t_final: float) -> None:
    """The noise's held samples fit a run of ``t_final`` seconds: checked where noise is used (its runs), not
    at load, so a command without noise is not refused for it."""
    if nz.sample_period_s > t_final:
        raise ConfigError(f"noise.sample_period_s: expected a period <= simulation.t_final = {t_final:g} s, "
                          f"got {nz.sample_period_s:g}")
    check_run_count(t_final / nz.sample_period_s, "noise.sample_period_s", "held noise samples")


def check_disturbance_horizon(d: Disturbance, t_final: float, horizon: str = "simulation.t_final") -> None:
    """The disturbance fits in a run of ``t_final`` seconds (``horizon`` names it): checked where a disturbance
    is used (its source), not at load, so a command without one is not refused for it."""
    if not d.start_s < t_final:
        raise ConfigError(f"disturbance.start_s: expected a start before {horizon} = {t_final:g} s, got "
                          f"{d.start_s:g}")
    if d.shape == "sine":
        check_run_count(256 * d.frequency_hz * (t_final + 1.0), "disturbance.frequency_hz", "source samples")


def validate_noise(nz: Noise, t_final: float, *, kalman: bool) -> None:
    """Check the ``noise`` section for runs of ``t_final`` seconds (``kalman``: a Kalman filter needs definite
    intensities)."""
    for name in ("measurement_intensity", "process_intensity"):
        values = check_list(getattr(nz, name), NUM_JOINTS, f"noise.{name}")
        for i, v in enumerate(values):
            if v < 0 or (kalman and v == 0):
                need = "> 0 (the Kalman filter's W, V must be definite)" if kalman else ">= 0"
                raise ConfigError(f"noise.{name}[{i}]: expected an intensity {need}, got {v}")
    check_positive(nz.sample_period_s, "noise.sample_period_s")
    if not 0 <= nz.seed < 2**32:
        raise ConfigError(f"noise.seed: expected an integer 0 <= seed < 2^32, got {nz.seed}")
    validate_simulator(nz.simulator, "noise.simulator", t_final)
