"""Noise: measurement noise on y and torque noise on the joints, and the observers that face it.

The loop regulates the operating point (zero reference) while Drake
``RandomSource`` s feed seeded Gaussian white noise (see
:func:`~arm_drake.systems.closed_loop.AddWhiteNoiseSource`) into the
measurement and the applied torque.  A state-feedback controller acts on the
estimate of a :func:`~arm_drake.systems.controllers.MakeStateEstimator`
(a Luenberger observer with the report's poles or Drake's steady-state Kalman
gain).  The random sources force a step boundary every sample period anyway,
so the run is recorded with Drake loggers at that period.

Metrics (root mean square over the run, per component): the estimation error
x_hat - (x - x0), the output deviation y - y0 of the true (noise-free) joint
angles, and the applied torque's deviation from u0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.disturbance import check_noise_horizon
from ..errors import SimulationError, one_line
from ..systems.diagrams import MakeClosedLoopDiagram
from .integrator import apply_simulator_config
from .simulate import check_control_diagram, check_run_arguments


@dataclass(kw_only=True)
class NoiseRun:
    """A recorded noise run: samples every ``noise.sample_period_s``.

    Attributes
    ----------
    t : ndarray (T,)
    dx, x_hat : ndarray (6, T)
        True state deviation from x0 and its estimate [rad, rad/s]; ``x_hat`` is None for a loop on the
        measured state (a kind that takes no estimate: computed torque).
    dy : ndarray (3, T)
        True output deviation [rad].
    du : ndarray (3, T)
        Applied torque minus u0 [N m].
    seed : int
    """

    t: np.ndarray
    dx: np.ndarray
    x_hat: np.ndarray | None
    dy: np.ndarray
    du: np.ndarray
    seed: int

    def metrics(self) -> dict:
        """The ``noise`` object of the JSON contract."""
        rms = lambda v: np.sqrt(np.mean(v**2, axis=1))  # noqa: E731
        if self.x_hat is None:  # the controller measures the state itself: nothing is estimated
            return {"rms_estimation_error": None, "rms_estimation_error_total": None,
                    "rms_angle_estimation_error_rad": None, "rms_velocity_estimation_error_rad_s": None,
                    "rms_output_error": rms(self.dy).tolist(), "rms_torque_Nm": rms(self.du).tolist(),
                    "seed": self.seed}
        e = self.x_hat - self.dx
        per_state = rms(e)
        return {"rms_estimation_error": per_state.tolist(),
                # sqrt(trace E[e e']): the Kalman filter's own criterion, in mixed units (rad and rad/s)
                "rms_estimation_error_total": float(np.sqrt(np.sum(np.mean(e**2, axis=1)))),
                "rms_angle_estimation_error_rad": per_state[:3].tolist(),
                "rms_velocity_estimation_error_rad_s": per_state[3:].tolist(),
                "rms_output_error": rms(self.dy).tolist(), "rms_torque_Nm": rms(self.du).tolist(),
                "seed": self.seed}


def MakeNoisyLoop(model, sf, L, *, plant: str, arm, noise, torque_limits=None):
    """A state-feedback design on the estimate of an observer with gain ``L``, under the scenario's noise.

    :func:`~arm_drake.systems.diagrams.MakeClosedLoopDiagram` with a zero
    reference, the noise sources and loggers every ``noise.sample_period_s``
    (``cd.loggers``: ``x``, ``x_hat``, ``u_applied``, ...).
    """
    return MakeClosedLoopDiagram(model, sf, plant=plant, arm=arm, L=L, noise=noise, torque_limits=torque_limits,
                                 loggers=noise.sample_period_s, reference=np.zeros(3))


def run_noise(cd, noise, t_final: float, simulator_config=None) -> NoiseRun:
    """Simulate a noisy loop (:func:`MakeNoisyLoop`) from rest at the operating point with ``noise.seed``.

    The design model's ``C`` gives the true output deviation C (x - x0); the
    integrator is ``simulator_config`` or else ``noise.simulator``.

    Raises
    ------
    SimulationError
        When Drake fails or the response is not finite.

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.load_scenario(text="simulation: {t_final: 1.0}")
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> L = ad.observer_gain(model, ad.Kalman(), sf, noise=s.noise).L
    >>> run = ad.run_noise(ad.MakeNoisyLoop(model, sf, L, plant="nonlinear", arm=s.arm, noise=s.noise), s.noise, 1.0)
    >>> run.x_hat.shape == run.dx.shape, run.seed
    (True, 1)
    """
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator

    check_control_diagram(cd)
    check_noise_horizon(noise, t_final)  # before any work, naming the scenario's field
    check_run_arguments(cd, t_final, noise.sample_period_s, where="run_noise")

    diagram, loop, sinks = cd.diagram, cd.loop, cd.loggers
    simulator = Simulator(diagram)
    apply_simulator_config(simulator_config or noise.simulator, simulator)
    context = simulator.get_mutable_context()
    # every RandomSource draws its own seed from this generator, in a fixed order
    diagram.SetRandomContext(context, RandomGenerator(int(noise.seed)))
    loop.set_initial_state(context)
    try:
        simulator.AdvanceTo(t_final)
    except RuntimeError as exc:
        raise SimulationError(f"{diagram.get_name()}: the simulation failed ({one_line(exc)})") from None
    logs = {k: s.FindLog(context) for k, s in sinks.items()}
    t = logs["state"].sample_times()
    dx = logs["state"].data() - loop.x0[:, None]
    x_hat = logs["estimated_deviation"].data() if "estimated_deviation" in logs else None
    du = logs["applied_actuation"].data() - loop.u0[:, None]
    if not all(np.all(np.isfinite(v)) for v in (dx, x_hat, du) if v is not None):
        raise SimulationError(f"{diagram.get_name()}: simulation diverged (non-finite state)")
    return NoiseRun(t=t, dx=dx, x_hat=x_hat, dy=np.asarray(cd.model.C, dtype=float) @ dx, du=du, seed=int(noise.seed))
