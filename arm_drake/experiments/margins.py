"""Stability margins of every design, with the loop broken at the plant input and at its output.

The controller is the one that runs: the kind's controller diagram (with its
observer in front, fed its own command: the estimator sees the torque on the
controller's side of the break) linearized by Drake at the operating point
(:func:`~arm_drake.systems.linearized.LinearizeController`), so a model-based
kind's margins are those of its own law (gravity compensation adds dg/dq to
-K). Each design's JSON carries ``loop_K``, that controller's gain on the
deviation state. For the affine kinds it is the design's K, and the
controller as written from the design's matrices (:func:`loop_controller`,
the tests' independent check) is, with ``u = -Kn(s) m`` in deviation
coordinates and reference 0:

* state feedback: ``m = x`` and ``Kn = K``; with integral action
  ``z' = -C x``, ``u = -K x + Ki z``;
* observer-based (Luenberger or Kalman gain L): ``m = y`` and
  ``x_hat' = (A - B K - L C) x_hat + L y``, ``u = -K x_hat`` (with integral
  action the integrator state ``z' = -y`` joins it).

The plant ``P`` maps u to m. The loop broken at the plant input is
``L_i = Kn P`` (3 x 3), at the plant output ``L_o = P Kn`` (the measured
channels: 6 states for state feedback, 3 angles for observer-based). For each
loop point (from the state-space matrices, each response one batched solve over the grid):

* loop at a time, per channel j with the other loops closed
  (``l_j = feedback(L, E_j)[j, j]``, E_j the identity without its j-th 1):
  classical gain and phase margins and the balanced (skew 0) disk margin
  ``alpha_j = 1 / max |S_jj - 1/2|`` with its gain and phase margins;
* the multivariable disk margin (simultaneous independent disk perturbations
  of every channel: the value python-control's ``disk_margins`` gives for the
  MIMO loop, its structured singular value bounded here by D-scaling,
  :func:`mu_upper_bounds`);
* the peak singular values of S = (I + L)^-1 and T = L (I + L)^-1.

All are evaluated on :data:`OMEGA` (``1e-2`` to ``1e4`` rad/s) and, for the
classical gain margin, at omega = 0; a margin with no crossing there is
unbounded (``null`` in JSON, with the reason beside it). A gain margin of
more than :data:`MAX_FINITE_MARGIN_DB` is not a crossing but rounding (a
channel whose loop never reaches -1: 172-181 dB, or a disk margin a hair below
2 whose gain range is about 300 dB), and is reported as unbounded too. The classical gain margin is the crossing
closest to 0 dB, signed (negative: the gain may only fall that far); the phase
margin is the smallest phase change, lag or lead, that takes a gain crossover
to -1.  A loop-at-a-
time value at a point where the broken channel leaves a free double integrator
(the arm's joint without its own loop) has its phase tend to -180 deg only as
omega goes to 0: no crossover at a frequency that exists, so no gain margin
there (python-control's state-space search reports ~1e-16 for it; the grid
does not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DesignError
from ..systems.diagrams import MakeLoopController
from ..systems.linearized import LinearizeController
from ..systems.plants import operating_point

#: The frequency grid of every margin and singular-value response [rad/s].
OMEGA = np.logspace(-2, 4, 1000)


@dataclass(frozen=True, eq=False)
class _System:
    """A continuous state-space system ``(A, B, C, D)``: what the margins take of python-control's
    ``StateSpace``, which every function here also accepts (they read only ``A``, ``B``, ``C``, ``D``).

    Written here rather than with python-control's interconnections: importing python-control takes about a
    second (it imports ``matplotlib.pyplot`` at import time), which each worker of the margins command paid
    before its first loop. The public functions still return python-control systems;
    ``tests/experiments/test_margins.py`` checks these series and feedback connections against python-control's.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def ninputs(self) -> int:
        return self.B.shape[1]

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A) if self.A.shape[0] else np.zeros(0, dtype=complex)

    def __mul__(self, other: "_System") -> "_System":
        """The series connection ``self * other``: ``other`` first, then ``self`` (python-control's order)."""
        A1, B1, C1, D1 = _matrices(other)
        A2, B2, C2, D2 = self.A, self.B, self.C, self.D
        n1, n2 = A1.shape[0], A2.shape[0]
        A = np.block([[A1, np.zeros((n1, n2))], [B2 @ C1, A2]])
        return _System(A, np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1)


def _matrices(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` as float arrays, of a :class:`_System` or a python-control ``StateSpace``."""
    return tuple(np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))


def _system(A, B, C, D) -> _System:
    return _System(*(np.asarray(m, dtype=float) for m in (A, B, C, D)))


def _closed(L) -> tuple[_System, _System]:
    """(S, T): the sensitivity ``(I + L)^-1`` and the complementary sensitivity ``L (I + L)^-1`` of the loop
    ``L`` closed with unit negative feedback, both on L's states.

    With E = (I + D)^-1: S = (A - B E C, B E, -E C, E) and T = (A - B E C, B E, E C, I - E).

    Raises
    ------
    DesignError
        When I + D is singular (the loop closed has no state-space form).
    """
    A, B, C, D = _matrices(L)
    k = D.shape[0]
    try:
        E = np.linalg.inv(np.eye(k) + D)
    except np.linalg.LinAlgError:
        raise DesignError("margins: I + D of the loop is singular; the closed loop has no state-space form") from None
    A_cl, BE = A - B @ E @ C, B @ E
    return _System(A_cl, BE, -E @ C, E), _System(A_cl, BE, E @ C, np.eye(k) - E)


def loop_controller(model, design, L=None):
    """``(Kn, measured)``: the controller as a python-control StateSpace from what it measures to ``-u``.

    Parameters
    ----------
    model : LinearModel
    design : StateFeedbackDesign
        ``K`` and, for integral action, ``Ki``.
    L : ndarray, optional
        An observer gain: the controller then measures y and estimates x.

    Returns
    -------
    Kn : control.StateSpace
        u = -Kn(s) m.
    measured : str
        ``"state"`` (m = x) or ``"output"`` (m = y).
    """
    import control as ct  # lazy: python-control, only for the frequency domain

    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    K, Ki = np.asarray(design.K, dtype=float), design.Ki
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if L is None:
        if Ki is None:
            return ct.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), K), "state"
        Ki = np.asarray(Ki, dtype=float)
        return ct.ss(np.zeros((p, p)), -C, -Ki, K), "state"
    L = np.asarray(L, dtype=float)
    Ao = A - B @ K - L @ C
    if Ki is None:
        return ct.ss(Ao, L, K, np.zeros((m, p))), "output"
    Ki = np.asarray(Ki, dtype=float)
    Ac = np.block([[Ao, B @ Ki], [np.zeros((p, n)), np.zeros((p, p))]])
    Bc = np.vstack([L, -np.eye(p)])
    return ct.ss(Ac, Bc, np.hstack([K, -Ki]), np.zeros((m, p))), "output"


def plant_for(model, measured: str):
    """The plant from u to what the controller measures (x or y), a python-control StateSpace."""
    import control as ct

    P = _plant_for(model, measured)
    return ct.ss(P.A, P.B, P.C, P.D)


def _plant_for(model, measured: str) -> _System:
    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    out = np.eye(A.shape[0]) if measured == "state" else C
    return _system(A, B, out, np.zeros((out.shape[0], B.shape[1])))


#: The largest gain margin reported as a number [dB]: beyond it a "crossing" is rounding noise (a factor of
#: 1e5 on a loop gain that no physical channel gets), so the margin is unbounded (null, with the reason).
MAX_FINITE_MARGIN_DB = 100.0
#: Why a gain margin is null.
UNBOUNDED_GAIN = f"no phase crossover below {MAX_FINITE_MARGIN_DB:g} dB: the gain may grow without bound"
UNBOUNDED_DISK_GAIN = (f"the disk's gain range exceeds {MAX_FINITE_MARGIN_DB:g} dB (disk margin at or near 2): "
                       "unbounded")


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _bounded_db(x):
    """A margin in dB, or None when it is infinite or beyond :data:`MAX_FINITE_MARGIN_DB`."""
    x = _finite(x)
    return x if x is not None and abs(x) <= MAX_FINITE_MARGIN_DB else None


def _disk(alpha: float) -> dict:
    """A balanced disk margin alpha with the gain range [dB] and phase [deg] it guarantees."""
    alpha = float(alpha)
    gain = 20 * math.log10((2 + alpha) / (2 - alpha)) if alpha < 2 else math.inf
    out = {"disk_margin": _finite(alpha), "disk_gain_margin_db": [_bounded_db(-gain), _bounded_db(gain)],
           "disk_phase_margin_deg": float(math.degrees(2 * math.atan(alpha / 2)))}
    if _bounded_db(gain) is None:
        out["disk_gain_margin_note"] = UNBOUNDED_DISK_GAIN
    return out


def channel_names(measured: str, loop_point: str) -> list[str]:
    """Names of the channels of a loop point: torques at the input, measured signals at the output."""
    if loop_point == "input":
        return ["u1", "u2", "u3"]
    return ["q1", "q2", "q3", "qdot1", "qdot2", "qdot3"] if measured == "state" else ["y1", "y2", "y3"]


#: Points of the coarse grid the multivariable disk margin is first evaluated on, and of each refinement.
COARSE_POINTS, REFINE_POINTS = 200, 30
#: Loops of up to this many channels get the structured value on the coarse grid too (python-control's
#: ``disk_margins`` with slycot's AB13MD did, before :func:`mu_upper_bounds`); beyond, Osborne's looser bound
#: only locates the worst frequencies there (AB13MD stalled for minutes on six channels).
PRECISE_COARSE_MAX_CHANNELS = 3


def response(sys, omega) -> np.ndarray:
    """The frequency response ``C (j w I - A)^-1 B + D`` of a python-control state-space ``sys`` at every
    ``omega`` [rad/s] at once, ``(outputs, inputs, len(omega))``: one batched solve (python-control's
    ``frequency_response`` loops over the frequencies in Python)."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if A.shape[0] == 0:
        G = np.broadcast_to(D.astype(complex), (w.size, *D.shape))
    else:
        G = C @ np.linalg.solve(1j * w[:, None, None] * np.eye(A.shape[0]) - A, B) + D
    return np.moveaxis(G, 0, -1)


def channel_crossings(S, j: int, omega, sjj=None) -> tuple[np.ndarray, np.ndarray]:
    """(gain margins [-], phase margins [deg]) of channel ``j``'s loop ``l_j = 1 / S_jj - 1``: every crossing on
    ``omega``'s range, as python-control's ``stability_margins(..., returnall=True)`` finds them in a frequency
    response (a sign change between grid points, then brentq), but brentq runs on the exact response here,
    not on a spline of the grid. ``sjj``: S_jj on ``omega`` when the caller has it (:func:`response`'s).

    Written by hand: the spline's evaluations (half a million ``splev`` calls for the margins experiment) were
    a third of its time.
    """
    from scipy.optimize import brentq  # lazy: scipy.optimize, only for these loops

    def l_of(w):
        return 1.0 / response(S, w)[j, j] - 1.0

    A, B, C, D = (np.asarray(m, dtype=float) for m in (S.A, S.B, S.C, S.D))
    eye = np.eye(A.shape[0])

    def l_at(w: float) -> complex:
        # one frequency, for brentq: S's j-th column alone, from arrays taken once (the root search evaluates
        # it about fifteen times per crossing)
        s_jj = C[j] @ np.linalg.solve(1j * w * eye - A, B[:, j]) + D[j, j] if A.shape[0] else D[j, j]
        return 1.0 / s_jj - 1.0

    lw = l_of(omega) if sjj is None else 1.0 / np.asarray(sjj) - 1.0
    # phase crossovers: angle(-l) through 0, where Re l <= 0 (its jump by 2 pi, where l crosses the positive
    # real axis, is no crossover)
    idx = np.nonzero(np.diff(np.sign(np.angle(-lw))))[0]
    idx = idx[np.real(lw[idx]) <= 0]
    w180 = np.array([brentq(lambda w: float(np.angle(-l_at(w))), omega[i], omega[i + 1]) for i in idx])
    # gain crossovers: |l| through 1
    idc = np.nonzero(np.diff(np.sign(np.abs(lw) - 1.0)))[0]
    wc = np.array([brentq(lambda w: float(abs(l_at(w)) - 1.0), omega[i], omega[i + 1]) for i in idc])
    with np.errstate(divide="ignore"):
        gm = 1.0 / np.abs(l_of(w180)) if w180.size else np.zeros(0)
    pm = np.remainder(np.angle(l_of(wc), deg=True), 360.0) - 180.0 if wc.size else np.zeros(0)
    return gm, pm


#: The largest |log d| the D-scaling search tries (scalings of e^+-20, 5e8).
MAX_LOG_SCALING = 20.0
#: Sweeps of Osborne's balancing (each equalizes every channel's off-diagonal row and column norms once).
OSBORNE_SWEEPS = 30


def osborne_scalings(Ms: np.ndarray) -> np.ndarray:
    """log d (``(..., k)``, d[0] = 1) of Osborne's balancing of ``|M|`` for a stack ``Ms`` (``(..., k, k)``):
    the off-diagonal row and column norms of D |M| D^-1 made equal, every matrix of the stack at once."""
    a = np.abs(np.asarray(Ms, dtype=complex)) ** 2
    k = a.shape[-1]
    a[..., np.arange(k), np.arange(k)] = 0.0
    d = np.ones(a.shape[:-1])
    for _ in range(OSBORNE_SWEEPS):
        for i in range(k):
            row = np.sum(a[..., i, :] / d ** 2, axis=-1) * d[..., i] ** 2
            col = np.sum(a[..., :, i] * d ** 2, axis=-1) / d[..., i] ** 2
            ok = (row > 0) & (col > 0)
            d[..., i] = np.where(ok, d[..., i] * (np.where(ok, col, 1.0) / np.where(ok, row, 1.0)) ** 0.25, d[..., i])
    return np.log(d / d[..., :1])


def _osborne_start(Ms: np.ndarray) -> np.ndarray:
    """log d[1:] of Osborne's balancing of each matrix of the stack, within +-MAX_LOG_SCALING: where the
    D-scaling search starts."""
    return np.clip(osborne_scalings(Ms)[:, 1:], -MAX_LOG_SCALING, MAX_LOG_SCALING)


def _scaled_norms(Ms: np.ndarray, logd: np.ndarray) -> np.ndarray:
    """sigma_max(D M D^-1) for each matrix of the stack, D = diag(exp(logd))."""
    e = np.exp(logd)
    return np.linalg.svd(e[..., :, None] * Ms / e[..., None, :], compute_uv=False)[..., 0]


def _norms_and_gradients(Ms: np.ndarray, x: np.ndarray):
    """sigma_max(D M D^-1) and its gradient in x = log d[1:] (d[0] = 1) for each matrix of the stack:
    ``sigma (|u_i|^2 - |v_i|^2)`` from the top singular vectors."""
    e = np.exp(np.concatenate([np.zeros((x.shape[0], 1)), x], axis=1))
    U, s, Vh = np.linalg.svd(e[:, :, None] * Ms / e[:, None, :])
    g = s[:, :1] * (np.abs(U[:, :, 0]) ** 2 - np.abs(Vh[:, 0, :]) ** 2)
    return s[:, 0], g[:, 1:]


#: Frequencies whose bound is within this of the grid's largest get it polished one at a time (six channels).
POLISH_RTOL = 1e-3
#: Iterations of the batched BFGS on log D, and backtracking halvings of a step.
BFGS_ITERATIONS, LINE_SEARCH_HALVINGS = 200, 40


def mu_upper_bounds(Ms: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
    """:func:`mu_upper_bound` of every matrix of the stack ``Ms`` (``(N, k, k)``) at once.

    BFGS on log D, the stack's matrices side by side: Osborne's start, the exact gradient, an Armijo
    backtracking step per matrix. A matrix stops when a step no longer lowers its bound by 1e-13 relative.
    Written by hand because no library minimizes many small problems in one batch (scipy's minimize takes one
    at a time, at about 5 ms each here). Against slycot's AB13MD on three-channel loops and random matrices it
    agrees to 1e-7 or is lower (a tighter valid bound); tested.
    """
    Ms = np.asarray(Ms, dtype=complex)
    N, k = Ms.shape[0], Ms.shape[1]
    x = _osborne_start(Ms) if x0 is None else x0  # a caller that has them already passes them
    f, g = _norms_and_gradients(Ms, x)
    start = np.minimum(f, np.linalg.svd(Ms, compute_uv=False)[:, 0])
    n = k - 1
    eye = np.eye(n)
    H = np.broadcast_to(eye, (N, n, n)).copy()  # inverse Hessian approximations
    active, reset = np.ones(N, dtype=bool), np.zeros(N, dtype=bool)
    for _ in range(BFGS_ITERATIONS):
        p = -np.einsum("nij,nj->ni", H, g)
        slope = np.einsum("ni,ni->n", g, p)
        uphill = slope >= 0  # not a descent direction: steepest descent, and the approximation reset
        H[uphill], p[uphill] = eye, -g[uphill]
        slope[uphill] = -np.einsum("ni,ni->n", g[uphill], g[uphill])
        alpha, accepted = np.ones(N), np.zeros(N, dtype=bool)
        x_new, f_new, g_new = x.copy(), f.copy(), g.copy()
        for _ in range(LINE_SEARCH_HALVINGS):
            todo = np.nonzero(active & ~accepted)[0]
            if todo.size == 0:
                break
            xt = np.clip(x[todo] + alpha[todo, None] * p[todo], -MAX_LOG_SCALING, MAX_LOG_SCALING)
            ft, gt = _norms_and_gradients(Ms[todo], xt)
            ok = ft <= f[todo] + 1e-4 * alpha[todo] * slope[todo]
            x_new[todo[ok]], f_new[todo[ok]], g_new[todo[ok]] = xt[ok], ft[ok], gt[ok]
            accepted[todo[ok]] = True
            alpha[todo[~ok]] *= 0.5
        s_, y_ = x_new - x, g_new - g
        sy = np.einsum("ni,ni->n", s_, y_)
        update = accepted & (sy > 1e-300)
        if update.any():
            rho = 1.0 / sy[update]
            V = eye - rho[:, None, None] * np.einsum("ni,nj->nij", s_[update], y_[update])
            H[update] = (np.einsum("nij,njk,nlk->nil", V, H[update], V)
                         + rho[:, None, None] * np.einsum("ni,nj->nij", s_[update], s_[update]))
        lowered = f - f_new
        x, f, g = x_new, f_new, g_new
        # where the curvature model has gone stale at a kink (two top singular values meet), one more try by
        # steepest descent before a matrix stops
        retry = active & ~accepted & ~reset
        H[retry] = eye
        active = (active & accepted & (lowered > 1e-13 * np.abs(f))) | retry
        reset = retry
        if not active.any():
            break
    return np.minimum(f, start)


def mu_upper_bound(M: np.ndarray, *, optimize: bool = True) -> float:
    """The D-scaling upper bound of the structured singular value for independent complex scalar
    perturbations of each channel: min over positive diagonal D of sigma_max(D M D^-1).

    Written here because slycot's AB13MD (which python-control's ``disk_margins``
    calls for the same bound) stalls for minutes at some frequencies of the
    six-channel output loops of state feedback (136 s for the decoupling
    design's). The start is Osborne's balancing of |M|. From there, L-BFGS-B runs on
    log D (sigma_max is a convex function of it), with its exact gradient
    ``sigma (|u_i|^2 - |v_i|^2)`` from the top singular vectors.
    ``tests/experiments/test_margins.py`` checks it against slycot on
    three-channel loops and random matrices.
    """
    from scipy.optimize import minimize  # lazy: scipy.optimize, only for these loops

    M = np.asarray(M, dtype=complex)
    x0 = osborne_scalings(M)[1:]
    start = float(min(_scaled_norms(M, np.concatenate([[0.0], x0])), np.linalg.norm(M, 2)))
    if not optimize:  # Osborne's scaling alone: a valid, slightly looser bound (to locate the worst frequencies)
        return start

    def sigma_and_gradient(x):
        e = np.exp(np.concatenate([[0.0], x]))
        U, s, Vh = np.linalg.svd(e[:, None] * M / e[None, :])
        return s[0], (s[0] * (np.abs(U[:, 0]) ** 2 - np.abs(Vh[0]) ** 2))[1:]

    # bounded: where the bound decreases towards a reducible limit (D -> infinity decouples M) the search
    # stops at scalings of e^+-20, which double precision still holds
    bound = [(-MAX_LOG_SCALING, MAX_LOG_SCALING)] * x0.size
    try:
        res = minimize(sigma_and_gradient, np.clip(x0, -MAX_LOG_SCALING, MAX_LOG_SCALING), jac=True,
                       method="L-BFGS-B", bounds=bound, options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 400})
    except np.linalg.LinAlgError:  # an SVD that LAPACK cannot finish at an extreme scaling: Osborne's stays
        return start
    return float(min(res.fun, start))


def _balanced_stack(Lsys, omega) -> np.ndarray:
    """``S(j w) - I/2`` at every ``omega``, ``(N, k, k)``: the matrices whose structured value is the inverse of
    the balanced disk margin."""
    S, _ = _closed(Lsys)
    return np.moveaxis(response(S, omega), -1, 0) - 0.5 * np.eye(S.ninputs)


def _structured_disk_margins(Lsys, omega, *, coarse: bool = False) -> np.ndarray:
    """Balanced multivariable disk margins 1 / mu(S - I/2) at ``omega``."""
    k = Lsys.ninputs
    Ms = _balanced_stack(Lsys, omega)
    if coarse and k > PRECISE_COARSE_MAX_CHANNELS:  # Osborne's scaling alone, every frequency at once
        logd = osborne_scalings(Ms)
        bound = np.minimum(_scaled_norms(Ms, logd), np.linalg.svd(Ms, compute_uv=False)[:, 0])
        return 1.0 / bound
    mu = mu_upper_bounds(Ms)
    if k > PRECISE_COARSE_MAX_CHANNELS:
        # six channels: the batched BFGS can stall at a kink (two top singular values meeting) 1e-5 above the
        # bound; where the margin is decided, the bound is polished one frequency at a time (L-BFGS-B)
        for i in np.nonzero(mu >= mu.max() * (1.0 - POLISH_RTOL))[0]:
            mu[i] = min(mu[i], mu_upper_bound(Ms[i]))
    return 1.0 / mu


#: Frequencies handed to the batched bound at a time, from the largest Osborne bound down.
PRUNE_CHUNK = 16


def _largest_structured_mu(Ms: np.ndarray) -> float:
    """The largest value over the stack ``Ms`` of the bound :func:`_structured_disk_margins` takes (the batched
    BFGS, polished where it decides the margin for six channels), computing only the frequencies that can
    decide it.

    Each matrix's bound is at most its start, Osborne's scaled norm (or the plain norm): a frequency whose
    start is below the largest bound found so far cannot be the largest, so the frequencies go to the batched
    BFGS from the largest start down and stop there (for six channels, below ``1 - POLISH_RTOL`` of it, so that
    every frequency the polish would touch is computed). The result is the full computation's, exactly: the
    same per-matrix iterations on fewer matrices.
    """
    N, k = Ms.shape[0], Ms.shape[1]
    x = _osborne_start(Ms)
    start = np.minimum(_scaled_norms(Ms, np.concatenate([np.zeros((N, 1)), x], axis=1)),
                       np.linalg.svd(Ms, compute_uv=False)[:, 0])
    keep = 1.0 - POLISH_RTOL if k > PRECISE_COARSE_MAX_CHANNELS else 1.0
    order = np.argsort(-start, kind="stable")
    mu = np.full(N, np.nan)
    largest = -np.inf
    for pos in range(0, N, PRUNE_CHUNK):
        chunk = [i for i in order[pos:pos + PRUNE_CHUNK] if not start[i] < keep * largest]
        if not chunk:
            break  # sorted: every later start is below too
        mu[chunk] = mu_upper_bounds(Ms[chunk], x[chunk])
        largest = max(largest, float(np.max(mu[chunk])))
    done = ~np.isnan(mu)
    if k <= PRECISE_COARSE_MAX_CHANNELS:
        return largest
    # six channels: the polish of the frequencies within POLISH_RTOL of the largest, from the largest down; one
    # whose batched bound is below the best polished so far cannot raise it
    polish = [i for i in np.nonzero(done & (mu >= largest * (1.0 - POLISH_RTOL)))[0]]
    best = -np.inf
    for i in sorted(polish, key=lambda i: -mu[i]):
        if mu[i] <= best:
            break
        best = max(best, min(mu[i], mu_upper_bound(Ms[i])))
    rest = done.copy()
    rest[polish] = False
    best = max(best, float(np.max(mu[rest])) if rest.any() else -np.inf)
    # a frequency left out whose start is above the result: its batched bound (outside the polish) counts
    late = np.nonzero(~done & (start > best))[0]
    if late.size:
        best = max(best, float(np.max(mu_upper_bounds(Ms[late], x[late]))))
    return best


def _structured_disk_margin(Lsys, omega) -> float:
    """``_structured_disk_margins(Lsys, omega).min()``, from :func:`_largest_structured_mu`."""
    return 1.0 / _largest_structured_mu(_balanced_stack(Lsys, omega))


def check_closed_loop_stable(S) -> None:
    """A DesignError when the loop closed with unit negative feedback (its sensitivity ``S``) has a pole with
    Re >= 0: the margins of an unstable loop are not margins (a disk margin there measures nothing)."""
    poles = np.asarray(S.poles())
    if poles.size and np.any(poles.real >= 0):
        bad = poles[np.argmax(poles.real)]
        raise DesignError(f"margins: the closed loop is unstable (pole {bad:.6g}, Re >= 0); expected a loop "
                          "that is stable before its margins are taken")


def multivariable_disk_margin(Lsys, omega=OMEGA) -> float:
    """The multivariable balanced disk margin (simultaneous independent disk perturbations of every channel),
    minimised over ``omega``'s range: on a coarse grid first, then on fine grids around its three lowest
    local minima; the structured value from :func:`mu_upper_bounds` (python-control's ``disk_margins`` with
    slycot's AB13MD gives the same to 1e-6 where it finishes), Osborne's bound alone on the coarse grid of a loop
    of more than three channels."""
    k = Lsys.ninputs
    check_closed_loop_stable(_closed(Lsys)[0])
    coarse = np.logspace(np.log10(omega[0]), np.log10(omega[-1]), COARSE_POINTS)
    dm = _structured_disk_margins(Lsys, coarse, coarse=True)
    minima = [i for i in range(dm.size) if (i == 0 or dm[i] <= dm[i - 1]) and (i == dm.size - 1 or dm[i] <= dm[i + 1])]
    worst = sorted(minima, key=lambda i: dm[i])[:3]
    if k <= PRECISE_COARSE_MAX_CHANNELS:
        best = float(dm.min())  # the coarse values are the structured value itself
    else:  # Osborne's coarse values only locate the minima: a looser bound, never the margin reported
        best = _structured_disk_margin(Lsys, coarse[worst])
    for i in worst:
        lo, hi = coarse[max(i - 1, 0)], coarse[min(i + 1, dm.size - 1)]
        fine = np.logspace(np.log10(lo), np.log10(hi), REFINE_POINTS)
        best = min(best, _structured_disk_margin(Lsys, fine))
    return best


def loop_margins(Lsys, names, omega=OMEGA) -> dict:
    """Loop-at-a-time and multivariable margins and the peak singular values of S and T of one loop.

    The loop-at-a-time values come from the diagonal of S = (I + L)^-1 on
    ``omega``: S_jj is channel j's sensitivity with the other loops closed, its
    loop is ``l_j = 1 / S_jj - 1`` (classical margins at its crossings,
    :func:`channel_crossings`) and its balanced disk
    margin ``1 / max |S_jj - 1/2|`` (python-control's formula for a SISO loop,
    evaluated here on the response already computed).
    """
    k = Lsys.ninputs
    S, T = _closed(Lsys)
    check_closed_loop_stable(S)
    Sw = response(S, omega)
    S0 = response(S, [0.0])[:, :, 0]  # the closed loop is stable: S(0) is finite
    per = []
    for j, name in enumerate(names):
        sjj = Sw[j, j]
        gms, pms = channel_crossings(S, j, omega, sjj)
        gains = [20 * math.log10(g) for g in np.atleast_1d(gms) if np.isfinite(g) and g > 0]
        l0 = 1.0 / S0[j, j] - 1.0 if abs(S0[j, j]) > 1e-12 else np.inf
        if np.isfinite(l0) and abs(l0.imag) <= 1e-9 * max(1.0, abs(l0)) and l0.real < 0:
            gains.append(-20 * math.log10(-l0.real))  # a phase crossover at omega = 0 (below the grid)
        # the phase a crossover may lose or gain before l_j reaches -1, whichever way it wraps
        phases = [abs((p + 180.0) % 360.0 - 180.0) for p in np.atleast_1d(pms) if np.isfinite(p)]
        gains = [g for g in gains if abs(g) <= MAX_FINITE_MARGIN_DB]
        entry = {"channel": name, **_disk(1.0 / np.max(np.abs(sjj - 0.5))),
                 "gain_margin_db": min(gains, key=abs) if gains else None,
                 "phase_margin_deg": min(phases) if phases else None}
        if not gains:
            entry["gain_margin_note"] = UNBOUNDED_GAIN
        if not phases:
            entry["phase_margin_note"] = "no gain crossover: |l_j| stays on one side of 1"
        per.append(entry)
    # singular values per frequency, largest first (python-control's singular_values_response, batched)
    sS = np.linalg.svd(np.moveaxis(Sw, -1, 0), compute_uv=False).T
    sT = np.linalg.svd(np.moveaxis(response(T, omega), -1, 0), compute_uv=False).T
    return {"loop_at_a_time": per, "multivariable": _disk(multivariable_disk_margin(Lsys, omega)),
            "peak_sensitivity": float(sS.max()), "peak_complementary_sensitivity": float(sT.max()),
            "_sigma": {"S": sS, "T": sT, "Sjj": np.array([Sw[j, j] for j in range(k)])}}


def running_controller(model, case, *, plant: str = "nonlinear", arm=None, disturbance_observer=None):
    """``(Kn, measured, lin)``: the controller that runs for ``case`` (its kind's, with its observer fed its
    own command), linearized at the operating point, as ``u = -Kn(s) m``; ``lin`` the
    :class:`~arm_drake.systems.linearized.LinearizedController` (``lin.loop_K``) of the state feedback;
    ``Kn`` a python-control StateSpace. With ``disturbance_observer`` (a
    :class:`~arm_drake.config.remedies.DisturbanceObserver`) the observer is that one, its disturbance
    estimate cancelled by the law (:func:`~arm_drake.systems.remedies.MakeDisturbanceCancelling`)."""
    import control as ct  # lazy: python-control, for the caller's own frequency-domain work

    Kn, measured, lin = _running_controller(model, case, plant=plant, arm=arm,
                                            disturbance_observer=disturbance_observer)
    return ct.ss(Kn.A, Kn.B, Kn.C, Kn.D), measured, lin


def _running_controller(model, case, *, plant: str, arm, disturbance_observer=None) -> tuple[_System, str, object]:
    x0, _ = operating_point(model, plant)
    made = MakeLoopController(model, case.sf, plant=plant, arm=arm, L=case.L, observer_form="compensator",
                              disturbance_observer=disturbance_observer)
    observed = case.L is not None or disturbance_observer is not None
    measured = "state" if not observed else "output"
    m0 = x0 if not observed else np.asarray(model.C, dtype=float) @ x0
    lin = LinearizeController(made.controller, measurement=m0)
    if lin.has_inert_state():  # no state, or one the torque never sees (computed torque's unused integrator)
        Kn = _system(np.zeros((0, 0)), np.zeros((0, lin.D.shape[1])), np.zeros((3, 0)), -lin.D)
    else:
        Kn = _system(lin.A, lin.B, -lin.C, -lin.D)
    if observed:  # loop_K: the law's own gain on the state, without its observer
        law = MakeLoopController(model, case.sf, plant=plant, arm=arm).controller
        lin = LinearizeController(law, measurement=x0)
    return Kn, measured, lin


def margins_entry(model, case, *, plant: str = "nonlinear", arm=None, disturbance_observer=None) -> tuple[dict, dict]:
    """(the JSON of one design's margins, its singular-value responses for the figures): the loop of the
    controller that runs (:func:`running_controller`); ``loop_K`` is its gain on the deviation state."""
    Kn, measured, lin = _running_controller(model, case, plant=plant, arm=arm,
                                            disturbance_observer=disturbance_observer)
    P = _plant_for(model, measured)
    out, sigma = {"loop_K": lin.loop_K, "linearization": lin.method}, {}
    for point, Lsys in (("input", Kn * P), ("output", P * Kn)):
        res = loop_margins(Lsys, channel_names(measured, point))
        sigma[point] = res.pop("_sigma")
        out[point] = res
    return out, sigma


def observer_cost(designs: list) -> list:
    """Per kind, the multivariable disk margin at the plant input of its state feedback and of each
    observer-based loop: what the observer costs where the torque enters."""
    by_kind: dict = {}
    for d in designs:
        loop = d["name"].partition("+")[2] or "state_feedback"
        by_kind.setdefault(d["kind"], {})[loop] = d["margins"]["input"]["multivariable"]["disk_margin"]
    return [{"kind": k, **v} for k, v in by_kind.items()]


def frequency_grid() -> list:
    """``[first, last, points]`` of :data:`OMEGA`, for the JSON."""
    return [float(OMEGA[0]), float(OMEGA[-1]), int(OMEGA.size)]


__all__ = ["MAX_FINITE_MARGIN_DB", "OMEGA", "running_controller", "channel_names", "mu_upper_bound", "multivariable_disk_margin", "frequency_grid", "loop_controller", "loop_margins", "margins_entry",
           "observer_cost", "plant_for"]
