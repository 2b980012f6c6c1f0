"""LQR state feedback through Drake's ``LinearQuadraticRegulator``.

The report defines the weights Q = I and R = 0.1 I and never uses them; here
they give a K that is compared with pole placement, with the same prescaler.
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .placement import StateFeedbackDesign, check_controllable, prescaler

#: Tolerance of the symmetry and definiteness checks, relative to the largest entry.
WEIGHT_RTOL = 1e-12


def check_weights(Q, R, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Q (n x n) symmetric positive semi-definite, R (m x m) symmetric positive definite.

    Raises
    ------
    DesignError
        Naming ``Q`` or ``R`` and what was expected.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    R = np.atleast_2d(np.asarray(R, dtype=float))
    for name, M, k in (("Q", Q, n), ("R", R, m)):
        if M.shape != (k, k):
            raise DesignError(f"{name}: expected a {k}x{k} matrix, got shape {M.shape}")
        if not np.all(np.isfinite(M)):
            raise DesignError(f"{name}: expected finite weights")
        scale = max(1.0, float(np.max(np.abs(M))))
        if np.max(np.abs(M - M.T)) > WEIGHT_RTOL * scale:
            raise DesignError(f"{name}: expected a symmetric matrix")
    if np.min(np.linalg.eigvalsh(Q)) < -WEIGHT_RTOL * max(1.0, float(np.max(np.abs(Q)))):
        raise DesignError(f"Q: expected a positive semi-definite matrix, smallest eigenvalue {np.min(np.linalg.eigvalsh(Q)):.3g}")
    if np.min(np.linalg.eigvalsh(R)) <= 0:
        raise DesignError(f"R: expected a positive definite matrix, smallest eigenvalue {np.min(np.linalg.eigvalsh(R)):.3g}")
    return Q, R


def lqr_gain(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """K and the Riccati solution S of the infinite-horizon LQR (Drake).

    Raises
    ------
    DesignError
        Bad weights, an uncontrollable model, or Drake's refusal (e.g. (Q, A)
        with an unobservable mode on the imaginary axis).
    """
    from pydrake.systems.controllers import LinearQuadraticRegulator

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    Q, R = check_weights(Q, R, A.shape[0], B.shape[1])
    check_controllable(A, B)
    try:
        K, S = LinearQuadraticRegulator(A, B, Q, R)  # the matrix overload returns (K, S)
    except RuntimeError as exc:
        raise DesignError(f"Q, R: Drake's LinearQuadraticRegulator failed ({exc})") from None
    return np.asarray(K), np.asarray(S)


def design_lqr(A, B, C, *, Q, R) -> StateFeedbackDesign:
    """LQR K and the prescaler G = inv(dcgain(A - BK, B, C)); poles are those of A - BK."""
    K, _ = lqr_gain(A, B, Q, R)
    Acl = np.asarray(A) - np.asarray(B) @ K
    G = prescaler(Acl, B, C)
    return StateFeedbackDesign(K=K, G=G, poles=np.linalg.eigvals(Acl), placement="Drake LinearQuadraticRegulator")


def riccati_residual(A, B, Q, R) -> float:
    """max |A'S + SA - S B R^-1 B' S + Q| of the Riccati solution S Drake returns (a check of the solve)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    Q, R = np.asarray(Q, dtype=float), np.asarray(R, dtype=float)
    _, S = lqr_gain(A, B, Q, R)
    return float(np.max(np.abs(A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T @ S) + Q)))
