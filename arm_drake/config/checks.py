"""The checks every section's validation uses: finite numbers, lists, ranges, weights and run sizes.

Each raises a :class:`~arm_drake.errors.ConfigError` whose message starts with the field's dotted path.
"""

import math

from ..errors import ConfigError
from .constants import NUM_JOINTS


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
