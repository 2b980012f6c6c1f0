"""LQR state feedback (Drake's ``LinearQuadraticRegulator``) with the report's prescaler."""

import numpy as np

from ...config import Lqr
from ...design.discrete import discrete_lqr_gain
from ...design.lqr import design_lqr, riccati_residual
from .registry import ControllerKind


def design(model, spec: Lqr):
    """K of the LQR with diagonal weights ``spec.Q``, ``spec.R`` and G = inv(dcgain)."""
    return design_lqr(model.A, model.B, model.C, Q=np.diag(spec.Q), R=np.diag(spec.R))


def entries(model, spec: Lqr, sf) -> dict:
    """The weights and the Riccati equation's residual (a check of Drake's solve)."""
    Q, R = np.diag(spec.Q), np.diag(spec.R)
    return {"Q": Q, "R": R, "riccati_residual": riccati_residual(model.A, model.B, Q, R)}


def discrete_gain(model, spec: Lqr, sf, T):
    """Drake's discrete LQR of the same weights on the zero-order-hold model."""
    return discrete_lqr_gain(model, np.diag(spec.Q), np.diag(spec.R), T)


KIND = ControllerKind(name="lqr", schema=Lqr, design=design, entries=entries, discrete_gain=discrete_gain)
