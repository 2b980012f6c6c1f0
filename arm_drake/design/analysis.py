"""Structural analysis of a linear model: controllability, observability, stability.

Ranks come from the singular values with a stated relative tolerance (the
report's MATLAB ``rank`` does the same with a default tolerance).  Stability is
classified with a stated tolerance on the real parts and, for eigenvalues on
the imaginary axis, a check of the Jordan structure: a repeated imaginary-axis
eigenvalue whose geometric multiplicity is below its algebraic one (a Jordan
block) grows like t and is unstable (report erratum E4, docs/report-errata.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..boundary import state_matrix, state_space
from ..errors import DesignError, one_line

#: Relative tolerance of the numerical rank: sigma > RANK_RTOL * sigma_max.
RANK_RTOL = 1e-9
#: An eigenvalue with |Re| <= STABILITY_TOL * max(1, ||A||) counts as on the axis.
STABILITY_TOL = 1e-8

ASYMPTOTICALLY_STABLE = "asymptotically stable"
MARGINALLY_STABLE = "marginally stable"
UNSTABLE = "unstable"


def numerical_rank(M: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Rank of ``M``: the number of singular values above ``rtol * sigma_max``."""
    s = np.linalg.svd(np.asarray(M, dtype=float), compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0
    return int(np.sum(s > rtol * s[0]))


def controllability_matrix(A, B) -> np.ndarray:
    """P = [B, AB, ..., A^(n-1) B] (Eq16).

    Four lines of numpy rather than python-control's ``ctrb``: the search checks
    controllability and must not pay python-control's 1.5-3 s import
    (``tests/design/test_placement.py`` checks both agree with ``ctrb``).
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    blocks = [B]
    for _ in range(A.shape[0] - 1):
        blocks.append(A @ blocks[-1])
    return np.hstack(blocks)


#: Relative tolerance of the PBH rank test (smallest singular value of [A - lambda I, B] against its scale).
PBH_RTOL = 1e-9


def _balanced(A, B):
    """(T^-1 A T, T^-1 B) with T diagonal balancing A, and B scaled to A's norm: the same controllability,
    with entries of comparable size whatever the units (a gravity of 1e6, a gear ratio of 1e4)."""
    from scipy.linalg import matrix_balance  # lazy: scipy.linalg, only where controllability is tested

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    Ab, (scale, _) = matrix_balance(A, permute=False, separate=True)
    Bb = B / scale[:, None]
    a, b = np.linalg.norm(Ab, 2), np.linalg.norm(Bb, 2)
    if b > 0 and a > 0:
        Bb = Bb * (a / b)
    return Ab, Bb


def uncontrollable_modes(A, B, rtol: float = PBH_RTOL) -> tuple[list, int]:
    """The eigenvalues of A that (A, B) cannot move, by the PBH test on the balanced pair, and its rank.

    A mode lambda is uncontrollable when the smallest singular value of
    ``[A - lambda I, B]`` is below ``rtol`` times the pair's norm, after a
    diagonal balancing of A and a scaling of B to A's norm (neither changes
    controllability).  The test is scale-aware: a fully actuated arm is
    controllable at a gravity of 1e6 as at 9.81, where the rank of
    ``[B AB ...]`` in raw units loses the small blocks to rounding.

    Returns
    -------
    modes : list of complex
        Uncontrollable eigenvalues (empty for a controllable pair).
    rank : int
        The rank of the balanced controllability matrix (n when controllable).
    """
    Ab, Bb = _balanced(A, B)
    n = Ab.shape[0]
    if not (np.all(np.isfinite(Ab)) and np.all(np.isfinite(Bb))):
        return [complex("nan")], 0
    scale = max(np.linalg.norm(np.hstack([Ab, Bb]), 2), np.finfo(float).tiny)
    modes = []
    for lam in np.linalg.eigvals(Ab):
        s = np.linalg.svd(np.hstack([Ab - lam * np.eye(n), Bb]), compute_uv=False)
        if s[-1] <= rtol * scale:
            modes.append(complex(lam))
    rank = n if not modes else min(n - 1, numerical_rank(controllability_matrix(Ab / scale, Bb / scale)))
    return modes, rank


def format_mode(lam: complex) -> str:
    """An eigenvalue for a message: ``-4`` for a real one, ``-0.5+3j`` otherwise."""
    lam = complex(lam)
    return f"{lam.real:.4g}" if lam.imag == 0 else f"{lam.real:.4g}{lam.imag:+.4g}j"


def observability_matrix(A, C) -> np.ndarray:
    """Q = [C; CA; ...; C A^(n-1)] (Eq17): the transpose of the dual's controllability matrix."""
    return controllability_matrix(np.asarray(A, dtype=float).T, np.asarray(C, dtype=float).T).T


def sorted_eigenvalues(A) -> np.ndarray:
    """Eigenvalues sorted by (real, imaginary) part, for stable comparisons."""
    ev = np.linalg.eigvals(np.asarray(A, dtype=float))
    # Round the sort key only, so rounding noise in real parts does not shuffle
    # conjugate pairs; the values themselves are returned unrounded.
    return ev[np.lexsort((np.round(ev.imag, 9), np.round(ev.real, 9)))]


def sort_poles(p) -> np.ndarray:
    """A set of complex numbers sorted as :func:`sorted_eigenvalues` sorts eigenvalues."""
    p = np.asarray(p, dtype=complex).ravel()
    return p[np.lexsort((np.round(p.imag, 9), np.round(p.real, 9)))]


@dataclass(frozen=True)
class StabilityResult:
    """Stability class with the evidence behind it.

    Attributes
    ----------
    classification : str
        ``asymptotically stable``, ``marginally stable`` or ``unstable``.
    reason : str
        Why, in words.
    tolerance : float
        Absolute tolerance used on real parts.
    """

    classification: str
    reason: str
    tolerance: float


def classify_stability(A, tol: float = STABILITY_TOL) -> StabilityResult:
    """Classify the stability of xdot = A x.

    Parameters
    ----------
    A : array_like, shape (n, n)
    tol : float
        Relative tolerance; an eigenvalue with ``|Re| <= tol * max(1, ||A||_2)``
        is taken as on the imaginary axis.

    Returns
    -------
    StabilityResult
    """
    A = state_matrix(A, where="classify_stability")
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)))
    atol = tol * scale
    ev = np.linalg.eigvals(A)
    if np.any(ev.real > atol):
        worst = ev[np.argmax(ev.real)]
        return StabilityResult(UNSTABLE, f"eigenvalue {worst:.6g} has real part > {atol:.2g}", atol)
    on_axis = ev[np.abs(ev.real) <= atol]
    if on_axis.size == 0:
        return StabilityResult(ASYMPTOTICALLY_STABLE, f"all real parts < -{atol:.2g}", atol)
    # Group imaginary-axis eigenvalues that coincide within a cluster tolerance
    # (repeated eigenvalues split by rounding into a ring of radius ~ sqrt(eps)).
    cluster_tol = max(1e-6 * scale, np.sqrt(np.finfo(float).eps) * scale)
    remaining = list(on_axis)
    while remaining:
        lam = remaining.pop(0)
        group = [lam] + [mu for mu in remaining if abs(mu - lam) <= cluster_tol]
        remaining = [mu for mu in remaining if abs(mu - lam) > cluster_tol]
        alg = len(group)
        if alg == 1:
            continue
        centre = complex(0.0, float(np.mean([g.imag for g in group])))
        s = np.linalg.svd(A - centre * np.eye(n), compute_uv=False)
        geo = int(np.sum(s <= cluster_tol))
        if geo < alg:
            return StabilityResult(
                UNSTABLE,
                f"eigenvalue {centre:.6g} on the imaginary axis has algebraic multiplicity {alg} "
                f"but geometric multiplicity {geo} (a Jordan block: grows like t)",
                atol,
            )
    return StabilityResult(
        MARGINALLY_STABLE,
        f"{on_axis.size} eigenvalue(s) on the imaginary axis (|Re| <= {atol:.2g}), all semisimple",
        atol,
    )


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """Results of :func:`analyze`."""

    eigenvalues: np.ndarray
    controllability: np.ndarray
    observability: np.ndarray
    controllability_rank: int
    observability_rank: int
    stability: StabilityResult
    rank_rtol: float = RANK_RTOL


def analyze(A, B, C, rank_rtol: float = RANK_RTOL, *, stability_tol: float = STABILITY_TOL) -> Analysis:
    """Controllability and observability (matrices and ranks), eigenvalues, stability.

    Raises
    ------
    DesignError
        When the model's magnitudes overflow the analysis (its Krylov matrices
        [B AB ... A^5 B] leave double precision): no rank would mean anything.
    """
    A, B, C = state_space(A, B, C, where="analyze")
    try:
        with np.errstate(over="raise", invalid="raise"):
            P = controllability_matrix(A, B)
            Q = observability_matrix(A, C)
            return Analysis(eigenvalues=sorted_eigenvalues(A), controllability=P, observability=Q,
                            controllability_rank=numerical_rank(P, rank_rtol),
                            observability_rank=numerical_rank(Q, rank_rtol),
                            stability=classify_stability(A, stability_tol), rank_rtol=rank_rtol)
    except (ArithmeticError, np.linalg.LinAlgError) as exc:
        raise DesignError(
            f"model: controllability and observability cannot be computed ({one_line(exc)}); expected a linear "
            f"model with magnitudes double precision can hold (largest |A| = {np.max(np.abs(A)):.3g})"
        ) from None
