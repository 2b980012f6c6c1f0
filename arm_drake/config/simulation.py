"""The ``simulation`` section (and the sweeps' own): horizon, sampling and Drake's ``SimulatorConfig``, with
their validation.
"""

from dataclasses import dataclass, field
from typing import Optional

from ..errors import ConfigError
from .checks import MIN_REALTIME_RATE, check_finite, check_positive, check_run_count


#: Integration schemes accepted by Drake's ``ApplySimulatorConfig`` (1.51; tested: ``convex`` is named by
#: Drake's documentation but refused by it for a plain diagram).
INTEGRATION_SCHEMES = (
    "bogacki_shampine3", "explicit_euler", "implicit_euler", "radau1", "radau3",
    "runge_kutta2", "runge_kutta3", "runge_kutta5", "semi_explicit_euler", "velocity_implicit_euler",
)


@dataclass(kw_only=True)
class SimulatorConfig:
    """Drake's ``pydrake.systems.analysis.SimulatorConfig``, field for field, as a plain dataclass.

    The configuration is the package's leaf: a scenario loads (and a bad one is refused) without importing
    Drake, whose import costs more than the rest of the loading together. The fields, their types and
    their defaults are Drake's (a test compares them with Drake's struct); the runs convert it to Drake's
    struct where they apply it (``ApplySimulatorConfig``).

    Attributes
    ----------
    integration_scheme : str
    max_step_size : float
    accuracy : float
    use_error_control : bool
    start_time : float
    target_realtime_rate : float
    publish_every_time_step : bool
    """

    integration_scheme: str = "runge_kutta3"
    max_step_size: float = 0.1
    accuracy: float = 1e-4
    use_error_control: bool = True
    start_time: float = 0.0
    target_realtime_rate: float = 0.0
    publish_every_time_step: bool = False


def _default_simulator() -> SimulatorConfig:
    # RK5 with error control at a tight accuracy: ~130 steps for a 6 s step
    # response (RK3 needs ~1800); max_step_size only caps a step.
    return SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-9, max_step_size=0.1)


@dataclass(kw_only=True)
class Simulation:
    """Simulator runs.

    Attributes
    ----------
    t_final : float
        Simulated time per step response [s]; > 0.
    log_period : float
        Sample period of the recorded trajectories [s]; > 0, <= t_final.
    nonlinear_step : float
        Reference step on the nonlinear arm [rad]; > 0.
    divergence_bound : float
        A run stops, reported as diverged, once any state leaves its operating
        value by more than this [rad, rad/s]; > 0.
    simulator : SimulatorConfig
        Drake's integrator settings, applied with ``ApplySimulatorConfig``.
    accuracy : float, optional
        Earlier files' flat key; folded into ``simulator.accuracy``.
    """

    t_final: float = 6.0
    log_period: float = 1e-3
    nonlinear_step: float = 0.05
    divergence_bound: float = 1e3
    simulator: SimulatorConfig = field(default_factory=_default_simulator)
    accuracy: Optional[float] = None


def sweep_simulation() -> Simulation:
    """The sweeps' default runs (``robustness.simulation``, ``workspace.simulation``): 4 s, RK5 at 1e-7."""
    return Simulation(t_final=4.0, log_period=0.002,
                      simulator=SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-7, max_step_size=0.1))


#: The smallest reference step [rad]: a smaller one sits at the integrator's error level (accuracy 1e-9 of
#: states of order 1), and its normalized metrics would be rounding noise divided by the step.
MIN_STEP_RAD = 1e-6


def validate_simulation(sim: Simulation, p: str) -> None:
    """Check a simulation section at dotted path ``p``."""
    for name in ("t_final", "log_period", "nonlinear_step", "divergence_bound"):
        check_positive(getattr(sim, name), f"{p}.{name}")
    if sim.nonlinear_step < MIN_STEP_RAD:
        raise ConfigError(f"{p}.nonlinear_step: expected a step >= {MIN_STEP_RAD:g} rad (smaller ones are at the "
                          f"integrator's error level), got {sim.nonlinear_step:g}")
    if sim.log_period > sim.t_final:
        raise ConfigError(f"{p}.log_period: expected a period <= {p}.t_final = {sim.t_final} s, got {sim.log_period}")
    check_run_count(sim.t_final / sim.log_period, f"{p}.log_period", "recorded samples")
    validate_simulator(sim.simulator, f"{p}.simulator", sim.t_final)


def validate_simulator(sc: SimulatorConfig, p: str, t_final: float) -> None:
    """Check Drake's ``SimulatorConfig`` at dotted path ``p`` for runs of ``t_final`` seconds."""
    if sc.start_time != 0:
        # a run's reference step and its disturbance are timed from t = 0, and its metrics read t from 0
        raise ConfigError(f"{p}.start_time: every run starts at t = 0 (its step and disturbance are timed from "
                          f"it); expected 0, got {sc.start_time:g}")
    if sc.publish_every_time_step:
        # the runs record the integrator's dense output or sample their loggers periodically
        raise ConfigError(f"{p}.publish_every_time_step: the runs record the integrator's dense output and "
                          "periodic loggers, which a publish per step would make irregular; expected false")
    if sc.integration_scheme not in INTEGRATION_SCHEMES:
        raise ConfigError(
            f"{p}.integration_scheme: expected one of {', '.join(INTEGRATION_SCHEMES)}, "
            f"got {sc.integration_scheme!r}"
        )
    check_positive(sc.accuracy, f"{p}.accuracy")
    check_positive(sc.max_step_size, f"{p}.max_step_size")
    check_run_count(t_final / sc.max_step_size, f"{p}.max_step_size", "integrator steps at least")
    check_finite(sc.target_realtime_rate, f"{p}.target_realtime_rate")
    if sc.target_realtime_rate != 0 and not sc.target_realtime_rate >= MIN_REALTIME_RATE:
        raise ConfigError(f"{p}.target_realtime_rate: expected 0 (as fast as it can) or a rate >= "
                          f"{MIN_REALTIME_RATE:g} (a run would take over {t_final / MIN_REALTIME_RATE:g} s), "
                          f"got {sc.target_realtime_rate:g}")
