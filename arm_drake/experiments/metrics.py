"""Step-response metrics, MATLAB-compatible, from samples or from an exact response.

Definitions (MATLAB R2021a ``stepinfo(y, t)``, report erratum E7, docs/report-errata.md), for a response
``y`` starting at 0 with final value ``yfinal``:

* settling time: the time after which ``|y - yfinal|`` stays within 2 % of the
  peak of ``|y - yfinal|``;
* overshoot: ``100 (max y - yfinal) / |yfinal|``, clipped at 0.  For a channel
  whose final value is zero (an off-diagonal pair) it is undefined; MATLAB's
  printed output (the report's Fig2) shows 0 there, and so do we, with the
  peak ``|y|`` reported separately;
* rise time: 10 % to 90 % of ``yfinal`` (undefined, ``None``, for a zero final).

Written by hand because python-control's ``step_info`` divides the settling
band by the final value, which is meaningless for zero-final channels (report erratum E7),
and because the settling time here is interpolated between samples (from logs)
or refined to the root of the band crossing (exact response) rather than
quantized to a time grid.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..boundary import array, state_space
from ..errors import ArgumentError, SimulationError

#: The 9 (input, output) pairs of the 3x3 step responses, numbered from 1, in report order.
PAIRS = [(i, j) for i in range(1, 4) for j in range(1, 4)]
SETTLING_THRESHOLD = 0.02
#: |yfinal| below this fraction of the peak |y| makes a channel zero-final.
ZERO_FINAL_RTOL = 1e-6
#: A response whose peak |y| stays below this (per unit of step) is identically
#: zero (a decoupled pair): no band, nothing to settle; its metrics are zero.
ZERO_RESPONSE_TOL = 1e-9


#: How a response that never settles, and one that settles away from its target, are said everywhere (the
#: tables, the JSON's ``settling``, the figures).
NOT_SETTLED = "not settled"
OFF_TARGET = "settled off target"
#: The final error beyond which a settled pair is off target, when no spec says (``search.max_final_error_pct``).
DEFAULT_MAX_FINAL_ERROR_PCT = 2.0


def settling_verdict(settled: bool, final_error_pct: float, max_final_error_pct: float) -> str:
    """``settled``, :data:`OFF_TARGET` (settled, but ending more than ``max_final_error_pct`` % of its step
    from its target: friction stopped it short, a spring or a play holds it off) or :data:`NOT_SETTLED`."""
    if not settled:
        return NOT_SETTLED
    return OFF_TARGET if final_error_pct > max_final_error_pct else "settled"


def settling_cell(pair: dict):
    """A pair's settling time [s] for a table, or its verdict in words when it did not settle on its target
    (with how far off it ended)."""
    verdict = pair.get("settling", "settled" if pair["settled"] else NOT_SETTLED)
    if verdict == OFF_TARGET:
        return f"{pair['settling_time_s']:.3g} s, {OFF_TARGET} ({pair['final_error_pct']:.3g} % off)"
    return NOT_SETTLED if verdict == NOT_SETTLED else pair["settling_time_s"]


def count_meeting_spec(pairs, spec) -> int:
    """How many of the step pairs (JSON entries) settled within ``spec.max_settling_time_s`` with an overshoot
    of at most ``spec.max_overshoot_pct``."""
    return sum(1 for p in pairs if p["settled"] and p["settling_time_s"] <= spec.max_settling_time_s
               and p["overshoot_pct"] <= spec.max_overshoot_pct)


def _zero_response(peak: float, yf: float, target: float | None) -> "StepMetrics":
    tgt = yf if target is None else target
    return StepMetrics(overshoot_pct=0.0, settling_time_s=0.0, rise_time_s=None, peak=peak, peak_time_s=0.0,
                       final_value=yf, steady_state_error=abs(yf - tgt), settled=True)


@dataclass(frozen=True, kw_only=True)
class StepMetrics:
    """Metrics of one input-output step response.

    Attributes
    ----------
    overshoot_pct : float
        [%]
    settling_time_s : float
        [s]; ``inf`` when the response has not settled inside the data.
    rise_time_s : float or None
        [s]; None for a zero-final channel.
    peak : float
        max |y|.
    peak_time_s : float
        [s]
    final_value : float
    steady_state_error : float
        |final_value - target|.
    settled : bool
        False when the last sample is still outside the band.
    """

    overshoot_pct: float
    settling_time_s: float
    rise_time_s: float | None
    peak: float
    peak_time_s: float
    final_value: float
    steady_state_error: float
    settled: bool

    def as_dict(self) -> dict:
        d = asdict(self)
        if not np.isfinite(d["settling_time_s"]):
            d["settling_time_s"] = None  # JSON has no inf: null means "did not settle"
        return d


def _crossing(t0, t1, e0, e1, level):
    if e0 == e1:
        return t1
    return t0 + (e0 - level) / (e0 - e1) * (t1 - t0)


#: A sampled response counts as settled only if it stays in the band for this
#: fraction of the record before its end: otherwise the record is too short to tell.
SETTLED_HOLD_FRACTION = 0.1


def step_metrics(t, y, target: float | None = None, yfinal: float | None = None,
                 *, threshold: float = SETTLING_THRESHOLD, hold_fraction: float = SETTLED_HOLD_FRACTION) -> StepMetrics:
    """Metrics of a sampled step response (a log), interpolating between samples.

    Parameters
    ----------
    t, y : array_like
        Times [s] (increasing) and response samples; the step is at t[0].
    target : float, optional
        The commanded final value (for the steady-state error); defaults to yfinal.
    yfinal : float, optional
        Final value; defaults to the last sample, as ``stepinfo(y, t)`` does.
    threshold : float
        Settling band as a fraction of the peak error (0.02).
    hold_fraction : float
        The response must stay in the band over this last fraction of the
        record; a later band exit means "not settled" (``settled`` False,
        settling time ``inf``, JSON ``null``), not a settling time.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 2:
        raise ArgumentError(f"step_metrics(t, y): expected two 1-D arrays of the same length >= 2, got {t.shape} "
                            f"and {y.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        # decreasing times would give a negative rise time, repeated ones a division by zero
        raise ArgumentError("step_metrics(t): expected finite, strictly increasing times")
    if not np.all(np.isfinite(y)):
        raise ArgumentError("step_metrics(y): the response holds non-finite values (the simulation diverged)")
    yf = float(y[-1]) if yfinal is None else float(yfinal)
    target = yf if target is None else float(target)
    e = np.abs(y - yf)
    emax = float(e.max())
    ipk = int(np.argmax(np.abs(y)))
    peak, tpk = float(abs(y[ipk])), float(t[ipk])
    if peak <= ZERO_RESPONSE_TOL and target == 0.0:
        return _zero_response(peak, yf, target)
    # A channel commanded to 0 (an off-diagonal pair) is zero-final even when a
    # nonlinear plant leaves a small residue: overshoot relative to it is undefined.
    zero_final = target == 0.0 or abs(yf) <= ZERO_FINAL_RTOL * max(peak, 1e-300)
    if emax == 0.0:
        ts, settled = float(t[0]), True
    else:
        level = threshold * emax
        outside = np.nonzero(e > level)[0]
        k = int(outside[-1])
        if k == t.size - 1:
            ts, settled = float("inf"), False
        else:
            ts, settled = float(_crossing(t[k], t[k + 1], e[k], e[k + 1], level)), True
            if ts > t[-1] - hold_fraction * (t[-1] - t[0]):
                ts, settled = float("inf"), False  # the record ends too soon to tell
    if zero_final:
        os_pct, tr = 0.0, None
    else:
        os_pct = max(0.0, 100.0 * (float(np.max(np.sign(yf) * y)) - abs(yf)) / abs(yf))
        tr = _rise_time(t, np.sign(yf) * y, abs(yf))
    return StepMetrics(overshoot_pct=os_pct, settling_time_s=ts, rise_time_s=tr, peak=peak, peak_time_s=tpk,
                       final_value=yf, steady_state_error=abs(yf - target), settled=settled)


def _rise_time(t, y, yf):
    lo, hi = 0.1 * yf, 0.9 * yf
    i_lo = np.nonzero(y >= lo)[0]
    i_hi = np.nonzero(y >= hi)[0]
    if i_lo.size == 0 or i_hi.size == 0:
        return None

    def cross(i, level):
        if i == 0:
            return float(t[0])
        return float(_crossing(t[i - 1], t[i], y[i - 1], y[i], level))

    return cross(int(i_hi[0]), hi) - cross(int(i_lo[0]), lo)


class ExactStepResponse:
    """The exact step response of ``xdot = A x + B r``, ``y = C x``, x(0) = 0.

    ``y(t) = C A^-1 (e^{A t} - I) B``, evaluated through the modal
    decomposition ``A = V diag(lam) V^-1`` when A is diagonalizable (well
    conditioned V), otherwise through ``expm`` on an augmented matrix.
    """

    def __init__(self, A, B, C):
        self.A = np.asarray(A, dtype=float)
        self.B = np.asarray(B, dtype=float)
        self.C = np.asarray(C, dtype=float)
        lam, V = np.linalg.eig(self.A)
        self.lam = lam
        self.modal = np.linalg.cond(V) < 1e8 and np.all(np.abs(lam) > 1e-12)
        if self.modal:
            Vi = np.linalg.inv(V)
            self._CV = self.C @ V  # (p, n)
            self._ViB = Vi @ self.B  # (n, m)
        self.final = -self.C @ np.linalg.solve(self.A, self.B) if np.all(np.abs(lam) > 1e-12) else None

    def __call__(self, t) -> np.ndarray:
        """y at times t: array of shape (len(t), p, m)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.modal:
            # (e^{lam t} - 1) / lam per mode, then C V diag(.) V^-1 B
            f = np.expm1(np.outer(t, self.lam)) / self.lam  # (T, n)
            y = np.einsum("pn,tn,nm->tpm", self._CV, f, self._ViB)
            return y.real
        n, m = self.A.shape[0], self.B.shape[1]
        M = np.zeros((n + m, n + m))
        M[:n, :n] = self.A
        M[:n, n:] = self.B
        out = np.empty((t.size, self.C.shape[0], m))
        for i, ti in enumerate(t):
            from scipy.linalg import expm

            out[i] = self.C @ expm(M * ti)[:n, n:]
        return out

    def decay_rate(self) -> float:
        """Slowest decay rate, min(-Re lam) [1/s]; <= 0 means it never settles."""
        return float(np.min(-self.lam.real))

    def horizon(self, factor: float = 16.0) -> float:
        """A time by which every mode has decayed by e^-factor (~1e-7)."""
        s = self.decay_rate()
        if s <= 0:
            slow = self.lam[np.argmax(self.lam.real)]
            raise SimulationError(
                f"closed loop: not asymptotically stable (pole {slow:.6g}); its step response does not settle, "
                "so it has no settling time or overshoot"
            )
        return factor / s


def exact_step_metrics(A, B, C, targets=None, *, n_grid: int = 4000, threshold: float = SETTLING_THRESHOLD):
    """Metrics of every input-output pair of the exact step response.

    The settling time is the root (brentq) of ``|y - yfinal| = band`` after the
    last grid sample outside the band, the peak is refined by a bounded scalar
    search, and the horizon is chosen from the slowest mode so the window can
    never be what decides the settling time.

    Returns
    -------
    dict
        ``(input, output)`` numbered from 1 -> :class:`StepMetrics`.
    """
    A, B, C = state_space(A, B, C, where="exact_step_metrics")
    if n_grid < 2:
        raise ArgumentError(f"exact_step_metrics(n_grid): expected a grid of at least 2 times, got {n_grid}")
    if targets is not None:
        targets = array(targets, (C.shape[0], B.shape[1]), "exact_step_metrics(targets)",
                        "finite targets, outputs x inputs")
    resp = ExactStepResponse(A, B, C)
    T = resp.horizon()
    t = np.linspace(0.0, T, n_grid)
    Y = resp(t)
    yfin = resp.final
    p, m = Y.shape[1], Y.shape[2]
    out = {}
    for j in range(m):
        for i in range(p):
            yf = float(yfin[i, j])
            target = None if targets is None else float(targets[i, j])

            def y_of(s, i=i, j=j):
                return float(resp(s)[0, i, j])

            peak = float(np.max(np.abs(Y[:, i, j])))
            if peak <= ZERO_RESPONSE_TOL and target in (None, 0.0):
                out[(j + 1, i + 1)] = _zero_response(peak, yf, target)
                continue
            out[(j + 1, i + 1)] = _refine(t, Y[:, i, j], yf, target, y_of, threshold)
    return out


def _refine(t, y, yf, target, y_of, threshold):
    from scipy.optimize import (  # 0.5 s to import: only where refined
        brentq,
        minimize_scalar,
    )

    e = np.abs(y - yf)
    # the peak error, refined around its grid maximum
    k = int(np.argmax(e))
    emax = float(e[k])
    if 0 < k < t.size - 1:
        r = minimize_scalar(lambda s: -abs(y_of(s) - yf), bounds=(t[k - 1], t[k + 1]), method="bounded",
                            options={"xatol": 1e-12})
        emax = max(emax, -float(r.fun))
    ipk = int(np.argmax(np.abs(y)))
    peak, tpk = float(abs(y[ipk])), float(t[ipk])
    if 0 < ipk < t.size - 1:
        r = minimize_scalar(lambda s: -abs(y_of(s)), bounds=(t[ipk - 1], t[ipk + 1]), method="bounded",
                            options={"xatol": 1e-12})
        if -r.fun > peak:
            peak, tpk = float(-r.fun), float(r.x)
    level = threshold * emax
    outside = np.nonzero(e > level)[0]
    if outside.size == 0:
        ts = 0.0
    else:
        kk = int(outside[-1])
        if kk == t.size - 1:
            raise ValueError("horizon too short for the settling time")  # cannot happen: horizon from decay
        ts = float(brentq(lambda s: abs(y_of(s) - yf) - level, t[kk], t[kk + 1], xtol=1e-13))
    zero_final = target == 0.0 or abs(yf) <= ZERO_FINAL_RTOL * max(peak, 1e-300)
    if zero_final:
        os_pct, tr = 0.0, None
    else:
        sgn = np.sign(yf)
        ymax = float(np.max(sgn * y))
        kmax = int(np.argmax(sgn * y))
        if 0 < kmax < t.size - 1:
            r = minimize_scalar(lambda s: -sgn * y_of(s), bounds=(t[kmax - 1], t[kmax + 1]), method="bounded",
                                options={"xatol": 1e-12})
            ymax = max(ymax, -float(r.fun))
        os_pct = max(0.0, 100.0 * (ymax - abs(yf)) / abs(yf))
        tr = _rise_time(t, sgn * y, abs(yf))
    tgt = yf if target is None else target
    return StepMetrics(overshoot_pct=os_pct, settling_time_s=ts, rise_time_s=tr, peak=peak, peak_time_s=tpk,
                       final_value=yf, steady_state_error=abs(yf - tgt), settled=True)
