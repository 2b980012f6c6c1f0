"""The steady-state Kalman filter gain (Drake's ``SteadyStateKalmanFilter``).

The arm's process noise is a torque noise w_tau of intensity diag(Wp) entering
through B (x' = A x + B (u + w_tau)), so the state noise intensity is
W = B diag(Wp) B^T; the measurement noise on y = C x has intensity
V = diag(Vm).  The gain L = P C^T V^-1, with P the stabilizing solution of the
filter Riccati equation A P + P A^T - P C^T V^-1 C P + W = 0, minimises the
steady-state mean squared estimation error trace(P) among linear observers.
"""

from __future__ import annotations

import numpy as np

from ..boundary import state_space
from ..errors import DesignError
from .observer import check_observable


#: The largest ratio of the fastest to the slowest estimation-error pole a computed filter may have.
MAX_FILTER_POLE_SPAN = 1e9


def noise_covariances(B, process_intensity, measurement_intensity) -> tuple[np.ndarray, np.ndarray]:
    """W = B diag(process_intensity) B^T and V = diag(measurement_intensity)."""
    B = np.asarray(B, dtype=float)
    W = B @ np.diag(np.asarray(process_intensity, dtype=float)) @ B.T
    return 0.5 * (W + W.T), np.diag(np.asarray(measurement_intensity, dtype=float))


def filter_riccati_check(A, C, W, V, *, L) -> dict:
    """Checks of a steady-state Kalman gain against scipy's CARE (an independent solve).

    Returns ``filter_riccati_residual`` (max |A P + P A' - P C' V^-1 C P + W|
    with scipy's P) and ``filter_gain_vs_scipy`` (max |L - P C' V^-1|).
    """
    from scipy.linalg import solve_continuous_are  # lazy: scipy.linalg, only for this check

    A, C, W, V, L = (np.asarray(v, dtype=float) for v in (A, C, W, V, L))
    try:
        P = solve_continuous_are(A.T, C.T, W, V)
    except (ValueError, np.linalg.LinAlgError) as exc:
        # scipy's pencil method fails on badly scaled intensities where Drake's solve still holds; the gain is
        # then checked by its poles (kalman_gain) but not against scipy: say so rather than report a number
        return {"filter_riccati_residual": None, "filter_gain_vs_scipy": None,
                "scipy_check": f"scipy's solve_continuous_are failed: {' '.join(str(exc).split())}"}
    residual = A @ P + P @ A.T - P @ C.T @ np.linalg.solve(V, C @ P) + W
    return {"filter_riccati_residual": float(np.max(np.abs(residual))),
            "filter_gain_vs_scipy": float(np.max(np.abs(L - P @ C.T @ np.linalg.inv(V))))}


def kalman_gain(A, B, C, *, process_intensity, measurement_intensity) -> np.ndarray:
    """The steady-state Kalman gain L (n x p) for torque and measurement noise intensities.

    Parameters
    ----------
    A, B, C : array_like
        The linear model (deviation coordinates).
    process_intensity : array_like (m,)
        Torque noise intensities [N^2 m^2 s], > 0.
    measurement_intensity : array_like (p,)
        Measurement noise intensities [rad^2 s], > 0.

    Raises
    ------
    DesignError
        Intensities not > 0, an unobservable model, or Drake's refusal.
    """
    from pydrake.systems.estimators import SteadyStateKalmanFilter

    A, B, C = state_space(A, B, C, where="kalman_gain")
    for name, v in (("noise.process_intensity", process_intensity), ("noise.measurement_intensity", measurement_intensity)):
        v = np.asarray(v, dtype=float)
        if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise DesignError(f"{name}: expected intensities > 0 for a Kalman filter, got {v.tolist()}")
    check_observable(A, C)
    W, V = noise_covariances(B, process_intensity, measurement_intensity)
    ratio = f"{min(measurement_intensity):.3g} rad^2 s against torque noise {max(process_intensity):.3g} N^2 m^2 s"
    expected = (f"expected intensities whose filter poles span less than {MAX_FILTER_POLE_SPAN:.0e} (noise "
                "intensities within a few decades of the defaults' ratio)")
    try:
        with np.errstate(all="ignore"):
            L = np.asarray(SteadyStateKalmanFilter(A, C, W, V))
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        raise DesignError(f"noise.measurement_intensity: no steady-state Kalman filter for {ratio} (Drake: "
                          f"{' '.join(str(exc).split())[:120]}); {expected}") from None
    with np.errstate(all="ignore"):
        poles = np.linalg.eigvals(A - L @ C) if np.all(np.isfinite(L)) else np.array([np.nan])
    fastest = float(np.max(np.abs(poles))) if np.all(np.isfinite(poles)) else np.inf
    slowest = -float(np.max(poles.real)) if np.all(np.isfinite(poles)) else -np.inf
    # a gain of 0 (or one whose error decays 1e-9 times slower than its fastest pole) is the Riccati solve
    # losing the intensities to rounding, not a filter: refuse it rather than report it
    if not np.isfinite(fastest) or not slowest > fastest / MAX_FILTER_POLE_SPAN:
        raise DesignError(f"noise.measurement_intensity: {ratio} gives a Kalman gain that is not a result (max |L| "
                          f"{float(np.max(np.abs(L))) if np.all(np.isfinite(L)) else float('nan'):.3g}, slowest "
                          f"error pole Re = {-slowest:.3g}, fastest |pole| {fastest:.3g}); {expected}")
    return L
