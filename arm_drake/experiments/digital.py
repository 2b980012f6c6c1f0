"""The digital experiment: each design as a sampled controller, over sample rates and velocity sources.

Per design of ``digital.designs`` (affine state feedback) the three reference
steps run on the continuous plant (the nonlinear arm by default) with the law
sampled at each of ``digital.sample_rates_hz`` and its velocities from each of
``digital.velocity_sources`` (:mod:`arm_drake.systems.sampled`), plus one run
with a computation delay and a coarse encoder. Each run reports the spec over
the 9 pairs; ``slowest_rate_meeting_spec_hz`` is, per design and velocity
source, the slowest rate from which every faster rate of the sweep meets it
(null if the fastest does not).

``closed_loop_eigenvalues_z`` are those of the linear sampled loop on the
zero-order-hold model (Ad, Bd) where it is linear (no encoder quantization):
``eig(Ad - Bd K)`` for ideal velocities, the loop augmented with the previous
angles for differenced ones, with the observer's estimate for the observer,
with the delay line for a delay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..boundary import array, positive
from ..config.arm import ArmParameters
from ..config.implementation import VELOCITY_SOURCES, check_digital_horizon
from ..config.schema import Implementation, Scenario
from ..design.discrete import discrete_observer_gain, zoh_model
from ..errors import ArgumentError, ConfigError, SimulationError, one_line
from ..model.linearize import LinearModel
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import controller_kind, sampled_design
from .metrics import count_meeting_spec
from .parallel import InlineExecutor, map_units
from .progress import progress_bar
from .simulate import simulate_steps


def sampled_loop_matrix(model, K, *, T: float, velocity_source: str, delay_samples: int = 0,
                        observer_poles=None) -> np.ndarray:
    """The state matrix of the linear sampled loop (deviation coordinates, reference 0).

    Parameters
    ----------
    model : LinearModel
    K : ndarray (3, 6)
        The gain the controller runs.
    T : float
        Sample period [s].
    velocity_source : {"ideal", "difference", "observer"}
    delay_samples : int
        Whole samples between the sample and the torque.
    observer_poles : array_like, optional
        Continuous observer poles (``observer``), mapped by z = exp(s T).
    """
    T = positive(T, "sampled_loop_matrix(T)", "a sample period [s]")
    if velocity_source not in VELOCITY_SOURCES:
        raise ArgumentError(f"sampled_loop_matrix(velocity_source): expected one of {', '.join(VELOCITY_SOURCES)}, "
                            f"got {velocity_source!r}")
    if delay_samples < 0:
        raise ArgumentError(f"sampled_loop_matrix(delay_samples): expected a whole number of samples >= 0, got "
                            f"{delay_samples}")
    Ad, Bd = zoh_model(model.A, model.B, T)
    C = np.asarray(model.C, dtype=float)
    K = array(K, (Bd.shape[1], Ad.shape[0]), "sampled_loop_matrix(K)", "a finite gain, inputs x states")
    n, m = Ad.shape[0], Bd.shape[1]
    Sq = np.hstack([np.eye(3), np.zeros((3, 3))])
    if velocity_source == "ideal":
        # the controller's state: none; u[k] = -K x[k]
        F, Gc, Hc, Dc = np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), -K
    elif velocity_source == "difference":
        # state q[k-1]; u = -Kq q - Kv (q - q_prev) / T
        Kq, Kv = K[:, :3], K[:, 3:]
        F, Gc, Hc, Dc = np.zeros((3, 3)), Sq, Kv / T, -(Kq + Kv / T) @ Sq
    elif velocity_source == "observer":
        Ld = discrete_observer_gain(model, observer_poles, T)
        # state x_hat; x_hat[k+1] = (Ad - Ld C - Bd K) x_hat + Ld C x (with the applied torque -K x_hat)
        F, Gc, Hc, Dc = Ad - Ld @ C - Bd @ K, Ld @ C, -K, np.zeros((m, n))
        if delay_samples:
            return None  # the observer then models the delayed torque: not one matrix of these blocks
    else:
        raise ValueError(f"velocity_source: {velocity_source!r}")
    nc = F.shape[0]
    # the plant x, the controller's state, and a delay line of d torques: u_applied = oldest
    d = delay_samples
    N = n + nc + m * d
    M = np.zeros((N, N))
    if d == 0:
        M[:n, :n] = Ad + Bd @ Dc
        M[:n, n:n + nc] = Bd @ Hc
    else:
        M[:n, :n] = Ad
        M[:n, n + nc + m * (d - 1):] = Bd  # the torque computed d samples ago
        line = n + nc
        M[line:line + m, :n] = Dc  # the newest torque enters the line
        M[line:line + m, n:n + nc] = Hc
        for i in range(1, d):
            M[line + m * i:line + m * (i + 1), line + m * (i - 1):line + m * i] = np.eye(m)
    M[n:n + nc, :n] = Gc
    M[n:n + nc, n:n + nc] = F
    return M


def _spec_metrics(pairs, spec) -> dict:
    settled = all(p["settled"] for p in pairs)
    return {"n_meeting_spec": count_meeting_spec(pairs, spec), "max_overshoot_pct": max(p["overshoot_pct"] for p in pairs),
            "max_settling_time_s": max(p["settling_time_s"] for p in pairs) if settled else None}


def update_cost(velocity_source: str) -> dict:
    """Multiply-adds of one controller update (the law ``u0 + G r - K (x - x0)`` and the velocity source)."""
    law = 3 * 6 + 3 * 3 + 3  # K x, G r, the offset
    extra = {"ideal": 0, "difference": 6, "observer": 6 * 6 + 6 * 6 + 6}[velocity_source]
    return {"multiply_adds": law + extra, "law": law, "velocity_source": extra}


@dataclass(frozen=True, kw_only=True)
class DigitalJob:
    """What every run of the digital sweep needs, picklable (no Drake objects).

    ``plan``: (index into ``cases``, velocity source, rate [Hz], delay [samples], encoder counts or None).
    """

    scenario: Scenario
    plant_kind: str
    model: LinearModel
    arm: ArmParameters
    cases: tuple
    plan: tuple


def evaluate_digital_runs(job: DigitalJob, indices) -> list[dict]:
    """The entries of the plan's runs ``indices`` (``diverged`` with its reason where the sampled loop ran away).
    A pure function of its arguments."""
    return [_digital_run(job, i) for i in indices]


def _digital_run(job: DigitalJob, i: int) -> dict:
    c, src, rate, delay, counts = job.plan[i]
    case, model, gain = job.cases[c], job.model, job.scenario.digital.gain
    T = 1.0 / rate
    sd = sampled_design(model, case.sf, T=T, gain=gain, spec=case.spec)
    observer_poles = 5.0 * np.asarray(case.sf.estimate_poles(model.A, model.B))
    im = Implementation(sample_period_s=T, delay_samples=delay, encoder_counts_per_rev=counts,
                        velocity_source=src, gain=gain)
    cd = MakeClosedLoopDiagram(model, sd, plant=job.plant_kind, arm=job.arm, implementation=im,
                               observer_poles=observer_poles)
    try:
        metrics = _spec_metrics(simulate_steps(cd, job.scenario).payload()["pairs"], job.scenario.search)
        metrics["diverged"] = False
    except SimulationError as exc:  # too slow a rate: the sampled loop is unstable, which is the result
        metrics = {"n_meeting_spec": 0, "max_overshoot_pct": None, "max_settling_time_s": None,
                   "diverged": True, "reason": one_line(exc)}
    eig = None
    if counts is None:
        M = sampled_loop_matrix(model, sd.K, T=T, velocity_source=src, delay_samples=delay,
                                observer_poles=observer_poles)
        if M is not None:
            z = np.linalg.eigvals(M)
            z = z[np.lexsort((z.imag, z.real))]
            eig = [[float(v.real), float(v.imag)] for v in z]
    entry = {"design": case.name, "velocity_source": src, "sample_rate_hz": rate, "delay_samples": delay,
             "encoder_counts_per_rev": counts, "gain": gain, "K": sd.K, "closed_loop_eigenvalues_z": eig,
             **metrics}
    if eig is not None:
        entry["spectral_radius"] = float(max(np.hypot(*zz) for zz in eig))
    return entry


def run_digital(scenario: Scenario, plant_kind: str, model, *, cases, executor=None, progress: bool = False
                ) -> tuple[dict, dict]:
    """(payload entries, runs): the sweep over rates and velocity sources for ``cases``.

    The sampled runs (design x source x rate, then the coarse one) go over ``executor`` (inline by default),
    one run per unit, with results identical to an inline run; ``progress``: a bar counting the runs.
    """
    dg = scenario.digital
    check_digital_horizon(dg, scenario.simulation.t_final)
    spec = scenario.search
    arm = scenario.arm  # without torque limits (check_sections refuses arm.effort_limits)
    for i, case in enumerate(cases):
        if case.sf.Ki is not None or not controller_kind(case.kind).affine:
            raise ConfigError(f"digital.designs[{i}]: {case.kind!r} has no sampled form here; expected an affine "
                              "state-feedback kind (pole_placement, lqr, decoupling)")
    rates = sorted(float(r) for r in dg.sample_rates_hz)
    continuous, records = {}, {}
    plan = [(c, src, rate, 0, None) for c in range(len(cases)) for src in dg.velocity_sources for rate in rates]
    plan.append((0, "difference", float(dg.coarse_rate_hz), dg.coarse_delay_samples,
                 dg.coarse_encoder_counts_per_rev))
    bar = progress_bar(len(cases) + len(plan), "digital", "run", progress)
    for case in cases:
        cd = MakeClosedLoopDiagram(model, case.sf, plant=plant_kind, arm=arm)
        res = simulate_steps(cd, scenario)
        m = _spec_metrics(res.payload()["pairs"], spec)
        continuous[case.name] = {"max_settling_time_s": m["max_settling_time_s"],
                                 "max_overshoot_pct": m["max_overshoot_pct"], "n_meeting_spec": m["n_meeting_spec"]}
        bar.update()
    job = DigitalJob(scenario=scenario, plant_kind=plant_kind, model=model, arm=arm, cases=tuple(cases),
                     plan=tuple(plan))
    runs = []
    for part in map_units(executor or InlineExecutor(), evaluate_digital_runs, job,
                          [[i] for i in range(len(plan))], kept="nothing of the sweep is kept; run it again"):
        runs += part
        bar.update(len(part))
    bar.close()
    for (c, src, rate, delay, counts), entry in zip(plan, runs):
        if delay == 0 and counts is None:
            records[(cases[c].name, src, rate)] = entry
    slowest = {}
    for case in cases:
        for src in dg.velocity_sources:
            best = None
            for rate in reversed(rates):  # from the fastest down: the slowest rate with every faster one meeting
                if records[(case.name, src, rate)]["n_meeting_spec"] == 9:
                    best = rate
                else:
                    break
            slowest.setdefault(case.name, {})[src] = best
    payload = {"sample_rates_hz": rates, "gain": dg.gain, "continuous": continuous, "runs": runs,
               "slowest_rate_meeting_spec_hz": slowest,
               "update_cost": {src: update_cost(src) for src in ("ideal", "difference", "observer")}}
    return payload, {"digital": runs, "continuous": continuous}


__all__ = ["DigitalJob", "evaluate_digital_runs", "run_digital", "sampled_loop_matrix", "update_cost"]
