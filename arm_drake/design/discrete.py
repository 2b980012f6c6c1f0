"""The controller on a processor: the zero-order-hold model and gains designed on it.

A controller that samples every T seconds and holds its torque sees the plant
``x[k+1] = Ad x[k] + Bd u[k]`` with ``Ad = exp(A T)``, ``Bd = int_0^T exp(A s) ds B``
(scipy's ``cont2discrete``, zero-order hold). Its gain is either the
continuous design's (emulation) or one designed on (Ad, Bd): the continuous
poles mapped by ``z = exp(s T)`` (placement), or Drake's
``DiscreteTimeLinearQuadraticRegulator`` with the design's weights.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..boundary import positive, state_space
from ..errors import DesignError
from .placement import place_gain


def zoh_model(A, B, T: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the zero-order-hold discretization with period ``T`` [s]."""
    from scipy.signal import cont2discrete  # lazy: scipy.signal, only for sampled controllers

    A, B = state_space(A, B, where="zoh_model")
    T = positive(T, "zoh_model(T)", "a sample period [s]")
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1]))), T, method="zoh")
    return np.asarray(Ad), np.asarray(Bd)


def discrete_prescaler(Ad, Bd, C, K) -> np.ndarray:
    """G with unit DC gain of the sampled loop: inv(C (I - Ad + Bd K)^-1 Bd)."""
    n = Ad.shape[0]
    dc = np.asarray(C) @ np.linalg.solve(np.eye(n) - Ad + Bd @ K, Bd)
    if 1.0 / np.linalg.cond(dc) < 1e-12:
        raise DesignError("implementation.gain: the sampled loop's DC gain is singular; no prescaler exists")
    return np.linalg.inv(dc)


def discrete_placement_gain(model, design, T: float) -> np.ndarray:
    """K on the zero-order-hold model placing the design's continuous loop poles mapped by z = exp(s T)."""
    Ad, Bd = zoh_model(model.A, model.B, T)
    z = np.exp(np.asarray(design.loop_poles(model.A, model.B), dtype=complex) * T)
    return place_gain(Ad, Bd, z, allow_unstable=True, what="implementation.gain: mapped poles")


def discrete_lqr_gain(model, Q, R, T: float) -> np.ndarray:
    """K of Drake's ``DiscreteTimeLinearQuadraticRegulator`` on the zero-order-hold model, weights Q and R."""
    from pydrake.systems.controllers import DiscreteTimeLinearQuadraticRegulator

    Ad, Bd = zoh_model(model.A, model.B, T)
    K, _ = DiscreteTimeLinearQuadraticRegulator(Ad, Bd, np.asarray(Q, dtype=float), np.asarray(R, dtype=float))
    return np.asarray(K)


def discrete_design(model, design, *, T: float, gain: str, discrete_gain=None):
    """The design a sampled controller runs: ``design`` itself (``emulation``), or K from
    ``discrete_gain(model, design, T)`` (``discrete``; default :func:`discrete_placement_gain`) with the
    prescaler of the sampled loop.

    Returns
    -------
    StateFeedbackDesign
        With ``poles`` the discrete loop's eigenvalues (z) for ``discrete``, the continuous ones otherwise.
    """
    positive(T, "discrete_design(T)", "a sample period [s]")
    if gain == "emulation":
        return design
    if gain != "discrete":
        raise DesignError(f"implementation.gain: expected emulation or discrete, got {gain!r}")
    Ad, Bd = zoh_model(model.A, model.B, T)
    K = (discrete_gain or discrete_placement_gain)(model, design, T)
    G = discrete_prescaler(Ad, Bd, model.C, K)
    return dataclasses.replace(design, K=K, G=G, poles=np.linalg.eigvals(Ad - Bd @ K))


def discrete_observer_gain(model, poles, T: float) -> np.ndarray:
    """Ld with eig(Ad - Ld C) = exp(poles T): a predictor observer on the sampled angles."""
    T = positive(T, "discrete_observer_gain(T)", "a sample period [s]")
    Ad, _ = zoh_model(model.A, model.B, T)
    z = np.exp(np.asarray(poles, dtype=complex) * T)
    return place_gain(Ad.T, np.asarray(model.C, dtype=float).T, z, allow_unstable=True,
                      what="implementation.velocity_source observer poles").T


__all__ = ["discrete_design", "discrete_lqr_gain", "discrete_observer_gain", "discrete_placement_gain",
           "discrete_prescaler", "zoh_model"]
