"""Pole placement: the report's pole pattern, state feedback K and prescaler G.

Pole placement is not unique for a multi-input system (report erratum E6, docs/report-errata.md):
MATLAB's ``place`` uses Kautsky-Nichols-Van Dooren, python-control's
``place`` calls scipy's ``place_poles`` with the robust Tits-Yang method.  The
same poles give a different K, hence different cross-coupling responses, so
every result records :data:`PLACEMENT` beside it.  :func:`place_gain` calls
scipy's ``place_poles`` as python-control's ``place`` does (a test holds the two
equal), without importing python-control and its plotting.

All checks run before any numerics: a bad pole set or model gets a
:class:`~arm_drake.errors.DesignError` naming what is wrong.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..boundary import state_space
from ..errors import DesignError
from .analysis import format_mode, numerical_rank, uncontrollable_modes

#: The placement algorithm behind every K and L of this package.
PLACEMENT = "scipy.signal.place_poles, method 'YT' (Tits-Yang), as python-control's place"
#: Reciprocal condition number below which a DC gain counts as singular.
DC_GAIN_RCOND = 1e-10
#: A closed-loop pole this close to the origin [rad/s] counts as a pole at 0 (an ill-conditioned A otherwise).
ZERO_POLE_RAD_S = 1e-8
#: A real open-loop mode pair gets the poles -alpha and -REAL_MODE_FACTOR alpha (see report_poles).
REAL_MODE_FACTOR = 1.5
#: Poles closer than this are one repeated pole (for the multiplicity check).
POLE_MERGE_TOL = 1e-9


def pole_imaginary_parts(A, tol: float = 1e-9) -> np.ndarray:
    """Imaginary parts of the report's pole pattern, from the open-loop eigenvalues.

    One value per conjugate pair, largest first: for Eq15 (2.7000, 0.8395, 0.6045).
    A real eigenvalue pair (e.g. a repeated zero) contributes 0.
    """
    ev = np.linalg.eigvals(np.asarray(A, dtype=float))
    w = np.sort(np.abs(ev.imag))[::-1]
    w[w < tol] = 0.0
    return w[::2].copy()


def report_poles(alpha: Sequence[float], imag: Sequence[float]) -> np.ndarray:
    """The report's pattern (Eq19): ``-alpha_k +- j imag_k``, k = 1..3.

    A mode whose open-loop pair is real (``imag_k = 0``, e.g. the fourfold zero
    eigenvalue at the gravity-compensated equilibrium) gets the real poles
    ``-alpha_k`` and ``-1.5 alpha_k`` (:data:`REAL_MODE_FACTOR`): the mode keeps
    ``alpha_k`` as its slowest decay rate, as a complex pair keeps it as its
    real part, and its two poles never coincide.  (Taking ``-alpha_k`` twice
    would repeat a pole up to four times where two real modes share an alpha,
    more than the 3 inputs can place.)  With real modes a pole can still appear
    twice (alpha_2 = alpha_3, or alpha_3 = 1.5 alpha_2), which 3 inputs place.
    The factor is moderate on purpose: 2 made the observer (at 5x) fast enough
    to multiply the integrator's steps on the nonlinear arm for no gain in the
    pattern.
    """
    alpha = np.asarray(alpha, dtype=float)
    imag = np.asarray(imag, dtype=float)
    if alpha.shape != imag.shape:
        raise DesignError(f"alpha: expected {imag.size} values (one per mode), got {alpha.size}")
    return pattern_poles(alpha[None, :], imag)[0]


def pattern_poles(alphas, imag) -> np.ndarray:
    """:func:`report_poles` for many alpha rows at once: (N, 3) -> (N, 6) complex."""
    alphas = np.asarray(alphas, dtype=float)
    imag = np.asarray(imag, dtype=float)[None, :]
    real = imag == 0
    first = np.where(real, -alphas, -alphas + 1j * imag)
    second = np.where(real, -REAL_MODE_FACTOR * alphas, -alphas - 1j * imag)
    return np.stack([first, second], axis=2).reshape(alphas.shape[0], -1)


def check_poles(poles, n_states: int, n_inputs: int, allow_unstable: bool = False, *, what: str = "poles") -> np.ndarray:
    """Validate a pole set for placement.

    Raises
    ------
    DesignError
        Wrong count, non-finite values, a non-conjugate set, a pole with
        real part >= 0 (unless ``allow_unstable``: a pole on the imaginary axis
        never settles either), or a pole repeated more often than there are inputs.
    """
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size != n_states:
        raise DesignError(f"{what}: expected {n_states} poles (one per state), got {p.size}")
    if not np.all(np.isfinite(p)):
        raise DesignError(f"{what}: expected finite poles, got {p.tolist()}")
    if not np.allclose(np.sort_complex(p), np.sort_complex(p.conj()), atol=1e-12):
        raise DesignError(f"{what}: complex poles must come in conjugate pairs, got {p.tolist()}")
    if not allow_unstable and np.any(p.real >= 0):
        bad = p[p.real >= 0][0]
        raise DesignError(
            f"{what}: pole {bad:.6g} has real part >= 0; expected Re < 0 "
            "(allow_unstable: true places it anyway)"
        )
    for z in p:
        mult = int(np.sum(np.abs(p - z) <= POLE_MERGE_TOL * max(1.0, abs(z))))
        if mult > n_inputs:
            raise DesignError(
                f"{what}: pole {z:.6g} is repeated {mult} times; expected at most {n_inputs} "
                f"(the number of inputs) for placement"
            )
    return p


def check_controllable(A, B, what: str = "model: (A, B)") -> None:
    """Raise DesignError when (A, B) is not controllable (the scale-aware PBH test, :func:`uncontrollable_modes`)."""
    n = np.asarray(A).shape[0]
    modes, r = uncontrollable_modes(A, B)
    if modes:
        raise DesignError(f"{what} is not controllable (controllability rank {r} of {n}, uncontrollable mode "
                          f"{format_mode(modes[0])}); poles cannot be placed")


#: Relative tolerance of the placed-poles check after a non-converged Tits-Yang iteration.
PLACED_RTOL = 1e-6


def place_gain(A, B, poles, allow_unstable: bool = False, *, what: str = "poles") -> np.ndarray:
    """K with eig(A - B K) = poles (scipy's ``place_poles``, Tits-Yang: python-control's ``place``).

    Raises
    ------
    DesignError
        See :func:`check_poles` and :func:`check_controllable`.
    """
    from scipy.signal import place_poles  # lazy: scipy.signal is slow to import, only where a gain is placed

    A, B = state_space(A, B, where="place_gain")
    check_controllable(A, B)  # first: an uncontrollable model is the diagnosis, not the pole set
    p = check_poles(poles, A.shape[0], numerical_rank(B), allow_unstable, what=what)
    import warnings

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            K = np.asarray(place_poles(A, B, p, method="YT").gain_matrix)
    except ValueError as exc:  # scipy's own refusal, reworded with the field name
        raise DesignError(f"{what}: placement failed ({exc})") from None
    for w in caught:
        if "Convergence was not reached" in str(w.message):
            # YT's robustness iteration stopped early (the augmented system of integral action): that is about
            # conditioning, not placement; what matters is checked here instead of printing scipy's warning
            got = np.sort_complex(np.linalg.eigvals(A - B @ K))
            scale = max(1.0, float(np.max(np.abs(p))))
            if np.max(np.abs(got - np.sort_complex(p))) > PLACED_RTOL * scale:
                raise DesignError(f"{what}: placement did not converge and the poles are not placed "
                                  f"(eig(A - BK) = {np.round(got, 6).tolist()})")
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return K


def dc_gain(A, B, C, D=None) -> np.ndarray:
    """Steady-state gain ``D - C A^-1 B`` of a stable system.

    Raises
    ------
    DesignError
        If A is singular (a pole at the origin) or the gain is singular.
    """
    A = np.asarray(A, dtype=float)
    if not np.all(np.isfinite(A)):
        raise DesignError("closed loop: A is not finite; the DC gain is undefined")
    if np.linalg.cond(A) > 1.0 / DC_GAIN_RCOND:
        ev = np.abs(np.linalg.eigvals(A))
        if ev.min() <= ZERO_POLE_RAD_S:  # a time constant of years: a pole at 0 for any arm
            raise DesignError("closed loop: A is singular (a pole at 0); the DC gain is undefined")
        raise DesignError(f"closed loop: A's condition number {np.linalg.cond(A):.1e} (poles from {ev.min():.3g} to "
                          f"{ev.max():.3g} rad/s) leaves its DC gain to rounding; expected poles within "
                          f"{1 / DC_GAIN_RCOND:.0e} of each other")
    D = np.zeros((np.asarray(C).shape[0], np.asarray(B).shape[1])) if D is None else np.asarray(D)
    return D - np.asarray(C) @ np.linalg.solve(A, np.asarray(B))


def prescaler(A_cl, B, C) -> np.ndarray:
    """G = inv(DC gain of (A_cl, B, C)) so that y tracks r in steady state.

    Raises
    ------
    DesignError
        If the DC gain is singular or not square.
    """
    A_cl, B, C = state_space(A_cl, B, C, where="prescaler")
    dc = dc_gain(A_cl, B, C)
    if dc.shape[0] != dc.shape[1]:
        raise DesignError(f"closed loop: DC gain is {dc.shape[0]}x{dc.shape[1]}; a prescaler needs a square one")
    if dc.size == 0 or 1.0 / np.linalg.cond(dc) < DC_GAIN_RCOND:
        raise DesignError(
            f"closed loop: DC gain is singular (reciprocal condition {1.0 / np.linalg.cond(dc):.2g}); "
            "no prescaler G = inv(dcgain) exists"
        )
    return np.linalg.inv(dc)


@dataclass(frozen=True, kw_only=True)
class StateFeedbackDesign:
    """u = -K x + G r with poles ``poles`` (deviation coordinates about x0, u0).

    Attributes
    ----------
    K : ndarray (3, 6)
    G : ndarray (3, 3)
    poles : ndarray of complex
        The closed loop's poles as designed.
    alpha : tuple of float or None
        The report's alphas, when the poles follow its pattern.
    placement : str
        The algorithm (report erratum E6).
    Ki : ndarray (3, 3) or None
        Gain on the tracking-error integrator (integral action), else None.
    kind : str or None
        The registered controller kind that made it (``arm_drake.systems.kinds``),
        which also builds its controller; None for a design made by hand (a
        plain ``u = u0 + G r - K (x - x0)``).
    """

    K: np.ndarray
    G: np.ndarray
    poles: np.ndarray
    alpha: tuple | None = None
    placement: str = PLACEMENT
    Ki: np.ndarray | None = None
    kind: str | None = None

    def closed_loop(self, A, B):
        """(A - B K, B G): the reference-to-state closed loop."""
        return np.asarray(A) - np.asarray(B) @ self.K, np.asarray(B) @ self.G

    def loop_poles(self, A, B) -> np.ndarray:
        """Poles of the loop on the model (A, B): eig(A - B K)."""
        return np.linalg.eigvals(np.asarray(A, dtype=float) - np.asarray(B, dtype=float) @ self.K)

    def estimate_poles(self, A, B) -> np.ndarray:
        """The poles on x that a Luenberger observer scales by its factor: eig(A - B K)."""
        return self.loop_poles(A, B)


def design_state_feedback(A, B, C, poles, *, allow_unstable: bool = False, alpha=None) -> StateFeedbackDesign:
    """Place K and compute G = inv(dcgain(A - BK, B, C)).

    Parameters
    ----------
    A, B, C : array_like
    poles : array_like of complex
    allow_unstable : bool
        Allow poles with positive real part (no prescaler then if unstable).
    alpha : sequence of float, optional
        Recorded for provenance.
    """
    A, B, C = state_space(A, B, C, where="design_state_feedback")
    K = place_gain(A, B, poles, allow_unstable, what="poles")
    G = prescaler(np.asarray(A) - np.asarray(B) @ K, B, C)
    return StateFeedbackDesign(K=K, G=G, poles=np.asarray(poles, dtype=complex),
                               alpha=None if alpha is None else tuple(float(a) for a in alpha))


