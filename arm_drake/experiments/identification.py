"""Identification: excite the arm along a Fourier-series motion, log it, and fit its parameters to the log.

``excite`` (:func:`run_excitation`) runs the scenario's nonlinear arm, its drivetrain's friction and motors
included, along the motion of :class:`~arm_drake.config.identification.Identification` tracked by the
section's controller, and returns the log with its noise.  ``identify`` (:func:`identify`) fits the rigid
arm's base inertial parameters (:mod:`arm_drake.model.regressor`, Drake's ``DecomposeLumpedParameters``)
and each joint's viscous and Coulomb friction by least squares:

    tau = W_b(q, qdot, qddot) beta + b qdot + F_c tanh(qdot / w_s)

with the drivetrain's own regularization width w_s.  The log's velocities are smoothed, and differentiated
into accelerations, by one Savitzky-Golay filter (a cubic fit over ``filter_window_s``, zero phase); the
torques and angles go through the same smoothing, so every signal of a row is seen through the same
filter.  Samples within a filter window of a joint's velocity reversal are left out (the friction flips
there faster than any filter follows).  The rows are thinned to two per window (nearly independent noise), the last
``validation_fraction`` of the log is held out, and the standard errors are the least-squares ones,
sigma^2 (Phi^T Phi)^-1.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.drivetrain import DEFAULT_STICTION_VELOCITY
from ..config.schema import Scenario, validate_arm
from ..errors import ConfigError, DesignError, SimulationError, one_line
from ..fileio import read_regular_file
from ..model.linearize import linear_model
from ..model.regressor import arm_regressor, base_columns
from ..systems.diagrams import MakeClosedLoopDiagram
from .integrator import apply_simulator_config
from .sections import check_sections, loop_sections
from .suite import state_feedback_case

N = 3
#: The CSV's columns, in order.
COLUMNS = ("t", "q1", "q2", "q3", "qdot1", "qdot2", "qdot3", "u1", "u2", "u3")
#: Its first line: the units.
UNITS_LINE = "# t [s]; q1..q3 joint angles [rad]; qdot1..qdot3 joint velocities [rad/s]; u1..u3 absolute joint torques [N m]"
#: The log's first line: what says a file is one excite wrote (``excite --out`` replaces only such a file).
LOG_SIGNATURE = "# written by arm-drake excite (excite --out replaces it)"
#: The largest log read [bytes].
MAX_LOG_BYTES = 1 << 30
#: The fewest rows a log must have to be fitted.
MIN_ROWS = 100
#: Random states the base columns are chosen at (the regressor's rank over them is its rank everywhere).
RANK_STATES = 64


@dataclass(kw_only=True)
class ExcitationLog:
    """A log of the arm: time [s] (T,), joint angles q [rad], velocities qdot [rad/s], absolute torques u [N m]
    (3, T) each; the motion's Fourier coefficients (3, harmonics) [rad] and its regressor's condition number."""

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    u: np.ndarray
    coefficients: np.ndarray | None = None
    condition_number: float | None = None


#: The worst-conditioned regressor a fit accepts: beyond it the estimate is rounding (a log at 1e9 Hz had
#: 3.5e20 and ended in a LinAlgError).
MAX_CONDITION_NUMBER = 1e8


def check_identifiable_arm(arm, where: str) -> None:
    """A ConfigError for an arm whose log the rigid model cannot fit: elastic joints or backlash."""
    d = arm.drivetrain
    if d.elastic() or any(d.backlash_rad):
        raise ConfigError(f"arm.drivetrain: {where} fits the rigid arm (its joint angles are the links'); "
                          "expected arm.drivetrain.joint_stiffness_Nm_per_rad: null and no backlash")


def _fourier(coefficients, f0, t):
    """(q - q0, qdot, qddot) (3, T) each of ``sum_k c_k (1 - cos(2 pi k f0 t))``."""
    k = np.arange(1, coefficients.shape[1] + 1)
    w = 2 * np.pi * f0 * k  # (H,)
    ph = np.outer(w, t)  # (H, T)
    q = coefficients @ (1 - np.cos(ph))
    qd = coefficients @ (w[:, None] * np.sin(ph))
    qdd = coefficients @ (w[:, None] ** 2 * np.cos(ph))
    return q, qd, qdd


def friction_columns(qdot, stiction_velocity) -> np.ndarray:
    """The friction part of the regressor, rows like :meth:`Regressor.stacked`: (3 T, 6), columns viscous 1..3
    then Coulomb 1..3, for velocities ``qdot`` (T, 3)."""
    qdot = np.asarray(qdot, dtype=float)
    T = qdot.shape[0]
    out = np.zeros((T, N, 2 * N))
    for j in range(N):
        out[:, j, j] = qdot[:, j]
        out[:, j, N + j] = np.tanh(qdot[:, j] / float(stiction_velocity[j]))
    return out.reshape(T * N, 2 * N)


def base_of(arm) -> tuple[np.ndarray, np.ndarray]:
    """(base column indices, K) of ``arm``'s regressor: W_dependent = W_base K at every state, so the base
    parameters are beta = alpha_base + K alpha_dependent."""
    reg = arm_regressor(arm)
    rng = np.random.default_rng(0)
    X = rng.uniform(-np.pi, np.pi, (3, RANK_STATES, N)) * np.array([1.0, 2.0, 4.0])[:, None, None]
    W = reg.stacked(*X)
    base = base_columns(W)
    dep = np.setdiff1d(np.arange(W.shape[1]), base)
    K = np.linalg.lstsq(W[:, base], W[:, dep], rcond=None)[0] if dep.size else np.zeros((base.size, 0))
    return base, K


def base_parameter_names(arm) -> list[str]:
    """Each base parameter as the lumped parameters it stands for (``(m1 * cx1) + 0.5 (m2 + mm2 + m3 + mm3)``)."""
    reg = arm_regressor(arm)
    base, K = base_of(arm)
    dep = np.setdiff1d(np.arange(len(reg.names)), base)
    out = []
    for r, b in enumerate(base):
        terms = [reg.names[b]] + [f"{K[r, c]:+.6g} {reg.names[d]}" for c, d in enumerate(dep) if abs(K[r, c]) > 1e-9]
        out.append(" ".join(terms))
    return out


def true_base_parameters(arm) -> np.ndarray:
    """beta of ``arm`` (what a perfect fit returns): its lumped parameters folded into the base ones."""
    reg = arm_regressor(arm)
    alpha = reg.parameters(arm)
    base, K = base_of(arm)
    dep = np.setdiff1d(np.arange(alpha.size), base)
    return alpha[base] + K @ alpha[dep]


def excitation_motion(scenario: Scenario) -> tuple[np.ndarray, float]:
    """(coefficients (3, harmonics) [rad], condition number) of the best-conditioned of the section's
    candidate motions: the regressor (base columns and friction) on one period, 400 points."""
    ident = scenario.identification
    arm = scenario.arm
    reg = arm_regressor(arm)
    base, _ = base_of(arm)
    q0 = np.asarray(scenario.operating_point.q, dtype=float)
    rng = np.random.default_rng([int(ident.seed), 1])
    t = np.linspace(0.0, 1.0 / ident.base_frequency_hz, 400, endpoint=False)
    ws = _stiction(arm)
    best, best_cond = None, math.inf
    for _ in range(ident.candidates):
        c = rng.uniform(-1.0, 1.0, (N, ident.harmonics)) / np.arange(1, ident.harmonics + 1)
        dq, _, _ = _fourier(c, ident.base_frequency_hz, t)
        c *= (np.asarray(ident.amplitude_rad) / np.max(np.abs(dq), axis=1))[:, None]
        dq, dqd, dqdd = _fourier(c, ident.base_frequency_hz, t)
        Phi = np.hstack([reg.stacked((q0[:, None] + dq).T, dqd.T, dqdd.T)[:, base], friction_columns(dqd.T, ws)])
        cond = float(np.linalg.cond(Phi))
        if cond < best_cond:
            best, best_cond = c, cond
    return best, best_cond


def _stiction(arm) -> np.ndarray:
    return np.asarray(arm.drivetrain.stiction_velocity_rad_per_s, dtype=float)


def excitation_trajectory(scenario: Scenario, coefficients):
    """The motion as a Drake ``PiecewisePolynomial`` (cubic, continuous second derivatives, knots every 5 ms)."""
    from pydrake.trajectories import PiecewisePolynomial

    ident = scenario.identification
    t = np.arange(0.0, ident.duration_s + 0.005, 0.005)
    q0 = np.asarray(scenario.operating_point.q, dtype=float)
    dq, dqd, _ = _fourier(coefficients, ident.base_frequency_hz, t)
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t, q0[:, None] + dq, dqd[:, :1], dqd[:, -1:])


def run_excitation(scenario: Scenario, *, noise: bool = True) -> ExcitationLog:
    """Run the scenario's arm along its exciting motion and log it (with the section's noise unless ``noise``
    is False).

    Raises
    ------
    ConfigError
        For an arm with elastic joints or backlash (the fit is the rigid arm's).
    SimulationError
        When the run fails.
    """
    from pydrake.systems.analysis import Simulator

    check_sections(scenario, "excite")
    check_identifiable_arm(scenario.arm, "identify")
    ident = scenario.identification
    coefficients, cond = excitation_motion(scenario)
    traj = excitation_trajectory(scenario, coefficients)
    model = linear_model(scenario, "drake", "equilibrium")
    case = state_feedback_case(model, scenario, ident.design)
    cd = MakeClosedLoopDiagram(model, case.sf, plant="nonlinear", arm=scenario.arm, trajectory=traj,
                               loggers=ident.sample_period_s,
                               torque_limits=loop_sections(scenario, "nonlinear")["torque_limits"])
    sim = Simulator(cd.diagram)
    apply_simulator_config(scenario.simulation.simulator, sim)
    root = sim.get_mutable_context()
    if cd.diagram.HasInputPort("torque_disturbance"):
        cd.diagram.GetInputPort("torque_disturbance").FixValue(root, np.zeros(3))
    start = np.concatenate([np.asarray(traj.value(0.0)).ravel(), np.zeros(3)])
    cd.loop.set_initial_state(root, start - cd.loop.x0)
    try:
        sim.AdvanceTo(ident.duration_s)
    except RuntimeError as exc:
        raise SimulationError(f"excite: the run failed ({one_line(exc)})") from None
    x_log, u_log = cd.loggers["state"].FindLog(root), cd.loggers["applied_actuation"].FindLog(root)
    t, x, u = x_log.sample_times(), x_log.data(), u_log.data()
    # a logger publishes at its period from t = 0; keep the samples on the period's grid only
    keep = np.isclose(np.round(t / ident.sample_period_s) * ident.sample_period_s, t, rtol=0, atol=1e-9)
    t, x, u = t[keep], x[:, keep], u[:, keep]
    _, first = np.unique(np.round(t / ident.sample_period_s), return_index=True)
    t, x, u = t[first], x[:, first], u[:, first]
    log = ExcitationLog(t=t, q=x[:N].copy(), qdot=x[N:].copy(), u=u.copy(), coefficients=coefficients,
                        condition_number=cond)
    return with_noise(log, ident, ident.seed) if noise else log


def with_noise(log: ExcitationLog, identification, seed: int) -> ExcitationLog:
    """``log`` with the section's measurement noise drawn from ``seed``: the sensors' noise, which the run
    itself never sees (the controller tracks the true state), so one run serves every seed."""
    rng = np.random.default_rng([int(seed), 2])
    sq, su = identification.measurement_noise_std_rad, identification.torque_noise_std_Nm
    dt = identification.sample_period_s
    return dataclasses.replace(log, q=log.q + sq * rng.standard_normal(log.q.shape),
                               qdot=log.qdot + sq * math.sqrt(2.0) / dt * rng.standard_normal(log.qdot.shape),
                               u=log.u + su * rng.standard_normal(log.u.shape))


def log_text(log: ExcitationLog) -> str:
    """The log as CSV text: the units line, the header, one row per sample (17 significant digits)."""
    rows = np.vstack([log.t[None], log.q, log.qdot, log.u]).T
    lines = [LOG_SIGNATURE, UNITS_LINE, ",".join(COLUMNS)] + [",".join(f"{v:.17g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def read_log(path, name: str = "--data") -> ExcitationLog:
    """Read a log written by ``excite`` (or any CSV with its columns); a bad log is one ConfigError line.

    Raises
    ------
    ConfigError
        A missing or unreadable file, wrong columns, a non-numeric or NaN row, too few rows, time not
        increasing, or a joint that does not move (nothing to identify from).
    """
    path = Path(path)
    # read bounded, a regular file only: a log of hours at 1 kHz is under a gigabyte; /dev/zero or a FIFO
    # with no writer is refused at once
    raw = read_regular_file(path, MAX_LOG_BYTES, name, "a CSV log from arm-drake excite")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{name}: {path} is not UTF-8 text (byte {exc.start}); expected a CSV log from "
                          "arm-drake excite") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ConfigError(f"{name}: {path} holds no header; expected the columns {', '.join(COLUMNS)}")
    header = [c.strip() for c in lines[0].split(",")]
    if header != list(COLUMNS):
        raise ConfigError(f"{name}: {path} has the columns {', '.join(header)}; expected {', '.join(COLUMNS)}")
    rows = []
    for i, ln in enumerate(lines[1:], start=2):
        cells = ln.split(",")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise ConfigError(f"{name}: {path} row {i}: expected {len(COLUMNS)} numbers, got {ln[:60]!r}") from None
        if len(values) != len(COLUMNS):
            raise ConfigError(f"{name}: {path} row {i}: expected {len(COLUMNS)} numbers, got {len(values)}")
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(f"{name}: {path} row {i}: expected finite numbers, got {ln[:60]!r} (NaN or inf)")
        rows.append(values)
    if len(rows) < MIN_ROWS:
        raise ConfigError(f"{name}: {path} has {len(rows)} rows; expected at least {MIN_ROWS} (a log too short "
                          "to fit)")
    data = np.array(rows)
    log = ExcitationLog(t=data[:, 0], q=data[:, 1:4].T, qdot=data[:, 4:7].T, u=data[:, 7:10].T)
    check_log(log, f"{name}: {path}", rows_from=2)
    return log


#: The largest torque a log may hold [N m] (a thousand times the torque that holds the arm): beyond it the
#: least squares lose every digit of the rest.
MAX_LOG_TORQUE_NM = 1e4


def check_log(log: ExcitationLog, name: str, *, rows_from: int | None = None) -> None:
    """A ConfigError ``"<name>: ..."`` for a log that cannot identify the arm, whoever made it (``read_log``
    and :func:`identify` both check): shapes and finite values, at least ``MIN_ROWS`` samples, time
    increasing and evenly sampled, in seconds (the logged velocities are the angles' rate of change, not a
    thousand times it), every joint moving and every torque changing, torques of a physical size.
    ``rows_from``: the file's row of the first sample, for the messages (None: sample indices)."""
    where = (lambda k: f" row {k + rows_from}") if rows_from is not None else (lambda k: f" sample {k}")
    t = np.asarray(log.t, dtype=float)
    arrays = {"q": log.q, "qdot": log.qdot, "u": log.u}
    if t.ndim != 1:
        raise ConfigError(f"{name}: expected the times as one row of samples, got shape {t.shape}")
    for key, a in arrays.items():
        a = np.asarray(a, dtype=float)
        if a.shape != (N, t.size):
            raise ConfigError(f"{name}: {key} has shape {a.shape}; expected ({N}, {t.size}), one row a joint and "
                              "one column a time")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"{name}: {key} is not finite everywhere; expected finite numbers")
    if t.size < MIN_ROWS:
        raise ConfigError(f"{name}: {t.size} samples; expected at least {MIN_ROWS} (a log too short to fit)")
    if not np.all(np.isfinite(t)):
        raise ConfigError(f"{name}: time is not finite everywhere; expected finite numbers")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0)) + 1  # the sample where time stops increasing
        raise ConfigError(f"{name}{where(k)}: time {t[k]:g} s after {t[k - 1]:g} s; expected time increasing")
    if np.ptp(dt) > 1e-6 * np.mean(dt) + 1e-12:
        raise ConfigError(f"{name}: samples {np.min(dt):g} to {np.max(dt):g} s apart; expected evenly sampled "
                          "time (the filter differentiates over a fixed step)")
    q, qdot, u = (np.asarray(a, dtype=float) for a in (log.q, log.qdot, log.u))
    for j in range(N):
        if np.ptp(q[j]) < 1e-6:
            raise ConfigError(f"{name}: joint {j + 1} does not move (q{j + 1} spans {np.ptp(q[j]):.2g} rad); "
                              "expected an excited joint (its parameters cannot be identified)")
        if np.ptp(u[j]) < 1e-9:
            raise ConfigError(f"{name}: torque u{j + 1} does not change (it spans {np.ptp(u[j]):.2g} N m); "
                              "expected the torques that moved the arm (nothing to fit its dynamics to)")
    if np.max(np.abs(u)) > MAX_LOG_TORQUE_NM:
        raise ConfigError(f"{name}: a torque of {np.max(np.abs(u)):.3g} N m; expected torques of at most "
                          f"{MAX_LOG_TORQUE_NM:g} N m (a log of this arm)")
    # time in seconds: the logged velocities agree with the angles' own rate of change (a log with time in
    # milliseconds has them a thousand times that)
    rate = np.gradient(q, t, axis=1)
    scale = float(np.linalg.norm(qdot) / max(np.linalg.norm(rate), 1e-300))
    if not 0.5 <= scale <= 2.0:
        raise ConfigError(f"{name}: the logged velocities are {scale:.3g} times the angles' rate of change; "
                          "expected time in seconds and velocities in rad/s")


def _smoothed(log: ExcitationLog, window_s: float):
    """(q, qdot, qddot, u) (T, 3) each through the Savitzky-Golay filter (cubic over ``window_s``), and the
    window's length in samples."""
    from scipy.signal import savgol_filter

    dt = float(np.mean(np.diff(log.t)))
    n = max(5, int(round(window_s / dt)) | 1)  # odd, at least 5 samples
    n = min(n, log.t.size if log.t.size % 2 else log.t.size - 1)  # no longer than the log, still odd
    smooth = lambda x, d=0: savgol_filter(x, n, 3, deriv=d, delta=dt, axis=1, mode="interp").T  # noqa: E731
    return smooth(log.q), smooth(log.qdot), smooth(log.qdot, 1), smooth(log.u), n


def identify(log: ExcitationLog, scenario: Scenario) -> dict:
    """Fit the base parameters and the friction of the scenario's arm geometry to ``log`` (see the module).

    Returns
    -------
    dict
        ``base_parameters`` [{name, estimate, std_error}], ``friction`` [{joint, viscous_Nm_s_per_rad,
        coulomb_Nm, viscous_std_error, coulomb_std_error}], ``mass_matrix_at_q0`` (3x3) [kg m^2],
        ``gravity_at_q0_Nm`` (3), ``validation`` {torque_rms_error_Nm (3), samples}, ``fit`` {rows,
        filter_window_samples, condition_number, residual_std_Nm}.

    Raises
    ------
    ConfigError
        For an arm the rigid model cannot fit, or a log too short for the filter and the held-out part.
    """
    check_identifiable_arm(scenario.arm, "identify")
    if not isinstance(log, ExcitationLog):
        raise ConfigError(f"identify(log): expected an ExcitationLog (arm_drake.read_log or run_excitation), got "
                          f"{type(log).__name__}")
    check_log(log, "--data")
    ident = scenario.identification
    arm = scenario.arm
    reg = arm_regressor(arm)
    base, _ = base_of(arm)
    q, qd, qdd, u, window = _smoothed(log, ident.filter_window_s)
    T = log.t.size
    edge = window  # the filter's ends are its least accurate part: drop a window at each end
    split = int(round(T * (1.0 - ident.validation_fraction)))
    if split - edge < 10 * window or T - edge - split < window:
        raise ConfigError(f"--data: a log of {T} samples is too short for a {window}-sample filter and a "
                          f"{ident.validation_fraction:g} held-out part; expected a longer log")
    ws = _stiction(arm)

    # within a window of a joint's velocity reversal its friction flips from -F_c to F_c in about
    # w_s / |qddot| (a millisecond): a jump of the acceleration no smoothing filter can follow, so those
    # samples are left out of the fit and the validation
    reversal = np.zeros(T, dtype=bool)
    for j in range(N):
        flips = np.nonzero(np.signbit(qd[1:, j]) != np.signbit(qd[:-1, j]))[0]
        for k in flips:
            reversal[max(0, k - window):k + window + 2] = True
    keep = ~reversal

    def rows(lo, hi, step=1):
        idx = np.arange(lo, hi)[keep[lo:hi]][::step]
        Phi = np.hstack([reg.stacked(q[idx], qd[idx], qdd[idx])[:, base], friction_columns(qd[idx], ws)])
        return Phi, u[idx].reshape(-1)

    Phi, y = rows(edge, split, max(1, window // 2))  # about two rows a window: nearly independent noise
    theta, *_ = np.linalg.lstsq(Phi, y, rcond=None)
    r = y - Phi @ theta
    dof = max(1, y.size - theta.size)
    sigma2 = float(r @ r) / dof
    cov = sigma2 * np.linalg.pinv(Phi.T @ Phi)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    nb = base.size
    beta, fr, se_b, se_f = theta[:nb], theta[nb:], se[:nb], se[nb:]
    # M(q0) and g(q0) of the estimate: inverse dynamics is linear in qddot
    q0 = np.asarray(scenario.operating_point.q, dtype=float)
    zero = np.zeros(N)
    g0 = reg.matrix(q0, zero, zero)[:, base] @ beta
    M0 = np.column_stack([reg.matrix(q0, zero, e)[:, base] @ beta - g0 for e in np.eye(N)])
    Pv, yv = rows(split, T - edge)
    rv = (yv - Pv @ theta).reshape(-1, N)
    cond = float(np.linalg.cond(Phi))
    if not (math.isfinite(cond) and cond <= MAX_CONDITION_NUMBER):
        raise ConfigError(f"--data: the log's regressor has condition number {cond:.3g}; expected at most "
                          f"{MAX_CONDITION_NUMBER:g} (a motion that excites every base parameter)")
    numbers = np.concatenate([theta, se, g0, M0.ravel(), rv.ravel(), [sigma2]])
    if not np.all(np.isfinite(numbers)):
        raise ConfigError("--data: the fit is not finite; expected a log that identifies the arm")
    names = base_parameter_names(arm)
    return {
        "base_parameters": [{"name": n, "estimate": float(b), "std_error": float(s)}
                            for n, b, s in zip(names, beta, se_b)],
        "friction": [{"joint": j + 1, "viscous_Nm_s_per_rad": float(fr[j]), "coulomb_Nm": float(fr[N + j]),
                      "viscous_std_error": float(se_f[j]), "coulomb_std_error": float(se_f[N + j])}
                     for j in range(N)],
        "mass_matrix_at_q0": M0.tolist(),
        "gravity_at_q0_Nm": g0.tolist(),
        "q0_rad": q0.tolist(),
        "validation": {"torque_rms_error_Nm": np.sqrt(np.mean(rv ** 2, axis=0)).tolist(), "samples": int(rv.shape[0])},
        "fit": {"rows": int(y.size), "filter_window_samples": int(window), "condition_number": cond,
                "residual_std_Nm": math.sqrt(sigma2)},
    }


def identified_arm(result: dict, scenario: Scenario):
    """A physically consistent arm whose base parameters equal ``result``'s estimate, and its friction.

    The scenario's geometry (link lengths, gear ratios, gravity, rotor model) is kept; the masses, centres
    of mass, inertias and rotor inertias are fitted by bounded least squares (scipy's ``least_squares``)
    from the scenario's arm: masses > 0, centres of mass on their links, inertias >= 0.  The arm's centres
    of mass lie on the link axes, so the ``(m * cy)`` parameters are 0 in it: what of the estimate they
    hold is the residual.  The drivetrain gets the estimated friction (negative estimates, noise about 0,
    as 0) with the scenario's regularization.

    Returns
    -------
    arm : Arm
    residual : ndarray
        Its base parameters less the estimate, per base parameter.

    Raises
    ------
    DesignError
        When no physical arm comes within the estimate's own uncertainty of it.
    """
    from scipy.optimize import least_squares

    arm0 = scenario.arm
    est = np.array([b["estimate"] for b in result["base_parameters"]])
    se = np.array([b["std_error"] for b in result["base_parameters"]])
    fields = ("link_masses", "com_distances", "link_inertias", "motor_masses", "rotor_inertias")
    full = np.concatenate([np.asarray(getattr(arm0, f), dtype=float) for f in fields])
    # motor 1 sits on the base's axis: its mass moves nothing and stays the scenario's
    free = np.ones(full.size, dtype=bool)
    free[fields.index("motor_masses") * 3] = False
    lo = np.concatenate([np.full(3, 1e-6), np.zeros(3), np.zeros(3), np.full(3, 1e-6), np.zeros(3)])[free]
    hi = np.concatenate([np.full(3, np.inf), np.asarray(arm0.link_lengths, float), np.full(9, np.inf)])[free]
    x0 = full[free]
    scale = np.maximum(np.abs(est), np.maximum(se, 1e-6))

    def arm_of(x):
        values = full.copy()
        values[free] = x
        parts = {f: [float(v) for v in values[3 * i:3 * i + 3]] for i, f in enumerate(fields)}
        return dataclasses.replace(arm0, **parts)

    def residual(x):
        try:
            return (true_base_parameters(arm_of(x)) - est) / scale
        except (ConfigError, ValueError, RuntimeError):
            return np.full(est.size, 1e6)  # a non-physical corner of the bounds (Drake refuses the body)

    fit = least_squares(residual, np.clip(x0, lo, hi), bounds=(lo, hi),
                        x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    arm = arm_of(fit.x)
    fr = result["friction"]
    coulomb = [max(0.0, f["coulomb_Nm"]) for f in fr]
    drivetrain = dataclasses.replace(
        arm0.drivetrain,
        viscous_friction_Nm_s_per_rad=[max(0.0, f["viscous_Nm_s_per_rad"]) for f in fr],
        coulomb_friction_Nm=coulomb,
        # a joint without Coulomb friction has no regularization width to keep (the section refuses one)
        stiction_velocity_rad_per_s=[w if c > 0 else DEFAULT_STICTION_VELOCITY
                                     for w, c in zip(arm0.drivetrain.stiction_velocity_rad_per_s, coulomb)])
    arm = dataclasses.replace(arm, drivetrain=drivetrain)
    try:
        validate_arm(arm)
    except ConfigError as exc:
        raise DesignError(f"--write-scenario: the fitted arm is not physical ({exc})") from None
    r = true_base_parameters(arm) - est
    worst = int(np.argmax(np.abs(r) / np.maximum(se, 1e-12)))
    if abs(r[worst]) > 3 * se[worst] + 1e-9 * abs(est[worst]):
        raise DesignError(f"--write-scenario: no physical arm of this geometry has the estimated base parameters: "
                          f"{result['base_parameters'][worst]['name']} misses by {r[worst]:.3g} "
                          f"({abs(r[worst]) / se[worst]:.3g} standard errors); expected a log of this arm")
    return arm, r


def arm_yaml(arm) -> str:
    """``arm`` as a scenario file's ``arm`` section (YAML every command reads with ``--config``)."""
    import yaml

    return yaml.safe_dump({"arm": dataclasses.asdict(arm)}, sort_keys=False)


__all__ = ["check_log", "COLUMNS", "LOG_SIGNATURE", "ExcitationLog", "UNITS_LINE", "base_of", "base_parameter_names", "check_identifiable_arm",
           "excitation_motion", "excitation_trajectory", "friction_columns", "identify", "log_text", "read_log",
           "run_excitation", "true_base_parameters", "with_noise", "identified_arm", "arm_yaml"]
