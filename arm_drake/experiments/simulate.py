"""Step responses of closed-loop diagrams with Drake's ``Simulator``, and their metrics.

Fast and exact: no logger forces the integrator to stop every millisecond.
The run records the integrator's dense output (``StartDenseIntegration``), a
continuous-time interpolant of the whole diagram's state with the integrator's
own error control; the responses are evaluated from it at the sample times
the metrics and plots need (``simulation.log_period``).  Integrator settings
come from the scenario's ``SimulatorConfig`` (``ApplySimulatorConfig``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..boundary import array, positive
from ..config.checks import check_run_count
from ..config.schema import Scenario, Simulation
from ..config.simulation import SimulatorConfig
from ..errors import ArgumentError, SimulationError, one_line, raise_if_stopped
from ..systems.diagrams import ControlDiagram
from .integrator import apply_simulator_config
from .metrics import DEFAULT_MAX_FINAL_ERROR_PCT, PAIRS, settling_verdict, step_metrics


@dataclass(kw_only=True)
class StepRun:
    """One step on reference channel ``input`` (1-based), sampled every log period.

    Attributes
    ----------
    t : ndarray (T,)
    r : ndarray (3, T)
        Reference [rad].
    y : ndarray (3, T)
        Output deviation from y0 [rad].
    u : ndarray (3, T)
        Commanded torque [N m] (absolute).
    x : ndarray (6, T)
        State (absolute on the nonlinear arm).
    x_hat : ndarray (6, T) or None
    steps : int
        Integrator steps taken.
    u_applied : ndarray (3, T)
        The torque the plant received (after the torque limits and the motors' limits) [N m]; ``u``
        itself when the loop has no limits.
    motor_current, motor_voltage : ndarray (3, T) or None
        With motors modelled (``arm.drivetrain.motor``): their currents [A] and voltages [V].
    x_sensed : ndarray (6, T) or None
        On elastic joints, what the encoders read (the motors' side, absolute) [rad, rad/s].
    """

    input: int
    amplitude: float
    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    x: np.ndarray
    x_hat: np.ndarray | None
    steps: int = 0
    u_applied: np.ndarray
    motor_current: np.ndarray | None = None
    motor_voltage: np.ndarray | None = None
    x_sensed: np.ndarray | None = None


def _state_maps(cd, context):
    """Matrices taking the diagram's continuous state to the report-order x and to x_hat.

    Found by probing (unit vectors in the root context), so nothing here
    assumes how Drake orders the subsystems' states.
    """
    loop = cd.loop
    xc = context.get_mutable_continuous_state_vector()
    n = xc.size()
    saved = xc.CopyToVector()
    plant_ctx = loop.plant.GetMyContextFromRoot(context)
    obs = loop.observer()
    obs_ctx = obs.GetMyContextFromRoot(context) if obs is not None else None
    Px = np.zeros((6, n))
    Ph = np.zeros((6, n)) if obs is not None else None
    for k in range(n):
        e = np.zeros(n)
        e[k] = 1.0
        xc.SetFromVector(e)
        xs = plant_ctx.get_continuous_state_vector().CopyToVector()
        Px[:, k] = xs if loop.state_selector is None else loop.state_selector @ xs
        if obs_ctx is not None:  # x_hat, within a larger estimate ([x_hat; d_hat], the drivetrain model's)
            Ph[:, k] = obs_ctx.get_continuous_state_vector().CopyToVector()[list(loop.estimate_rows or range(6))]
    xc.SetFromVector(saved)
    return Px, Ph


def sample_output(port, root_context, Z, t) -> np.ndarray:
    """An output port of the diagram at the dense output's states ``Z`` (n, T) and times ``t``.

    For any controller (with state of its own, or a torque limit inserted):
    the port is evaluated in a copy of the root context at each sample.
    """
    ctx = root_context.Clone()
    out = np.empty((port.size(), t.size))
    for k, (tk, zk) in enumerate(zip(t.tolist(), Z.T)):
        # through the context, so cached outputs are invalidated (one call for the time and the state)
        ctx.SetTimeAndContinuousState(tk, zk)
        out[:, k] = port.Eval(ctx)
    return out


def held_torque(log, t) -> np.ndarray:
    """A sampled controller's torque at the times ``t`` from the log of its hold's output.

    The log publishes at every sample t_k, before that sample's update: its entry at t_k is the torque
    held over [t_(k-1), t_k). The torque at t is then the entry of the first sample after t (the value of
    the last entry at the end of the run): piecewise constant, right-continuous, as the plant received it.
    """
    times, data = np.asarray(log.sample_times()), np.asarray(log.data())
    # a sample instant k T and the same instant on the output grid may differ in the last bits: 1 ns apart
    # is the same instant (a run has at most 1e6 samples, so a period is far longer than 1 ns)
    index = np.minimum(np.searchsorted(times, np.asarray(t) + 1e-9, side="right"), times.size - 1)
    return data[:, index]


def check_stable_loop(poles, name: str, consequence: str) -> None:
    """A SimulationError, before any run, when a loop's poles on its design model include one with Re >= 0.

    Its results would be numbers that only look like results (a step's metrics, a tracking error, a map's
    cells, a margin); ``consequence`` says which.
    """
    poles = np.asarray(poles)
    if np.any(poles.real >= 0):
        bad = poles[np.argmax(poles.real)]
        raise SimulationError(f"{name}: the closed loop is unstable on its design model (pole {bad:.6g}, Re >= 0): "
                              f"{consequence}")


def check_control_diagram(cd) -> None:
    """A SimulationError unless ``cd`` is a :class:`~arm_drake.systems.diagrams.ControlDiagram`.

    A plain Drake ``Diagram`` has no handles to the plant, the operating point
    or the design that a step response and its metrics need.
    """
    if not isinstance(cd, ControlDiagram):
        raise SimulationError(f"diagram: expected a ControlDiagram (from arm_drake.MakeClosedLoopDiagram), got "
                              f"{type(cd).__name__}; a plain Diagram has no handles to its plant and design")


#: At most how long [s] (and how many samples) a sampled loop runs between two checks of its divergence bound
#: and of a stop asked for: a diverging loop is caught within 10 ms of simulated time, before its state
#: overflows.
CHECK_INTERVAL_S, CHECK_SAMPLES = 0.01, 20


def _advance_in_chunks(simulator, t_final: float, period: float, diverged):
    """``simulator.AdvanceTo(t_final)`` in chunks of whole samples of ``period`` [s] (:data:`CHECK_INTERVAL_S`,
    :data:`CHECK_SAMPLES`); None as soon as ``diverged(context)`` (the run stops there, as the monitor's
    termination would), else the last status.

    Each chunk ends at ``m * period`` for an integer m, the very double Drake computes for a periodic event's
    time (``offset + k * period``, offset 0): the integrator lands there anyway, so the run takes the same
    steps as one call of AdvanceTo (a boundary an ulp off would add a step of 1e-16 s).
    """
    m = max(1, min(CHECK_SAMPLES, int(CHECK_INTERVAL_S / period)))
    k, status = 1, None
    while True:
        t_next = min(float(k * m) * period, t_final)
        status = simulator.AdvanceTo(t_next)
        if diverged(simulator.get_context()):
            return None
        raise_if_stopped()
        if t_next >= t_final:
            return status
        k += 1


def check_run_arguments(cd, t_final, log_period, divergence_bound=1.0, *, where: str) -> None:
    """An ArgumentError naming ``where`` for a horizon, logging period or bound that is not > 0, a log period
    longer than the run, or a sampled controller's delay as long as the run (its response would be the
    operating point held still, which reads as settled)."""
    t_final = positive(t_final, f"{where}(t_final)", "a horizon [s]")
    log_period = positive(log_period, f"{where}(log_period)", "a logging period [s]")
    positive(divergence_bound, f"{where}(divergence_bound)", "a bound [rad, rad/s]")
    if log_period > t_final:
        raise ArgumentError(f"{where}(log_period): expected a period of at most t_final = {t_final:g} s, got "
                            f"{log_period:g}")
    check_run_count(t_final / log_period, f"{where}(log_period)", "logged samples")
    if cd.delay_s >= t_final:
        raise ArgumentError(f"{where}(t_final): the controller's delay of {cd.delay_s:g} s is as long as the run "
                            f"({t_final:g} s); expected a longer run")


def _fast_loop_note(cd) -> str:
    """Evidence for a failed run: the designed loop's fastest pole, when it is far beyond the arm's own."""
    try:
        model = cd.designed_on
        poles = np.asarray(cd.design.loop_poles(model.A, model.B))
        arm = np.abs(np.linalg.eigvals(model.A)).max()
    except Exception:  # noqa: BLE001 - a note only; the failure itself is the message
        return ""
    fastest = float(np.abs(poles).max()) if poles.size else 0.0
    if not np.isfinite(fastest) or fastest > 1e3 * max(arm, 1.0):
        return (f"; the loop's fastest pole is {fastest:.3g} rad/s against the arm's {arm:.3g}: expected a design "
                "with slower poles (smaller gains, larger R) or a smaller simulation.simulator.max_step_size")
    return ""


def run_step(cd, input_index: int, amplitude: float = 1.0, t_final: float = 6.0, *, estimation_error=None,
             x_initial_offset=None, disturbance=None, simulator_config=None, log_period: float = 1e-3,
             divergence_bound: float = 1e3, setup=None) -> StepRun:
    """Simulate a step of ``amplitude`` on reference channel ``input_index`` (1-based).

    Parameters
    ----------
    cd : ControlDiagram
        From :func:`arm_drake.systems.closed_loop.MakeClosedLoopDiagram`.
    input_index : {1, 2, 3}
    amplitude : float
        Step size [rad].
    t_final : float
        [s]
    estimation_error : array_like (6,), optional
        x_hat(0) - (x(0) - x0), for a loop with an observer.
    x_initial_offset : array_like (6,), optional
        x(0) - x0 (default 0).
    disturbance : array_like (3,), optional
        Constant joint-torque disturbance [N m] (default 0).
    simulator_config : SimulatorConfig, optional
        Drake's integrator settings (default: the scenario schema's).
    log_period : float
        Sample period of the returned trajectories [s].
    divergence_bound : float
        The run stops as soon as any continuous state of the diagram is more
        than this away from its initial value [rad, rad/s].
    setup : callable, optional
        ``setup(root_context)`` before the initial state is set: parameters
        of a subsystem's context (a perturbed arm, say).

    Raises
    ------
    SimulationError
        When the loop diverges (a state leaves the bound, or the response is not finite).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> run = ad.run_step(ad.build_for(s, "sf", "linear", source="eq15"), 2, 1.0, 3.0, log_period=0.01)
    >>> float(run.t[-1]), round(float(run.y[1, -1]), 3)
    (3.0, 1.0)
    """
    if input_index not in (1, 2, 3):
        raise SimulationError(f"input_index: expected 1, 2 or 3, got {input_index}")
    r = np.zeros(3)
    r[input_index - 1] = amplitude
    run = run_reference(cd, r, t_final, estimation_error=estimation_error, x_initial_offset=x_initial_offset,
                        disturbance=disturbance, simulator_config=simulator_config, log_period=log_period,
                        divergence_bound=divergence_bound, setup=setup,
                        what=f"step {amplitude:g} rad on input {input_index}")
    run.input = input_index
    run.amplitude = amplitude
    return run


def run_reference(cd, r, t_final: float = 6.0, *, estimation_error=None, x_initial_offset=None, disturbance=None,
                  simulator_config=None, log_period: float = 1e-3, divergence_bound: float = 1e3, setup=None,
                  what: str = "") -> StepRun:
    """Simulate the constant reference ``r`` [rad] (3, q_ref - q0) on all channels at once from t = 0.

    :func:`run_step` is the case of one channel; a point-to-point move sets all three. Parameters as
    there; ``what`` says in an error message what was run. The returned run's ``input`` is 0 and its
    ``amplitude`` the largest |r|.

    Raises
    ------
    SimulationError
        When the loop diverges (a state leaves the bound, or the response is not finite).
    """
    from pydrake.systems.analysis import Simulator, SimulatorStatus
    from pydrake.systems.framework import EventStatus

    check_control_diagram(cd)
    check_run_arguments(cd, t_final, log_period, divergence_bound, where="run_reference")
    r = array(r, (3,), "run_reference(r)", "3 finite reference angles [rad]")
    for value, n, argument in ((estimation_error, 6, "estimation_error"), (x_initial_offset, 6, "x_initial_offset"),
                               (disturbance, 3, "disturbance")):
        if value is not None:
            array(value, (n,), f"run_reference({argument})", f"{n} finite numbers")
    diagram, loop = cd.diagram, cd.loop
    simulator = Simulator(diagram)
    apply_simulator_config(simulator_config or Simulation().simulator, simulator)
    root = simulator.get_mutable_context()
    if setup is not None:
        setup(root)
    diagram.GetInputPort("reference").FixValue(root, r)
    if diagram.HasInputPort("torque_disturbance"):  # else a source inside the diagram drives it
        diagram.GetInputPort("torque_disturbance").FixValue(
            root, np.zeros(3) if disturbance is None else np.asarray(disturbance, float))
    loop.set_initial_state(root, x_initial_offset, estimation_error)
    z0 = root.get_continuous_state_vector().CopyToVector()
    if not np.all(np.abs(z0) <= divergence_bound):  # an absurd start is no run, whatever it does next
        raise SimulationError(f"{cd.name}: the run starts at a state beyond simulation.divergence_bound = "
                              f"{divergence_bound:g} (largest |state| {np.max(np.abs(z0)):.3g}); expected an arm "
                              "that holds its start")

    def diverged(context) -> bool:
        # stop at once when the response runs away: an unstable loop would otherwise take minutes and end
        # in numbers that look like a result; relative to the start and absolute, so no start hides it
        z = context.get_continuous_state_vector().CopyToVector()
        return not (np.all(np.abs(z - z0) <= divergence_bound) and np.all(np.abs(z) <= 2.0 * divergence_bound))

    def monitor(context):
        raise_if_stopped()  # Ctrl-C or SIGTERM within a step, even if a library swallowed its exception
        return EventStatus.ReachedTermination(diagram, "diverged") if diverged(context) else EventStatus.Succeeded()

    integrator = simulator.get_mutable_integrator()
    # A sampled loop on a fixed-step integrator stops at every sample anyway: there the bound is checked
    # every CHECK_SAMPLES samples, at sample times, between calls of AdvanceTo. A Python monitor per step
    # (one call from C++ into Python per sample) cost two thirds of such a run.
    chunked = cd.sample_period_s is not None and integrator.get_fixed_step_mode()
    if not chunked:
        simulator.set_monitor(monitor)
    simulator.Initialize()
    integrator.StartDenseIntegration()
    try:
        if chunked:
            status = _advance_in_chunks(simulator, t_final, cd.sample_period_s, diverged)
        else:
            status = simulator.AdvanceTo(t_final)
    except RuntimeError as exc:
        if chunked and "NaN" in str(exc):  # it ran away between two checks of the bound
            status = None
        else:
            raise SimulationError(f"{cd.name}: the simulation failed ({one_line(exc)}){_fast_loop_note(cd)}"
                                  ) from None
    if status is None or status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
        raise SimulationError(
            f"{cd.name}: diverged: a state left its initial value by more than simulation.divergence_bound = "
            f"{divergence_bound:g} at t = {root.get_time():.3g} s ({what or f'reference {r.tolist()} rad'}); "
            "the closed loop has a pole with Re >= 0 or left its region of attraction"
        )
    dense = integrator.StopDenseIntegration()
    t = np.arange(0.0, t_final + 0.5 * log_period, log_period)
    t = t[t <= t_final]
    Z = dense.vector_values(t.tolist())  # (n_state, T)
    if not np.all(np.isfinite(Z)):
        raise SimulationError(f"{cd.name}: simulation diverged (non-finite state)")
    Px, Ph = _state_maps(cd, root)
    x = Px @ Z
    x_hat = Ph @ Z if Ph is not None else None
    if cd.held_torque_logs:
        # a sampled controller: the torque is the hold's discrete state, recorded at every sample
        u, u_applied = (held_torque(cd.held_torque_logs[k].FindLog(root), t) for k in ("actuation", "applied_actuation"))
    else:
        if cd.affine_u:
            # the report's controllers: u = u0 + G r - K (x - x0 or x_hat), on all samples at once
            dev = x_hat if x_hat is not None else x - loop.x0[:, None]
            u = loop.u0[:, None] + (cd.law.G @ r)[:, None] - cd.law.K @ dev
        elif cd.state_torque is not None and loop.sensed_state is None:
            # a kind that gives its torque at many states at once, its controller on the plant's state (an
            # elastic arm's encoders read the motors instead: evaluated below) and the fixed reference
            u = cd.state_torque(x, r)
        else:
            u = sample_output(diagram.GetOutputPort("actuation"), root, Z, t)
        u_applied = u
        if loop.applied_is_limited_actuation:
            # Drake's Saturation is min(max(u, -limit), limit): its port's value at every sample, taken on the
            # logged command instead of one more evaluation of the diagram per sample
            limits = loop.torque_limits[:, None]
            u_applied = np.minimum(np.maximum(u, -limits), limits)
        elif loop.torque_limits is not None or loop.motor_current is not None:
            u_applied = sample_output(diagram.GetOutputPort("applied_actuation"), root, Z, t)
    current = voltage = sensed = None
    if loop.sensed_state is not None:
        sensed = sample_output(diagram.GetOutputPort("sensed_state"), root, Z, t)
    if loop.motor_current is not None:
        current, voltage = (sample_output(diagram.GetOutputPort(name), root, Z, t)
                            for name in ("motor_current", "motor_voltage"))
    y = cd.model.C @ x - loop.y0[:, None]
    return StepRun(input=0, amplitude=float(np.max(np.abs(r))), t=t, r=np.repeat(r[:, None], t.size, axis=1), y=y, u=u,
                   x=x, x_hat=x_hat, steps=int(integrator.get_num_steps_taken()), u_applied=u_applied,
                   motor_current=current, motor_voltage=voltage, x_sensed=sensed)


@dataclass(kw_only=True)
class DiagramMetrics:
    """Per-pair step metrics (normalized by the step amplitude) and the peak torque changes per input.

    Attributes
    ----------
    metrics : dict
        (input, output) -> StepMetrics.
    peak_u : dict
        input -> max over joints and time of |u - u0| per unit of step [N m/rad]: the command.
    peak_u_applied : dict
        The same for the torque the plant received (after any limit).
    runs : list of StepRun
    limits : dict or None
        With torque limits: effort, peak applied and time saturated per input.
    """

    metrics: dict
    peak_u: dict
    runs: list
    limits: dict | None = None
    peak_u_applied: dict | None = None
    max_final_error_pct: float = DEFAULT_MAX_FINAL_ERROR_PCT

    def verdict(self, pair) -> str:
        """The pair's ``settled``, ``settled off target`` or ``not settled``
        (:func:`~arm_drake.experiments.metrics.settling_verdict`)."""
        m = self.metrics[pair]
        return settling_verdict(m.settled, 100.0 * m.steady_state_error, self.max_final_error_pct)

    def payload(self) -> dict:
        """``pairs`` (each with ``final_error_pct``, |final - target| in % of the step, ``settling``: its
        verdict, ``peak_command_Nm_per_rad`` and ``peak_applied_Nm_per_rad``) and ``limits``."""
        applied = self.peak_u_applied or self.peak_u
        out = {
            "pairs": [
                {"input": i, "output": j, **self.metrics[(i, j)].as_dict(),
                 "final_error_pct": 100.0 * self.metrics[(i, j)].steady_state_error,
                 "settling": self.verdict((i, j)), "peak_command_Nm_per_rad": self.peak_u[i],
                 "peak_applied_Nm_per_rad": applied[i]}
                for (i, j) in PAIRS
            ]
        }
        if self.limits is not None:
            out["limits"] = self.limits
        return out


def limits_summary(runs, limits) -> dict:
    """Per input run: the largest applied |torque| per joint [N m] and the time any joint sat at its limit [s]."""
    limits = np.asarray(limits, dtype=float)
    peak, saturated = [], []
    for run in runs:
        ua = np.abs(run.u_applied)
        peak.append(ua.max(axis=1).tolist())
        at_limit = np.any(ua >= limits[:, None] * (1.0 - 1e-9), axis=0)
        dt = np.diff(run.t, append=run.t[-1])
        saturated.append(float(np.sum(dt[at_limit])))
    return {"effort_Nm": limits.tolist(), "peak_applied_Nm": peak, "time_saturated_s": saturated,
            "saturated": any(s > 0 for s in saturated)}


def simulate_all(cd, amplitude: float = 1.0, t_final: float = 6.0, *, estimation_error=None,
                 simulator_config=None, log_period: float = 1e-3, divergence_bound: float = 1e3,
                 setup=None) -> DiagramMetrics:
    """Three runs (a step on each reference channel) and the metrics of all 9 pairs.

    Raises
    ------
    SimulationError
        Before any run, when the loop is unstable on its design model (its step
        response has no settling time or overshoot), or when a run diverges.
    """
    check_control_diagram(cd)
    check_stable_loop(cd.linear_closed_loop_poles(), cd.name, "its step response diverges and has no settling "
                      "time or overshoot")
    metrics, peak_u, peak_applied, runs = {}, {}, {}, []
    for i in (1, 2, 3):
        run = run_step(cd, i, amplitude, t_final, estimation_error=estimation_error, simulator_config=simulator_config,
                       log_period=log_period, divergence_bound=divergence_bound, setup=setup)
        runs.append(run)
        for j in (1, 2, 3):
            target = 1.0 if i == j else 0.0
            metrics[(i, j)] = step_metrics(run.t, run.y[j - 1] / amplitude, target=target)
        peak_u[i] = float(np.max(np.abs(run.u - cd.loop.u0[:, None])) / amplitude)
        peak_applied[i] = float(np.max(np.abs(run.u_applied - cd.loop.u0[:, None])) / amplitude)
    limits = None if cd.loop.torque_limits is None else limits_summary(runs, cd.loop.torque_limits)
    return DiagramMetrics(metrics=metrics, peak_u=peak_u, runs=runs, limits=limits, peak_u_applied=peak_applied)


def simulate_steps(cd, scenario: Scenario, estimation_error=None, setup=None) -> DiagramMetrics:
    """:func:`simulate_all` with the scenario's step size, horizon, sampling and integrator.

    Parameters
    ----------
    cd : ControlDiagram
        From :func:`arm_drake.MakeClosedLoopDiagram` (or :func:`arm_drake.build_for`).
    scenario : Scenario
        ``simulation``: the step (``nonlinear_step`` [rad] on the nonlinear arm,
        1 on a linear plant), ``t_final``, ``log_period``, the integrator.
    estimation_error : array_like (6,), optional
        x_hat(0) - x(0), for a loop with an observer.
    setup : callable, optional
        ``setup(root_context)`` before each run.

    Returns
    -------
    DiagramMetrics
        ``metrics[(i, j)]`` (step on input i, output j, normalized by the
        step), ``runs[i - 1]`` the time series of step i (``t``, ``x``, ``y``,
        ``u``, ``u_applied``, ``x_hat``), ``peak_u``.

    Raises
    ------
    SimulationError
        For something other than a ControlDiagram, an unstable loop or a run that diverges.

    Examples
    --------
    >>> import arm_drake as ad
    >>> scenario = ad.default_scenario()
    >>> res = ad.simulate_steps(ad.build_for(scenario, "sf", "linear", source="eq15"), scenario)
    >>> run = res.runs[0]
    >>> run.t.shape == run.y.shape[1:] and run.u.shape == (3, run.t.size)
    True
    >>> round(res.metrics[(1, 1)].settling_time_s, 2)
    0.76
    """
    check_control_diagram(cd)
    sim = scenario.simulation
    amp = sim.nonlinear_step if cd.loop.plant_kind == "nonlinear" else 1.0
    res = simulate_all(cd, amp, sim.t_final, estimation_error=estimation_error,
                       simulator_config=integrator_for(cd, sim), log_period=sim.log_period,
                       divergence_bound=sim.divergence_bound, setup=setup)
    res.max_final_error_pct = float(scenario.search.max_final_error_pct)
    return res


#: The longest integrator step of a sampled run [s]: the torque is constant within a sample, so a fixed-step
#: RK3 of at most 1 ms (one step a sample at 1 kHz and above) integrates it to ~1e-9 at the arm's frequencies,
#: at a third of the cost of restarting RK5's error control at every sample (``benchmarks/digital.py``).
SAMPLED_MAX_STEP_S = 1e-3


def sampled_simulator_config(T: float):
    """The ``SimulatorConfig`` of a sampled run: fixed-step RK3, steps of at most :data:`SAMPLED_MAX_STEP_S`
    that land on every sample of period ``T`` [s]."""
    import math

    substeps = max(1, math.ceil(T / SAMPLED_MAX_STEP_S - 1e-9))
    return SimulatorConfig(integration_scheme="runge_kutta3", use_error_control=False, max_step_size=T / substeps)


def _config_fields(config) -> tuple:
    return tuple(getattr(config, f) for f in ("integration_scheme", "max_step_size", "accuracy",
                                              "use_error_control", "target_realtime_rate", "publish_every_time_step"))


def integrator_for(cd, simulation):
    """The integrator a run of ``cd`` uses: the scenario's ``simulation.simulator``; for a sampled loop left at
    the default integrator, :func:`sampled_simulator_config` (the same for ``simulate`` and ``experiment
    digital``). A user's own integrator settings are kept."""
    if cd.sample_period_s is not None and _config_fields(simulation.simulator) == _config_fields(
            Simulation().simulator):
        return sampled_simulator_config(cd.sample_period_s)
    return simulation.simulator
