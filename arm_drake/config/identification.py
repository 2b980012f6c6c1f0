"""The ``identification`` section: ``arm-drake excite`` (the exciting run and its log) and ``arm-drake identify``
(the least-squares fit), with its validation.
"""

from dataclasses import dataclass, field

from ..errors import ConfigError
from .checks import check_finite, check_list, check_run_count
from .constants import NUM_JOINTS
from .controllers import CONTROLLER_SCHEMAS


@dataclass(kw_only=True)
class Identification:
    """How the arm is excited, logged and fitted.

    The exciting motion about ``operating_point.q`` is, per joint, a finite Fourier series
    ``q_j(t) = q0_j + sum_k c_jk (1 - cos(2 pi k f0 t))`` (at rest at t = 0, periodic in 1 / f0), scaled to
    ``amplitude_rad``.  Of ``candidates`` random coefficient sets (from ``seed``) the one whose regressor on the
    motion is best conditioned is run.

    Attributes
    ----------
    duration_s : float
        The log's length [s] (> 0, at most 600).
    sample_period_s : float
        The log's sample period [s] (> 0, at most duration / 100, at most a million samples).
    base_frequency_hz : float
        f0 [Hz] (> 0; the fastest harmonic, ``harmonics`` x f0, at most 10 Hz and 20 samples a period).
    harmonics : int
        Terms per joint (1 to 10).
    amplitude_rad : list of 3 float
        The largest excursion of each joint from the pose [rad] (> 0, at most pi).
    candidates : int
        Random coefficient sets compared (1 to 1000).
    design : str
        The registered controller kind that tracks the motion (computed torque by default: it follows it
        closely over the whole workspace it visits).
    measurement_noise_std_rad : float
        White noise on each logged angle [rad] (0 to 0.1; 0 turns it off); the logged velocities get the noise
        differencing the angles would add, this std / sample_period_s * sqrt(2) [rad/s].
    torque_noise_std_Nm : float
        White noise on each logged torque [N m] (0 to 100).
    seed : int
        The motion's and the noise's seed (0 <= seed < 2^32).
    filter_window_s : float
        The Savitzky-Golay filter's window [s] that ``identify`` smooths the velocities with and
        differentiates them by (a cubic over it, zero phase: no lag between the signals); > 2 samples.
    validation_fraction : float
        The last part of the log held out to check the fit [-] (> 0, < 0.5).
    """

    duration_s: float = 20.0
    sample_period_s: float = 0.002
    base_frequency_hz: float = 0.1
    harmonics: int = 5
    amplitude_rad: list[float] = field(default_factory=lambda: [0.8, 0.8, 0.8])
    candidates: int = 50
    design: str = "computed_torque"
    measurement_noise_std_rad: float = 1e-5
    torque_noise_std_Nm: float = 0.01
    seed: int = 0
    filter_window_s: float = 0.1
    validation_fraction: float = 0.25


#: The longest log a run writes [s].
MAX_DURATION_S = 600.0
#: The fastest harmonic an exciting motion may have [Hz]: the arm's loops are about 1 Hz, and a motion of
#: 10 Hz at the 0.05 rad it moves in a step already needs hundreds of rad/s^2.
MAX_EXCITATION_HZ = 10.0
#: The fewest samples per period of the fastest harmonic (the fit differentiates the log twice).
MIN_SAMPLES_PER_PERIOD = 20
#: The largest noise a log may be given: an angle's [rad] (coarser than any encoder on the arm) and a
#: torque's [N m] (ten times the torque that holds the arm).
MAX_ANGLE_NOISE_RAD, MAX_TORQUE_NOISE_NM = 0.1, 100.0


def validate_identification(ident: Identification, p: str = "identification") -> None:
    """Check the ``identification`` section; ConfigError naming the field."""
    for name in ("duration_s", "sample_period_s", "base_frequency_hz", "filter_window_s", "validation_fraction",
                 "measurement_noise_std_rad", "torque_noise_std_Nm"):
        check_finite(getattr(ident, name), f"{p}.{name}")
    if not 0 < ident.duration_s <= MAX_DURATION_S:
        raise ConfigError(f"{p}.duration_s: expected a log of > 0 and at most {MAX_DURATION_S:g} s, got "
                          f"{ident.duration_s}")
    if not 0 < ident.sample_period_s <= ident.duration_s / 100:
        raise ConfigError(f"{p}.sample_period_s: expected > 0 and at most duration_s / 100 = "
                          f"{ident.duration_s / 100:g} s (a log of 100 samples at least), got {ident.sample_period_s}")
    check_run_count(ident.duration_s / ident.sample_period_s, f"{p}.sample_period_s", "logged samples")
    if ident.base_frequency_hz <= 0:
        raise ConfigError(f"{p}.base_frequency_hz: expected a frequency > 0 Hz, got {ident.base_frequency_hz}")
    if not 1 <= ident.harmonics <= 10:
        raise ConfigError(f"{p}.harmonics: expected 1 to 10 terms, got {ident.harmonics}")
    fastest = ident.harmonics * ident.base_frequency_hz
    top = min(MAX_EXCITATION_HZ, 1.0 / (MIN_SAMPLES_PER_PERIOD * ident.sample_period_s))
    if fastest > top:
        raise ConfigError(f"{p}.base_frequency_hz: its {ident.harmonics} harmonics reach {fastest:g} Hz; expected "
                          f"the fastest at most {top:g} Hz ({MAX_EXCITATION_HZ:g} Hz, and "
                          f"{MIN_SAMPLES_PER_PERIOD} samples a period), got {ident.base_frequency_hz}")
    for i, a in enumerate(check_list(ident.amplitude_rad, NUM_JOINTS, f"{p}.amplitude_rad")):
        if not 0 < a <= 3.141592653589793:
            raise ConfigError(f"{p}.amplitude_rad[{i}]: expected an excursion > 0 and at most pi rad, got {a}")
    if not 1 <= ident.candidates <= 1000:
        raise ConfigError(f"{p}.candidates: expected 1 to 1000 coefficient sets, got {ident.candidates}")
    if ident.design not in CONTROLLER_SCHEMAS:
        raise ConfigError(f"{p}.design: expected one of {', '.join(CONTROLLER_SCHEMAS)}, got {ident.design!r}")
    for name, top, unit in (("measurement_noise_std_rad", MAX_ANGLE_NOISE_RAD, "rad"),
                            ("torque_noise_std_Nm", MAX_TORQUE_NOISE_NM, "N m")):
        if not 0 <= getattr(ident, name) <= top:
            raise ConfigError(f"{p}.{name}: expected a standard deviation >= 0 (0: no noise) and at most "
                              f"{top:g} {unit}, got {getattr(ident, name)}")
    if not 0 <= ident.seed < 2**32:
        raise ConfigError(f"{p}.seed: expected an integer 0 <= seed < 2^32, got {ident.seed}")
    if ident.filter_window_s < 3 * ident.sample_period_s:
        raise ConfigError(f"{p}.filter_window_s: expected a window of at least 3 samples "
                          f"({3 * ident.sample_period_s:g} s), got {ident.filter_window_s}")
    if not 0 < ident.validation_fraction < 0.5:
        raise ConfigError(f"{p}.validation_fraction: expected a fraction > 0 and < 0.5, got "
                          f"{ident.validation_fraction}")


__all__ = ["Identification", "MAX_DURATION_S", "validate_identification"]
