"""Integral action: the report's state feedback plus the integral of the tracking error.

As python-control's ``integral_action``: augment the plant with z' = r - y,
place the report's poles and three integrator poles on the augmented system
(or design it by LQR, ``method: lqr``), split the gain into K (on x) and Ki (on z). The prescaler G stays as a
feed-forward, so on the nominal linear model the integrator state is zero in
steady state; during a step it integrates the transient error, which adds
overshoot (about 21 % with the default integrator poles on the nonlinear arm:
``arm-drake simulate --scenario Integral --plant nonlinear``). What it removes
is the offset a disturbance, a parameter error or the nonlinear arm leaves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lqr import lqr_gain
from .placement import StateFeedbackDesign, place_gain, prescaler


@dataclass(frozen=True, kw_only=True)
class IntegralDesign(StateFeedbackDesign):
    """u = G r - K x + Ki z, z' = r - y (deviation coordinates).

    ``Ki`` (a field of every StateFeedbackDesign) is set; ``poles`` are the
    augmented closed loop's eigenvalues.

    Attributes
    ----------
    integrator_poles : ndarray or None
        As placed (None for the LQR method).
    tracking_time_s : float or None
        The anti-windup back-calculation's time constant, used where the
        torque is limited; None: no anti-windup.
    state_poles : ndarray
        The report's pole pattern on x: what a Luenberger observer of x scales
        (the augmented loop's poles do not separate into x and z parts).
    """

    integrator_poles: np.ndarray | None = None
    tracking_time_s: float | None = None
    state_poles: np.ndarray | None = None

    def loop_poles(self, A, B) -> np.ndarray:
        """The augmented closed loop's poles, as designed (x and the integrator states)."""
        return np.asarray(self.poles)

    def estimate_poles(self, A, B) -> np.ndarray:
        """The report's pattern on x (:attr:`state_poles`)."""
        return np.asarray(self.state_poles)


def augmented(A, B, C) -> tuple[np.ndarray, np.ndarray]:
    """The plant with the integral of the tracking error: [[A, 0], [-C, 0]], [[B], [0]] (z' = r - y)."""
    A, B, C = (np.asarray(v, dtype=float) for v in (A, B, C))
    n, p = A.shape[0], C.shape[0]
    return np.block([[A, np.zeros((n, p))], [-C, np.zeros((p, p))]]), np.vstack([B, np.zeros((p, B.shape[1]))])


def design_integral_lqr(A, B, C, *, Q, R, state_poles, tracking_time_s=None) -> IntegralDesign:
    """LQR on the augmented system (Drake's ``LinearQuadraticRegulator``), the gain split into K and Ki.

    ``state_poles`` is recorded for an observer of x (see :class:`IntegralDesign`).

    Raises
    ------
    DesignError
        Bad weights or an augmented system Drake refuses.
    """

    A, B, C = (np.asarray(v, dtype=float) for v in (A, B, C))
    n = A.shape[0]
    Aa, Ba = augmented(A, B, C)
    Ka, _ = lqr_gain(Aa, Ba, Q, R)
    K, Ki = Ka[:, :n], -Ka[:, n:]
    G = prescaler(A - B @ K, B, C)
    return IntegralDesign(K=K, G=G, poles=np.linalg.eigvals(Aa - Ba @ Ka),
                          placement="integral action: Drake LinearQuadraticRegulator on the augmented system",
                          Ki=Ki, tracking_time_s=tracking_time_s,
                          state_poles=np.asarray(state_poles, dtype=complex))


def design_integral(A, B, C, poles, *, integrator_poles, alpha=None, tracking_time_s=None) -> IntegralDesign:
    """Place ``poles`` and ``integrator_poles`` on the augmented system [[A, 0], [-C, 0]], [[B], [0]].

    Raises
    ------
    DesignError
        See :func:`~arm_drake.design.placement.place_gain` (the augmented
        system must be controllable: no plant zero at s = 0).
    """
    A, B, C = (np.asarray(v, dtype=float) for v in (A, B, C))
    n = B.shape[0]
    Aa, Ba = augmented(A, B, C)
    ip = np.asarray(integrator_poles, dtype=complex)
    Ka = place_gain(Aa, Ba, np.concatenate([np.asarray(poles, dtype=complex), ip]), what="poles and integrator poles")
    K, Ki = Ka[:, :n], -Ka[:, n:]
    G = prescaler(A - B @ K, B, C)
    return IntegralDesign(K=K, G=G, poles=np.linalg.eigvals(Aa - Ba @ Ka),
                          alpha=None if alpha is None else tuple(alpha),
                          placement="integral action: python-control place (Tits-Yang) on the augmented system",
                          Ki=Ki, integrator_poles=ip, tracking_time_s=tracking_time_s,
                          state_poles=np.asarray(poles, dtype=complex))
