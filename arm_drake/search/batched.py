"""The alpha search, vectorized over pole sets: the same algorithm and results, much faster (``benchmarks/search.py``).

Two pieces, each batched over a block of combinations with numpy:

1. :func:`place_yt_batch` is scipy's ``place_poles(method="YT")`` (Tits-Yang,
   as called by python-control's ``place``) for pole sets made only of
   complex-conjugate pairs, step for step: the same QR of B, the same kernel
   bases and initial transfer matrix, the same update order, the same
   convergence test (rtol 1e-3, at most 30 sweeps, per combination).  Two
   algebraic shortcuts replace per-update factorizations and change nothing but
   rounding: the orthogonal complement of the other columns of the transfer
   matrix is spanned by two rows of its inverse (scipy takes it from a full
   QR), and the 3x3 Hermitian matrix whose leading eigenvectors YT needs,
   ``M = a a^H - b b^H``, has them in span(a, b), so a closed-form 2x2
   eigenproblem replaces ``eig``.  It is written by hand because no library
   offers a batched robust pole placement.

2. :func:`exact_metrics_batch`: the closed-loop step response from its modal
   solution ``y(t) = yf + sum_k c_k e^{lam_k t}``, sampled on a grid only to
   bracket events; the peak is refined by Newton on y' = 0 and the last
   exit from the 2 % band by a bracketed Newton/bisection root search, so
   settling times are exact, not quantized.  The horizon comes from the
   slowest mode and is doubled until every pair's last exit lies inside it.

:func:`run_fast_search` streams blocks through a process pool (both cores),
writes the CSV as blocks arrive, in grid order, and keeps only count and score
per combination; the result does not depend on the number of workers.
"""

from __future__ import annotations

import csv
import logging
import os
import time
from contextlib import ExitStack
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from ..design.analysis import numerical_rank
from ..design.decoupling import decoupling_gains
from ..design.placement import (
    PLACEMENT,
    check_controllable,
    pattern_poles,
    place_gain,
    pole_imaginary_parts,
    prescaler,
    report_poles,
)
from ..errors import DesignError, SimulationError
from ..experiments.metrics import PAIRS, SETTLING_THRESHOLD, ZERO_RESPONSE_TOL
from ..experiments.parallel import default_executor
from ..fileio import atomic_open
from .grid import (
    CSV_HEADER,
    Evaluation,
    SearchConfig,
    SearchResult,
    finish,
    score_rows,
    skip_reason,
)
from .reference import design_for, evaluate_exact, run_search

log = logging.getLogger(__name__)
#: From this many combinations on, the search says how long it will take.
ETA_NOTE_COMBINATIONS = 100_000
#: ... once this many seconds of it have run.
ETA_NOTE_AFTER_S = 2.0
YT_RTOL = 1e-3
YT_MAXITER = 30
EPS_SQRT = np.sqrt(np.spacing(1.0))
BLOCK = 1024
GRID_POINTS = 80
HORIZON_FACTOR = 12.0
#: Condition number of the initial transfer matrix above which scipy's YT may branch differently.
INITIAL_COND_MAX = 1e13


# --- 1. batched Tits-Yang placement ---------------------------------------------
def place_yt_batch(A, B, poles_neg, return_valid: bool = False):
    """Gains K (N, m, n) with eig(A - B K) = the pole sets, as scipy's YT would give.

    Parameters
    ----------
    A : (n, n), B : (n, m) real arrays, B of full column rank m < n.
    poles_neg : (N, n/2) complex
        One pole of each conjugate pair per combination (any sign of the
        imaginary part; none may be real).

    Returns
    -------
    K : (N, m, n) ndarray
    converged : (N,) bool
        Whether the YT iteration met its tolerance (scipy warns otherwise).
    valid : (N,) bool, with ``return_valid``
        The row is inside this re-implementation's domain and its poles are
        placed: its initial transfer matrix is well conditioned (scipy branches
        otherwise), no pair is repeated, and eig(A - B K) are the asked poles.
        Invalid rows need scipy's own ``place_poles``.

    Raises
    ------
    ValueError
        When B is not of full column rank m < n, or a pole is real.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    if m >= n or numerical_rank(B) < m:
        raise ValueError(f"place_yt_batch needs B of full column rank m < n; got rank {numerical_rank(B)}, "
                         f"m = {m}, n = {n}")
    p = np.asarray(poles_neg, dtype=complex)
    p = np.where(p.imag > 0, p.conj(), p)
    if np.any(p.imag == 0):
        raise ValueError("place_yt_batch handles complex-conjugate pairs only")
    P = p.shape[1]
    if 2 * P != n:
        raise ValueError(f"expected {n // 2} pole pairs, got {P}")
    N = p.shape[0]
    # scipy's _order_complex_poles: sort the negative-imaginary ones (lexicographic)
    p = np.sort(p, axis=1)
    # A repeated pair shares one kernel: the transfer matrix is singular and the
    # row is outside this path's domain.  Compute such rows on spread poles (so
    # the batch stays solvable) and report them invalid.
    repeated = np.zeros(N, dtype=bool)
    for k in range(P):
        for k2 in range(k + 1, P):
            repeated |= np.isclose(p[:, k], p[:, k2], rtol=1e-12, atol=0)
    p_asked = p
    p = np.where(repeated[:, None], p * (1.0 + 1e-3 * np.arange(1, P + 1))[None, :], p)
    u, z = np.linalg.qr(B, mode="complete")  # LAPACK geqrf/orgqr, as scipy.linalg.qr
    u0, u1, z = u[:, :m], u[:, m:], z[:m, :]
    # kernel bases per pair: Q[:, n-m:] of the full QR of (u1^T (A - p I))^T
    ker = np.empty((N, P, n, m), dtype=complex)
    T = np.empty((N, n, n))
    AT_u1 = A.T @ u1  # (n, n-m)
    for k in range(P):
        ps = AT_u1[None, :, :] - p[:, k, None, None] * u1[None, :, :]
        Q, _ = np.linalg.qr(ps, mode="complete")
        kk = Q[:, :, n - m:]
        ker[:, k] = kk
        t0 = kk.sum(axis=2)
        t0 = t0 / np.linalg.norm(t0, axis=1, keepdims=True)
        T[:, :, 2 * k] = t0.real
        T[:, :, 2 * k + 1] = t0.imag
    # Where the initial transfer matrix is near-singular scipy's loop takes
    # other branches; such rows are reported invalid (the caller then uses
    # scipy itself), as are rows with a repeated pair (one kernel for two pairs).
    cond0 = np.linalg.cond(T)
    active = np.ones(N, dtype=bool)
    converged = np.zeros(N, dtype=bool)
    nb = 0
    while nb < YT_MAXITER and active.any():
        idx = np.nonzero(active)[0]
        Ta = T[idx]
        det_b = np.abs(np.linalg.det(Ta))
        ka = ker[idx]
        for _rep in range(5):
            for k in range(P):
                _yt_complex_update(Ta, ka[:, k], 2 * k, 2 * k + 1)
        det_a = np.maximum(EPS_SQRT, np.abs(np.linalg.det(Ta)))
        cur = np.abs((det_a - det_b) / det_a)
        stop = (cur < YT_RTOL) & (det_a > EPS_SQRT)
        T[idx] = Ta
        converged[idx[stop]] = True
        active[idx[stop]] = False
        nb += 1
    # complex transfer matrix: columns (re - j im, re + j im) for (p, conj p)
    X = np.empty((N, n, n), dtype=complex)
    poles = np.empty((N, n), dtype=complex)
    for k in range(P):
        re, im = T[:, :, 2 * k], T[:, :, 2 * k + 1]
        X[:, :, 2 * k] = re - 1j * im
        X[:, :, 2 * k + 1] = re + 1j * im
        poles[:, 2 * k] = p_asked[:, k]
        poles[:, 2 * k + 1] = p_asked[:, k].conj()
    XT = np.swapaxes(X, 1, 2)
    Mx = np.swapaxes(np.linalg.solve(XT, poles[:, :, None] * XT), 1, 2)
    Zi = np.linalg.solve(z, u0.T)  # (m, n)
    gain = Zi[None] @ (Mx - A[None])
    K = -gain.real
    if return_valid:
        return K, converged, (cond0 < INITIAL_COND_MAX) & ~repeated & placement_valid(A, B, K, poles)
    return K, converged


def placement_valid(A, B, K, poles, *, rtol: float = 1e-6) -> np.ndarray:
    """(N,) bool: eig(A - B K) equals each row's pole set (nearest-pole distance, both ways, relative)."""
    placed = np.linalg.eigvals(A[None] - B[None] @ K)
    dist = np.abs(placed[:, :, None] - poles[:, None, :])  # (N, placed, asked)
    err = np.maximum(dist.min(axis=1).max(axis=1), dist.min(axis=2).max(axis=1)) / np.max(np.abs(poles), axis=1)
    return err < rtol


def _yt_complex_update(T, K, i, j):
    """One YT section 6.2 update of columns (i, j) for all rows of the batch, in place.

    Rows i and j of T^-1 span the orthogonal complement of T's other columns
    (scipy takes that plane from a full QR; only the plane matters to YT).
    """
    N, n, _ = T.shape
    E = np.zeros((n, 2))
    E[i, 0] = E[j, 1] = 1.0
    R = np.linalg.solve(np.swapaxes(T, 1, 2), np.broadcast_to(E, (N, n, 2)))  # columns = rows i, j of T^-1
    v1, v2 = R[:, :, 0], R[:, :, 1]
    qr_ = v1 / np.linalg.norm(v1, axis=1, keepdims=True)
    w = v2 - np.sum(qr_ * v2, axis=1, keepdims=True) * qr_
    qi = w / np.linalg.norm(w, axis=1, keepdims=True)
    u = np.empty(qr_.shape, dtype=complex)  # sqrt(2) (q_r + j q_i), built in place
    u.real = qr_
    u.imag = qi
    u *= np.sqrt(2.0)
    KH = np.conj(np.swapaxes(K, 1, 2))  # (N, m, n)
    a = np.einsum("nmk,nk->nm", KH, u)
    b = np.einsum("nmk,nk->nm", KH, u.conj())
    aa = np.sum(np.abs(a) ** 2, axis=1)
    bb = np.sum(np.abs(b) ** 2, axis=1)
    ab = np.sum(a.conj() * b, axis=1)
    tr = aa - bb
    disc = np.sqrt(np.maximum((aa + bb) ** 2 - 4.0 * np.abs(ab) ** 2, 0.0))
    l1, l2 = 0.5 * (tr + disc), 0.5 * (tr - disc)
    top_is_1 = np.abs(l1) >= np.abs(l2)
    lt = np.where(top_is_1, l1, l2)
    e_top, e_2nd = np.abs(lt), np.where(top_is_1, np.abs(l2), np.abs(l1))
    close = np.abs(e_top - e_2nd) <= 1e-8 + 1e-5 * e_2nd  # np.allclose as scipy applies it
    # eigenvector of W = [[aa, ab], [-conj(ab), -bb]] for lt, from the better-conditioned row
    al1, be1 = ab, lt - aa
    al2, be2 = bb + lt, -np.conj(ab)
    use1 = (np.abs(al1) ** 2 + np.abs(be1) ** 2) >= (np.abs(al2) ** 2 + np.abs(be2) ** 2)
    al = np.where(use1, al1, al2)
    be = np.where(use1, be1, be2)
    mu = al[:, None] * a + be[:, None] * b
    mu = mu / np.linalg.norm(mu, axis=1, keepdims=True)
    tc = T[:, :, i] + 1j * T[:, :, j]
    c = np.einsum("nmk,nk->nm", KH, tc)  # K^H tc
    proj1 = mu * np.sum(mu.conj() * c, axis=1, keepdims=True)
    if close.any():
        e1 = a / np.linalg.norm(a, axis=1, keepdims=True)
        w2 = b - np.sum(e1.conj() * b, axis=1, keepdims=True) * e1
        e2 = w2 / np.maximum(np.linalg.norm(w2, axis=1, keepdims=True), 1e-300)
        proj2 = e1 * np.sum(e1.conj() * c, axis=1, keepdims=True) + e2 * np.sum(e2.conj() * c, axis=1, keepdims=True)
        proj1 = np.where(close[:, None], proj2, proj1)
    tij = np.einsum("nkm,nm->nk", K, proj1)
    zero = np.all(np.abs(tij) <= 1e-8, axis=1)
    nrm = np.linalg.norm(tij, axis=1, keepdims=True)
    tij = tij / np.where(nrm > 0, nrm, 1.0)
    if zero.any():
        kmu = np.einsum("nkm,nm->nk", K, mu)
        tij = np.where(zero[:, None], kmu, tij)
    T[:, :, i] = tij.real
    T[:, :, j] = tij.imag


# --- 2. exact metrics from the modal solution -------------------------------------
@dataclass
class BatchMetrics:
    overshoot: np.ndarray  # (N, 3 in, 3 out) [%]
    settling: np.ndarray  # (N, 3 in, 3 out) [s]; inf where it did not settle
    settled: np.ndarray  # (N,) bool: every pair settled inside the (extended) horizon
    ok: np.ndarray  # (N,) bool: modal path valid (else use the slow path)


def _modal(A, B, C, K):
    """Closed loop with prescaler: its modes and modal coefficients.

    For a real response the coefficients of conjugate modes are conjugate, so
    ``y - yf = Re sum_k w_k c_k e^{lam_k t}`` with w = 2 for one member of each
    pair (the other dropped) and 1 for a real mode.

    Returns
    -------
    lam : (N, P) eigenvalues: one per conjugate pair (positive imaginary part); with
        real eigenvalues in the batch, all of them
    coef : (N, in, out, P) 2 c_k for a pair, c_k for a real mode, 0 for the lower member of a pair
    yf : (N, in, out) final values
    ok : (N,) modal path usable (well-conditioned, stable)
    sigma : (N,) slowest decay rate
    """
    N = K.shape[0]
    Acl = A[None] - B[None] @ K
    dc = -C[None] @ np.linalg.solve(Acl, np.broadcast_to(B, (N,) + B.shape))
    G = np.linalg.inv(dc)
    lam, V = np.linalg.eig(Acl)
    Vi = np.linalg.inv(V)
    # Frobenius-norm condition number: an upper bound of the 2-norm one, no SVD
    condV = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vi, axis=(1, 2))
    CV = C[None] @ V  # (N, p, n)
    ViBG = Vi @ (B[None] @ G)  # (N, n, m)
    coef = CV[:, :, :, None] * ViBG[:, None, :, :] / lam[:, None, :, None]  # (N, out, mode, in)
    coef = np.transpose(coef, (0, 3, 1, 2))  # (N, in, out, mode)
    yf = -np.sum(coef, axis=3).real
    sigma = np.min(-lam.real, axis=1)
    ok = (condV < 1e8) & (sigma > 0)
    n = lam.shape[1]
    scale = np.maximum(1.0, np.abs(lam))
    # a real pole repeated by two decoupled joints may come out of LAPACK as a "pair" -12 +- 1e-14j (numpy
    # 2.4's does): it is two real modes with an arbitrary eigenvector basis, not a conjugate pair
    complex_pair = lam.imag > 1e-9 * scale
    if n % 2 == 0 and np.all(np.sum(complex_pair, axis=1) == n // 2):
        # only conjugate pairs: one mode per pair (half the work)
        order = np.argsort(-lam.imag, axis=1)[:, : n // 2]
        return (np.take_along_axis(lam, order, 1), 2.0 * np.take_along_axis(coef, order[:, None, None, :], 3),
                yf, ok, sigma)
    # real modes too (a real open-loop mode pair in the pattern): keep every mode,
    # weight 2 for the upper member of a pair, 1 for a real one, 0 for a lower member
    weight = np.where(complex_pair, 2.0, np.where(np.abs(lam.imag) <= 1e-9 * scale, 1.0, 0.0))
    return lam, coef * weight[:, None, None, :], yf, ok, sigma


#: Eigenvalues this close (relative) are one repeated pole for the modal sum.
REPEATED_RTOL = 1e-12


def _merge_repeated_modes(lam, coef):
    """Sum the coefficients of modes with the same eigenvalue into the first of them.

    A repeated pole with independent eigenvectors (two joints decoupled with
    the same alpha) has no preferred eigenvector basis: each mode's
    coefficient is arbitrary, only their sum is not (it is what the response
    holds), and only the sum shows that a decoupled channel is zero.
    """
    P = lam.shape[1]
    scale = np.maximum(1.0, np.abs(lam))
    coef = coef.copy()
    for a in range(P):
        for b in range(a + 1, P):
            same = np.abs(lam[:, a] - lam[:, b]) <= REPEATED_RTOL * scale[:, a]
            if same.any():
                coef[same, :, :, a] += coef[same, :, :, b]
                coef[same, :, :, b] = 0.0
    return coef


def exact_metrics_batch(A, B, C, K, *, threshold=SETTLING_THRESHOLD, grid_points=GRID_POINTS,
                        horizon_factor=HORIZON_FACTOR, max_doublings=6):
    """Overshoot and exact settling time of all 9 pairs for a batch of gains K (N, m, n).

    The horizon starts at ``horizon_factor / slowest decay rate`` and doubles for
    any combination whose last band exit is not inside it (at most
    ``max_doublings`` times; then ``settled`` is False and the slow path decides).
    """
    lam, coef, yf, ok, sigma = _modal(A, B, C, K)
    coef = _merge_repeated_modes(lam, coef)
    # a channel whose response is identically zero (a decoupled pair): |y(t)| <= |yf| + sum |c_k| for a
    # stable loop, so below ZERO_RESPONSE_TOL nothing moves; its metrics are zero as in step_metrics
    zero = (np.abs(yf) + np.sum(np.abs(coef), axis=3)) <= ZERO_RESPONSE_TOL
    coef = np.where(zero[..., None], 0.0, coef)
    yf = np.where(zero, 0.0, yf)
    N = K.shape[0]
    T = np.where(sigma > 0, horizon_factor / np.maximum(sigma, 1e-300), 1.0)
    s = np.linspace(0.0, 1.0, grid_points)
    overshoot = np.zeros((N, 3, 3))
    settling = np.full((N, 3, 3), np.inf)
    settled = np.zeros(N, dtype=bool)
    todo = ok.copy()
    for _ in range(max_doublings + 1):
        idx = np.nonzero(todo)[0]
        if idx.size == 0:
            break
        os_, ts, inside = _metrics_on_grid(coef[idx], lam[idx], yf[idx], T[idx], s, threshold)
        overshoot[idx] = os_
        settling[idx] = ts
        settled[idx] = inside
        todo[idx[inside]] = False
        T = np.where(todo, 2.0 * T, T)
    overshoot[zero] = 0.0
    settling[zero] = 0.0
    return BatchMetrics(overshoot, settling, settled, ok)


def _ev(c, lam, t, upto=0):
    """(y - yf) and derivatives up to ``upto`` for curves c (K, P) at times t (K,)."""
    ce = c * np.exp(lam * t[:, None])
    out = [ce.sum(axis=1).real]
    for _ in range(upto):
        ce = ce * lam
        out.append(ce.sum(axis=1).real)
    return out


def _newton_extremum(c, lam, t0, dt, iters=4):
    """Stationary point of y - yf near t0 (Newton on the derivative, kept within one grid step)."""
    x = t0
    for _ in range(iters):
        _, f1, f2 = _ev(c, lam, x, 2)
        x = np.clip(x - f1 / np.where(f2 == 0, 1.0, f2), t0 - dt, t0 + dt)
    return x


def _root(c, lam, a, b, level, sgn, iters=12, xtol=1e-13):
    """Root of sgn (y - yf) = level in [a, b], where a sign change is guaranteed.

    Newton steps kept inside the shrinking bracket; a step that leaves it is
    replaced by the bracket's secant (regula falsi) point, which lands next to
    a root sitting at either end, where bisection would crawl.
    """
    fa = sgn * _ev(c, lam, a)[0] - level
    fb = sgn * _ev(c, lam, b)[0] - level
    x = np.clip(a - fa * (b - a) / np.where(fb == fa, 1.0, fb - fa), a, b)
    live = np.ones(x.shape, dtype=bool)
    for _ in range(iters):
        y0, y1 = _ev(c, lam, x, 1)
        f = sgn * y0 - level
        left = np.sign(f) == np.sign(fa)
        a = np.where(left, x, a)
        fa = np.where(left, f, fa)
        b = np.where(left, b, x)
        fb = np.where(left, fb, f)
        fp = sgn * y1
        xn = x - f / np.where(fp == 0, 1.0, fp)
        xs = np.clip(a - fa * (b - a) / np.where(fb == fa, 1.0, fb - fa), a, b)
        # inclusive bounds: a converged iterate sits on a bracket end and must stay
        x_new = np.where((xn >= a) & (xn <= b), xn, xs)
        # freeze each curve once its own step is below xtol, so a result never
        # depends on which other curves share its block
        moving = live & (np.abs(x_new - x) >= xtol)
        x = np.where(live, x_new, x)
        live = moving
        if not live.any():
            break
    return x


def _metrics_on_grid(coef, lam, yf, T, s, threshold):
    """Metrics of a block; curves are flattened to (N * 9,) and refined only where needed."""
    N, M = coef.shape[0], s.size
    P = lam.shape[1]
    # e^{lam t_k} on the uniform grid as powers of e^{lam dt} (a running product)
    step = np.exp(lam * (T / (M - 1))[:, None])  # (N, P)
    E = np.empty(lam.shape + (M,), dtype=complex)
    E[..., 0] = 1.0
    E[..., 1:] = step[..., None]
    np.cumprod(E, axis=2, out=E)
    # y - yf on the grid: Re c Re e - Im c Im e as one real batched matmul of
    # contiguous blocks (fastest for blocks of ~1000 combinations)
    c9 = coef.reshape(N, 9, P)
    C6 = np.concatenate([c9.real, -c9.imag], axis=2)
    E6 = np.concatenate([E.real, E.imag], axis=1)
    D = (C6 @ E6).reshape(N * 9, M)  # one row per (combination, input, output)
    cf = c9.reshape(N * 9, P)
    lf = np.repeat(lam, 9, axis=0)
    Tf = np.repeat(T, 9)
    dtf = Tf / (M - 1)
    rows = np.arange(N * 9)
    ar = np.arange(M)
    e = np.abs(D)
    # peak of |y - yf|: the two largest sampled local maxima, refined where
    # interior (a sampled peak can be lower than its neighbour's true one)
    kmax = np.argmax(e, axis=1)
    emax = e[rows, kmax]
    inner = np.nonzero((kmax > 0) & (kmax < M - 1))[0]
    if inner.size:
        x = _newton_extremum(cf[inner], lf[inner], Tf[inner] * s[kmax[inner]], dtf[inner])
        emax[inner] = np.maximum(emax[inner], np.abs(_ev(cf[inner], lf[inner], x)[0]))
    nb = np.clip(kmax[:, None] + np.arange(-2, 3), 0, M - 1)
    saved = np.take_along_axis(e, nb, 1)
    np.put_along_axis(e, nb, -1.0, axis=1)
    k2 = np.argmax(e, axis=1)
    np.put_along_axis(e, nb, saved, axis=1)
    sec = np.nonzero((k2 > 0) & (k2 < M - 1) & (e[rows, k2] > 0.9 * emax))[0]
    if sec.size:
        x = _newton_extremum(cf[sec], lf[sec], Tf[sec] * s[k2[sec]], dtf[sec])
        emax[sec] = np.maximum(emax[sec], np.abs(_ev(cf[sec], lf[sec], x)[0]))
    level = threshold * emax
    outside = e > level[:, None]
    last = M - 1 - np.argmax(outside[:, ::-1], axis=1)  # last grid index outside the band
    any_out = outside.any(axis=1)
    inside_h = ~(any_out & (last == M - 1))
    root = np.zeros(N * 9)
    L = np.nonzero(any_out & inside_h)[0]
    if L.size:
        a = Tf[L] * s[last[L]]
        root[L] = _root(cf[L], lf[L], a, a + dtf[L], level[L], np.sign(D[L, last[L]]))
    # grazes: a later local maximum sampled just inside the band may peak
    # outside it between samples; refine such candidates, latest first
    lm = np.zeros_like(outside)
    lm[:, 1:-1] = (e[:, 1:-1] >= e[:, :-2]) & (e[:, 1:-1] > e[:, 2:])
    cand = lm & (e > 0.5 * level[:, None]) & (ar > last[:, None]) & inside_h[:, None]
    G = np.nonzero(cand.any(axis=1))[0]
    cg = cand[G]
    for _ in range(3):
        live = np.nonzero(cg.any(axis=1))[0]
        if live.size == 0:
            break
        g = G[live]
        kc = M - 1 - np.argmax(cg[live, ::-1], axis=1)
        sc = np.sign(D[g, kc])
        tpk = _newton_extremum(cf[g], lf[g], Tf[g] * s[kc], dtf[g])
        hit = sc * _ev(cf[g], lf[g], tpk)[0] > level[g]
        if hit.any():
            h = g[hit]
            root[h] = _root(cf[h], lf[h], tpk[hit], Tf[h] * s[np.minimum(kc[hit] + 1, M - 1)], level[h], sc[hit])
            any_out[h] = True
            cg[live[hit]] = False  # the latest hit decides this curve
        cg[live, kc] = False
    ts = np.where(inside_h, np.where(any_out, root, 0.0), np.inf).reshape(N, 3, 3)
    settled = np.all(inside_h.reshape(N, 9), axis=1)
    # overshoot of the diagonal pairs (off-diagonal ones are zero-final, report erratum E7):
    # the maximum of sign(yf) y, refined where interior
    di = np.arange(3)
    drow = (np.arange(N)[:, None] * 9 + np.array([0, 4, 8])[None, :]).ravel()
    yfd = yf[:, di, di].ravel()
    sgd = np.sign(yfd)
    sy = sgd[:, None] * (D[drow] + yfd[:, None])
    kpk = np.argmax(sy, axis=1)
    ymax = sy[np.arange(drow.size), kpk]
    inner = np.nonzero((kpk > 0) & (kpk < M - 1))[0]
    if inner.size:
        r_ = drow[inner]
        x = _newton_extremum(cf[r_], lf[r_], Tf[r_] * s[kpk[inner]], dtf[r_])
        ymax[inner] = np.maximum(ymax[inner], sgd[inner] * (_ev(cf[r_], lf[r_], x)[0] + yfd[inner]))
    # a maximum on the last sample may still be growing; and beyond T,
    # |y - yf| <= env must neither reach the band again nor a higher overshoot
    # peak (to 1e-9 of the final value): otherwise extend the horizon
    late = np.any((kpk == M - 1).reshape(N, 3), axis=1) | np.any((kmax == M - 1).reshape(N, 9), axis=1)
    env = np.sum(np.abs(cf) * np.exp(lf.real * Tf[:, None]), axis=1)
    late |= np.any((env > level).reshape(N, 9), axis=1)
    envd = env[drow]
    late |= np.any(((envd > 1e-9 * np.abs(yfd)) & (ymax - np.abs(yfd) < envd)).reshape(N, 3), axis=1)
    settled &= ~late
    os_ = np.zeros((N, 3, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        os_[:, di, di] = np.maximum(0.0, 100.0 * (ymax - np.abs(yfd)) / np.abs(yfd)).reshape(N, 3)
    return os_, ts, settled


# --- 3. the search driver --------------------------------------------------------
def evaluate_block(A, B, C, imag, alphas, *, max_os=5.0, max_ts=3.0, want_csv=False, placement="robust"):
    """Evaluate a block of alpha combinations; a pure function of its arguments.

    ``placement`` is ``robust`` (the batched Tits-Yang) or ``decoupling``
    (closed form, :func:`~arm_drake.design.decoupling.decoupling_gains`).

    The unit of parallel work: mapped over any ``concurrent.futures.Executor``
    (a local process pool by default, a Dask client's executor on a cluster).

    Returns
    -------
    alphas : (N, 3); overshoot, settling : (N, 9) in PAIRS order;
    ok : (N,) fast path valid (placed, converged, settled); converged : (N,) YT converged;
    csv_text : str or None (rows of the block, when ``want_csv`` and all ok)
    """
    alphas = np.asarray(alphas, dtype=float)
    if placement == "decoupling":
        K = decoupling_gains(A, B, alphas, imag)
        conv = valid = np.ones(alphas.shape[0], dtype=bool)
    elif np.all(np.asarray(imag) > 0):
        K, conv, valid = place_yt_batch(A, B, -alphas - 1j * np.asarray(imag)[None, :], return_valid=True)
    else:
        K, valid = place_rows(A, B, pattern_poles(alphas, imag))
        conv = valid
    if not valid.any():
        nan = np.full((alphas.shape[0], 9), np.nan)
        return alphas, nan, nan.copy(), valid, conv, None
    K[~valid] = K[valid][0]  # rows the caller recomputes; keep the batch well defined
    bm = exact_metrics_batch(A, B, C, K)
    os_ = bm.overshoot.reshape(-1, 9)  # (N, pairs in (input, output) order)
    ts = bm.settling.reshape(-1, 9)
    ok = bm.ok & bm.settled & valid
    text = _csv_text(alphas, os_, ts, max_os, max_ts) if want_csv and ok.all() else None
    return alphas, os_, ts, ok, conv, text


def _csv_text(alphas, os_, ts, max_os, max_ts):
    """CSV rows of a block (formatted in the worker, so both cores share it)."""
    count, score, mo, ms = score_rows(os_, ts, max_os, max_ts)
    inter = np.empty((alphas.shape[0], 18))
    inter[:, 0::2] = os_
    inter[:, 1::2] = ts
    rows = np.column_stack([alphas, count, score, mo, ms, inter]).tolist()
    # repr round-trips every float; the count column is an integer
    fmt = ",".join(["%r"] * 3 + ["%d"] + ["%r"] * (len(rows[0]) - 4)) + "\n" if rows else ""
    return "".join(fmt % tuple(r) for r in rows)


def _results(iterator):
    """The executor's results; a worker that died (killed, out of memory) is one line, not a traceback."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        yield from iterator
    except BrokenProcessPool:
        # the pool's own words ("terminated abruptly while the future was running or pending") say less
        raise SimulationError("search: a worker process died (killed, e.g. by the out-of-memory killer) before its "
                              "block was done; nothing of the search is kept (--csv is unchanged); run it again"
                              ) from None


def place_rows(A, B, poles) -> tuple[np.ndarray, np.ndarray]:
    """scipy's ``place_poles`` (YT), one pole set at a time: pole sets with real poles.

    The batched re-implementation covers complex pairs only; a pattern with a
    real open-loop mode places through scipy itself (what python-control's
    ``place`` calls), one set at a time.

    Returns
    -------
    K : (N, m, n)
    valid : (N,) bool
        scipy placed the set (a refusal, e.g. a pole repeated more often than
        there are inputs, leaves it False: the exact path then says why).
    """
    import warnings

    from scipy.signal import place_poles

    poles = np.asarray(poles, dtype=complex)
    N, n = poles.shape
    K = np.zeros((N, B.shape[1], n))
    valid = np.zeros(N, dtype=bool)
    for r in range(N):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # scipy's non-convergence warning: python-control's place is silent too
                K[r] = place_poles(A, B, poles[r], method="YT").gain_matrix
            valid[r] = True
        except ValueError:
            pass
    valid &= placement_valid(A, B, K, poles)
    return K, valid


def _exact(A, B, C, alpha, imag, placement="robust"):
    return evaluate_exact(A, B, C, alpha, imag=imag, placement=placement)


def run_fast_search(model, spec: SearchConfig | None = None, csv_path=None, progress: bool = False,
                    *, workers: int | None = None, block: int = BLOCK, executor=None) -> SearchResult:
    """The report's search with the batched placement and exact metrics (same results as the loop).

    Combinations the fast path cannot take (real poles in the pattern, a
    placement that did not converge or place, an ill-conditioned modal basis,
    a response that never settles) are evaluated by the straightforward exact
    path and counted in ``result.message``.

    Parameters
    ----------
    model : LinearModel
    spec : Search, optional
    csv_path : path, optional
        Full table, streamed block by block in grid order (written whole or not at all).
    progress : bool
    workers : int, optional
        Processes of the default executor (default: the number of cores).
    block : int
        Combinations per block.
    executor : concurrent.futures.Executor, optional
        Maps the blocks instead of the default process pool; results are
        identical for any executor and worker count.
    """
    spec = spec or SearchConfig()
    g1, g2, g3 = spec.grids()
    imag = pole_imaginary_parts(model.A)
    check_controllable(model.A, model.B)
    n = g1.size * g2.size * g3.size
    A, B, C = (np.asarray(x, dtype=float) for x in (model.A, model.B, model.C))
    m = B.shape[1]
    if A.shape[0] != 2 * imag.size or m >= A.shape[0] or numerical_rank(B) < m:
        # the batched placement covers a tall full-rank B only
        res = run_search(model, spec, csv_path, progress)
        res.message += " (outside the batched path's domain: evaluated by the straightforward exact path)"
        return res
    grid = np.stack(np.meshgrid(g1, g2, g3, indexing="ij"), axis=-1).reshape(-1, 3)
    workers = max(1, workers or (os.cpu_count() or 1))
    # equal blocks, a multiple of the worker count, so no core waits for another
    nblocks = max(1, -(-n // block))
    nblocks = -(-nblocks // workers) * workers
    size = -(-n // nblocks)
    blocks = [grid[i:i + size] for i in range(0, n, size)]
    best_key, best_row = None, None
    land_count = np.empty(n, dtype=np.int16)
    land_score = np.empty(n)
    fallback = 0
    skipped: dict = {}
    bar = None
    if progress:
        from tqdm import tqdm

        # say which path runs: the batched placement covers complex pole pairs only
        path = ("decoupling, closed form" if spec.placement == "decoupling" else
                "batched" if np.all(imag > 0) else "one set at a time: real open-loop modes")
        bar = tqdm(total=n, desc=f"alpha search ({path})", unit="comb", mininterval=0.5)
    placement = spec.placement
    work = partial(evaluate_block, A, B, C, imag, max_os=spec.max_overshoot_pct,
                   max_ts=spec.max_settling_time_s, want_csv=csv_path is not None, placement=placement)
    with ExitStack() as stack:
        fh = None
        if csv_path is not None:
            csv_path = Path(csv_path)
            fh = stack.enter_context(atomic_open(csv_path, "w", newline=""))
            csv.writer(fh).writerow(CSV_HEADER)
        if bar is not None:
            stack.callback(bar.close)
        if executor is None:
            executor = stack.enter_context(default_executor(min(workers, len(blocks))))
        start = 0
        t_start = time.perf_counter()
        noted = False
        for alphas, os_, ts, ok, conv, text in _results(executor.map(work, blocks)):  # in grid order
            bad = np.nonzero(~ok)[0]
            gone = np.zeros(alphas.shape[0], dtype=bool)
            for r in bad:  # rare: exact slow path, identical definitions
                try:
                    met = _exact(A, B, C, tuple(alphas[r]), imag, placement)
                except DesignError as exc:  # cannot be placed: counted, not ranked
                    reason = skip_reason(exc)
                    skipped[reason] = skipped.get(reason, 0) + 1
                    os_[r] = ts[r] = np.nan
                    gone[r] = True
                    continue
                os_[r] = [met[p].overshoot_pct for p in PAIRS]
                ts[r] = [met[p].settling_time_s for p in PAIRS]
            fallback += bad.size - int(gone.sum())
            count, score, mo, ms = score_rows(os_, ts, spec.max_overshoot_pct, spec.max_settling_time_s)
            count = np.where(gone, -1, count)  # a skipped row never ranks
            sl = slice(start, start + alphas.shape[0])
            land_count[sl] = np.maximum(count, 0)
            land_score[sl] = score
            if fh is not None:
                if text is None:  # a block with slow-path rows is formatted here
                    text = _csv_text(alphas, os_, ts, spec.max_overshoot_pct, spec.max_settling_time_s)
                fh.write(text)
            # best: most pairs meeting, then smallest score, then first in grid order
            order = np.lexsort((np.arange(count.size), score, -count))
            r0 = order[0]
            key = (-int(count[r0]), float(score[r0]), sl.start + r0)
            if not gone[r0] and (best_key is None or key < best_key):
                best_key = key
                best_row = (tuple(float(x) for x in alphas[r0]), os_[r0].copy(), ts[r0].copy(), int(count[r0]),
                            float(score[r0]), float(mo[r0]), float(ms[r0]))
            start += alphas.shape[0]
            elapsed = time.perf_counter() - t_start
            if not noted and n >= ETA_NOTE_COMBINATIONS and start < n and elapsed >= ETA_NOTE_AFTER_S:
                # a few seconds in, the rate so far says how long the rest takes
                log.info("search: %d combinations; %d done in %.0f s, about %.0f s more at this rate",
                         n, start, elapsed, (n - start) * elapsed / start)
                noted = True
            if bar is not None:
                bar.update(alphas.shape[0])
    if best_row is None:
        return finish(spec, None, n, imag, csv_path=csv_path, landscape={}, K=None, G=None, poles=None,
                      skipped=skipped)
    alpha, os_b, ts_b, count, score, mo, ms = best_row
    # the winner's gain from the same placement (scipy's YT, to ~1e-8), and
    # its full metrics (rise time, peak, ...) only when someone asks for them
    poles = report_poles(alpha, imag)
    if placement == "decoupling":
        sf = design_for(A, B, C, alpha, imag=imag, placement=placement)
        K, G, label = sf.K, sf.G, sf.placement
    else:
        if np.all(imag > 0):
            K, _, valid = place_yt_batch(A, B, np.array([[-a - 1j * w for a, w in zip(alpha, imag)]]),
                                         return_valid=True)
        else:
            K, valid = place_rows(A, B, poles[None])
        if valid[0]:
            K = K[0]
        else:
            K = place_gain(A, B, poles)
        G, label = prescaler(A - B @ K, B, C), PLACEMENT
    best = Evaluation(alpha=alpha, count=count, score=score, mean_overshoot=mo, mean_settling=ms, overshoot=os_b,
                      settling=ts_b, metrics_of=partial(_exact, A, B, C, alpha, imag, placement))
    landscape = {tuple(float(x) for x in grid[k]): (int(land_count[k]), float(land_score[k])) for k in range(n)}
    res = finish(spec, best, n, imag, csv_path=csv_path, landscape=landscape, K=K, G=G, poles=poles, placement=label,
                 skipped=skipped)
    if fallback:
        res.message += f" ({fallback} combination(s) evaluated by the straightforward exact path)"
    return res
