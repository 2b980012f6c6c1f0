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



