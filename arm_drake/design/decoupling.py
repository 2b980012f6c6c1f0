"""Decoupling state feedback: the report's poles, one pair per joint, no cross-coupling.

For x = [q; qdot] the linear model has A = [[0, I], [A21, A22]] and
B = [[0], [B2]] with B2 invertible (the arm is fully actuated). With
``K = B2^-1 [A21 + P, A22 - S]``, where ``P = diag(p1 p2)`` and
``S = diag(p1 + p2)`` for joint k's pole pair (p1, p2), the closed loop is
``qdd_k = S_k qd_k - P_k q_k + (B2 G r)_k`` for each joint alone, and the
prescaler G = inv(dcgain) = B2^-1 P makes B2 G diagonal: every off-diagonal
step response is identically zero.  Written by hand: no library offers a
decoupling pole placement; it is three lines of algebra.
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .placement import StateFeedbackDesign, check_poles, pattern_poles, prescaler

#: Reciprocal condition number below which the input block B2 counts as singular.
B2_RCOND = 1e-10


def _check_form(A, B):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    if n != 2 * m or A.shape != (n, n):
        raise DesignError(f"model: decoupling needs x = [q; qdot] with as many inputs as joints; got A {A.shape}, "
                          f"B {B.shape}")
    if not (np.allclose(A[:m, :m], 0) and np.allclose(A[:m, m:], np.eye(m)) and np.allclose(B[:m], 0)):
        raise DesignError("model: decoupling needs A = [[0, I], [A21, A22]] and B = [[0], [B2]]")
    B2 = B[m:]
    if 1.0 / np.linalg.cond(B2) < B2_RCOND:
        raise DesignError("model: the input block B2 is singular: the arm is not fully actuated, no decoupling exists")
    return A, B2, m


def decoupling_gains(A, B, alphas, imag) -> np.ndarray:
    """K (N, m, n) for a batch of the report's pole patterns (the search's rows), pair k on joint k.

    Each joint's pair (p1, p2) enters only through p1 p2 and p1 + p2 (see the
    module docstring), so the batch is one solve; the pattern is
    :func:`~arm_drake.design.placement.pattern_poles` (a real open-loop mode
    pair included).
    """

    A, B2, m = _check_form(A, B)
    pairs = pattern_poles(alphas, imag).reshape(-1, m, 2)
    prod = (pairs[:, :, 0] * pairs[:, :, 1]).real
    total = (pairs[:, :, 0] + pairs[:, :, 1]).real
    eye = np.eye(m)
    rhs = np.concatenate([A[m:, :m][None] + prod[:, :, None] * eye, A[m:, m:][None] - total[:, :, None] * eye], axis=2)
    return np.linalg.solve(np.broadcast_to(B2, (pairs.shape[0], m, m)), rhs)


def decoupling_gain(A, B, poles) -> np.ndarray:
    """K placing ``poles`` (one pair per joint, in joint order) with no cross-coupling.

    Parameters
    ----------
    A : (2m, 2m), B : (2m, m)
        A linear model in x = [q; qdot]: A's upper blocks [0, I], B's upper block 0.
    poles : (2m,) complex
        Pair k = ``poles[2k], poles[2k + 1]`` goes to joint k (conjugate or both real).

    Raises
    ------
    DesignError
        When the model is not of that form, B2 is singular, or the poles are not pairs.
    """
    A, B2, m = _check_form(A, B)
    p = check_poles(poles, 2 * m, m)
    pairs = p.reshape(m, 2)
    if not np.all(np.isclose(pairs[:, 0], pairs[:, 1].conj()) | ((pairs.imag == 0).all(axis=1))):
        raise DesignError(f"poles: decoupling takes one conjugate or real pair per joint, got {p.tolist()}")
    P = np.diag((pairs[:, 0] * pairs[:, 1]).real)
    S = np.diag((pairs[:, 0] + pairs[:, 1]).real)
    return np.linalg.solve(B2, np.hstack([A[m:, :m] + P, A[m:, m:] - S]))


def design_decoupling(A, B, C, poles, *, alpha=None) -> StateFeedbackDesign:
    """Decoupling K and the prescaler G = inv(dcgain(A - BK, B, C))."""
    K = decoupling_gain(A, B, poles)
    G = prescaler(np.asarray(A) - np.asarray(B) @ K, B, C)
    return StateFeedbackDesign(K=K, G=G, poles=np.asarray(poles, dtype=complex),
                               alpha=None if alpha is None else tuple(float(a) for a in alpha),
                               placement="decoupling: each pole pair on its own joint (closed form)")
