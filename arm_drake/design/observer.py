"""The report's observer: a Luenberger gain L by pole placement on the dual system."""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .analysis import format_mode, uncontrollable_modes
from .placement import place_gain


def check_observable(A, C) -> None:
    n = np.asarray(A).shape[0]
    modes, r = uncontrollable_modes(np.asarray(A, dtype=float).T, np.asarray(C, dtype=float).T)  # the dual pair
    if modes:
        raise DesignError(f"model: (A, C) is not observable (observability rank {r} of {n}, unobservable mode "
                          f"{format_mode(modes[0])}); no observer can be placed")


def design_observer(A, C, poles, allow_unstable: bool = False) -> np.ndarray:
    """L = place(A^T, C^T, poles)^T: eig(A - L C) = poles.

    Raises
    ------
    DesignError
        If (A, C) is unobservable or the poles cannot be placed.
    """
    A = np.asarray(A, dtype=float)
    C = np.asarray(C, dtype=float)
    check_observable(A, C)
    return place_gain(A.T, C.T, poles, allow_unstable, what="observer poles").T





def augmented_disturbance_model(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_a, B_a, C_a) of ``x' = A x + B (u + d)``, ``d' = 0``, ``y = C x``: the state [x; d] of an
    observer of a lumped input disturbance d (as many as the inputs)."""
    A, B, C = (np.asarray(v, dtype=float) for v in (A, B, C))
    n, m = B.shape
    A_a = np.block([[A, B], [np.zeros((m, n)), np.zeros((m, m))]])
    B_a = np.vstack([B, np.zeros((m, m))])
    C_a = np.hstack([C, np.zeros((C.shape[0], m))])
    return A_a, B_a, C_a


def disturbance_observer_gain(A, B, C, *, state_poles, disturbance_poles) -> np.ndarray:
    """L_a (n + m, p) placing eig(A_a - L_a C_a) at ``state_poles`` and ``disturbance_poles``
    (:func:`augmented_disturbance_model`).

    Raises
    ------
    DesignError
        If [x; d] is not observable from y (an input that y cannot tell from a state) or the poles cannot be
        placed.
    """
    A_a, _, C_a = augmented_disturbance_model(A, B, C)
    poles = np.concatenate([np.asarray(state_poles, dtype=complex), np.asarray(disturbance_poles, dtype=complex)])
    return design_observer(A_a, C_a, poles)
