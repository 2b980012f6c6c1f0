"""The report's alpha search over the pole pattern -alpha_k +- j w_k.

For each combination of (alpha1, alpha2, alpha3) on the grid: place K, compute
G, and measure the 9 reference-to-output step responses of the closed loop.
A pair *meets the spec* when overshoot <= max and settling time <= max.  The
best combination has the most pairs meeting it; ties go to the smallest
``mean overshoot + mean settling time`` (then to the first in grid order, as
MATLAB's ``min`` does).  Ranges, criteria and scoring come from the ``search``
section of the configuration and default to the report's.
"""

from __future__ import annotations

import csv
import math
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .design import PLACEMENT, check_controllable, design_state_feedback, pole_imaginary_parts, report_poles
from .errors import DesignError
from .fileio import atomic_open
from .metrics import exact_step_metrics

PAIRS = [(i, j) for i in range(1, 4) for j in range(1, 4)]  # (input, output)


def colon_range(start: float, stop: float, step: float, name: str) -> np.ndarray:
    """MATLAB's ``start:step:stop`` (values rounded to 12 digits so 3:0.1:5 has 21 exact-looking values).

    Raises
    ------
    DesignError
        For a non-positive step or an empty range.
    """
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)):
        raise DesignError(f"{name}: expected finite start, stop, step; got {start}, {stop}, {step}")
    if step <= 0:
        raise DesignError(f"{name}: expected a step > 0, got {step}")
    if stop < start:
        raise DesignError(f"{name}: empty search range {start}:{step}:{stop}; expected stop >= start")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    return np.round(start + step * np.arange(n), 12)


@dataclass(frozen=True)
class SearchConfig:
    """The ``search`` section.

    Attributes
    ----------
    alpha1, alpha2, alpha3 : tuple (start, stop, step)
        MATLAB-style ranges [1/s]; the report's 3:0.1:5, 6:0.1:8, 6:0.1:8.
    max_overshoot_pct : float
        Spec on overshoot [%] (5).
    max_settling_time_s : float
        Spec on the 2 % settling time [s] (3).
    """

    alpha1: tuple = (3.0, 5.0, 0.1)
    alpha2: tuple = (6.0, 8.0, 0.1)
    alpha3: tuple = (6.0, 8.0, 0.1)
    max_overshoot_pct: float = 5.0
    max_settling_time_s: float = 3.0
    FIELDS = ("alpha1", "alpha2", "alpha3", "max_overshoot_pct", "max_settling_time_s")

    def grids(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(colon_range(*getattr(self, f"alpha{k}"), f"search.alpha{k}") for k in (1, 2, 3))

    @classmethod
    def from_mapping(cls, data) -> "SearchConfig":
        from .parameters import _check_keys, _number

        data = dict(_check_keys(data or {}, cls.FIELDS, "search"))
        kw = {}
        for k in ("alpha1", "alpha2", "alpha3"):
            if k in data:
                v = data[k]
                if not isinstance(v, (list, tuple)) or len(v) != 3:
                    raise DesignError(f"search.{k}: expected [start, stop, step], got {v!r}")
                kw[k] = tuple(_number(x, f"search.{k}[{i}]") for i, x in enumerate(v))
        for k in ("max_overshoot_pct", "max_settling_time_s"):
            if k in data:
                x = _number(data[k], f"search.{k}")
                if x <= 0:
                    raise DesignError(f"search.{k}: expected a value > 0, got {x}")
                kw[k] = x
        cfg = cls(**kw)
        cfg.grids()  # validate the ranges now, before any numerics
        return cfg


@dataclass
class Evaluation:
    """One combination's result."""

    alpha: tuple
    metrics: dict  # (input, output) -> StepMetrics
    count: int
    score: float
    mean_overshoot: float
    mean_settling: float


def score_rows(os_, ts, max_os: float, max_ts: float):
    """Per combination (rows of 9 pairs): pairs meeting the spec, score, mean overshoot, mean settling time."""
    count = np.sum((os_ <= max_os) & (ts <= max_ts), axis=-1)
    mo, ms = os_.mean(axis=-1), ts.mean(axis=-1)
    return count, mo + ms, mo, ms


def score_metrics(metrics: dict, spec: SearchConfig) -> tuple[int, float, float, float]:
    """(pairs meeting the spec, score, mean overshoot, mean settling time) of one combination."""
    os_ = np.array([metrics[p].overshoot_pct for p in PAIRS])
    ts = np.array([metrics[p].settling_time_s for p in PAIRS])
    count, score, mo, ms = score_rows(os_, ts, spec.max_overshoot_pct, spec.max_settling_time_s)
    return int(count), float(score), float(mo), float(ms)


def evaluate_straightforward(A, B, C, alpha, imag, dt: float | None = 1e-3, horizon: float | None = None) -> dict:
    """The straightforward loop body: ``control.place``, the closed loop, ``step_response``, metrics.

    The reference the fast path is measured against.  The response is sampled
    every ``dt`` up to ``horizon`` (default: 16 / slowest decay rate, where
    every mode is down by e^-16), the final value is the closed loop's DC gain,
    and the metrics interpolate between samples (:func:`metrics.step_metrics`).
    ``dt=None`` takes python-control's own time vector instead (as MATLAB's
    ``step`` picks one): faster, and less accurate.
    """
    import control

    from .metrics import step_metrics

    poles = report_poles(alpha, imag)
    K = np.asarray(control.place(A, B, poles))
    Acl = A - B @ K
    G = np.linalg.inv(np.asarray(control.dcgain(control.ss(Acl, B, C, 0))))
    sys = control.ss(Acl, B @ G, C, 0)
    yf = np.asarray(control.dcgain(sys))
    if dt is None:
        resp = control.step_response(sys)
        t = np.asarray(resp.time)
    else:
        if horizon is None:
            horizon = 16.0 / float(np.min(-np.linalg.eigvals(Acl).real))
        t = np.arange(0.0, horizon + dt / 2, dt)
        resp = control.step_response(sys, T=t)
    Y = np.asarray(resp.outputs)  # (out, in, T)
    out = {}
    for (i, j) in PAIRS:
        out[(i, j)] = step_metrics(t, Y[j - 1, i - 1], target=1.0 if i == j else 0.0, yfinal=float(yf[j - 1, i - 1]))
    return out


def evaluate_exact(A, B, C, alpha, imag) -> dict:
    """Metrics of one combination from the exact closed-loop response."""
    sf = design_state_feedback(A, B, C, report_poles(alpha, imag), alpha=alpha)
    Acl, Br = sf.closed_loop(A, B)
    return exact_step_metrics(Acl, Br, C, np.eye(C.shape[0]))


@dataclass
class SearchResult:
    """The search's outcome.

    Attributes
    ----------
    best : Evaluation
    meets_all : bool
        True when the best combination meets the spec on all 9 pairs.
    on_boundary : list of str
        Which alphas of the best combination sit on an edge of their range.
    n_combinations : int
    csv_path : Path or None
    placement : str
    message : str
    """

    best: Evaluation
    meets_all: bool
    on_boundary: list
    n_combinations: int
    imag: np.ndarray
    K: np.ndarray
    G: np.ndarray
    poles: np.ndarray
    csv_path: Path | None = None
    placement: str = PLACEMENT
    message: str = ""
    landscape: dict = field(default_factory=dict)

    def payload(self) -> dict:
        """The ``arm-drake search --json`` object."""
        return {
            "best_alpha": list(self.best.alpha),
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "K": self.K,
            "G": self.G,
            "count_meeting": self.best.count,
            "score": self.best.score,
            "on_boundary": bool(self.on_boundary),
            "boundary_alphas": self.on_boundary,
            "meets_all": self.meets_all,
            "n_combinations": self.n_combinations,
            "placement": self.placement,
            "message": self.message,
            "pairs": [
                {"input": i, "output": j, "overshoot_pct": self.best.metrics[(i, j)].overshoot_pct,
                 "settling_time_s": self.best.metrics[(i, j)].settling_time_s}
                for (i, j) in PAIRS
            ],
        }


CSV_HEADER = ["alpha1", "alpha2", "alpha3", "count_meeting", "score", "mean_overshoot_pct", "mean_settling_time_s"] + [
    f"{kind}_{i}{j}" for (i, j) in PAIRS for kind in ("overshoot_pct", "settling_s")
]


def _csv_row(ev: Evaluation) -> list:
    row = [*ev.alpha, ev.count, ev.score, ev.mean_overshoot, ev.mean_settling]
    for p in PAIRS:
        row += [ev.metrics[p].overshoot_pct, ev.metrics[p].settling_time_s]
    return row


def combinations(spec: SearchConfig) -> Iterator[tuple]:
    g1, g2, g3 = spec.grids()
    for a1 in g1:
        for a2 in g2:
            for a3 in g3:
                yield (float(a1), float(a2), float(a3))


def search(model, spec: SearchConfig | None = None, csv_path: str | Path | None = None, progress: bool = False,
           fast: bool = True, workers: int | None = None) -> SearchResult:
    """The report's alpha search: the batched fast path by default, the plain loop with ``fast=False``.

    Both use the same placement (scipy's Tits-Yang) and the same metric
    definitions; tests and ``benchmarks/search.py`` show they agree.
    """
    if fast:
        from .fastsearch import run_fast_search

        return run_fast_search(model, spec, csv_path, progress, workers)
    return run_search(model, spec, csv_path, progress)


def run_search(model, spec: SearchConfig | None = None, csv_path: str | Path | None = None,
               progress: bool = False, evaluate: Callable | None = None) -> SearchResult:
    """Search the alpha grid on ``model`` (a LinearModel).

    Parameters
    ----------
    model : LinearModel
    spec : SearchConfig, optional
        Defaults to the report's ranges and criteria.
    csv_path : path, optional
        Where to write the full table (written whole or not at all).
    progress : bool
        Show a progress bar (tqdm, on stderr).
    evaluate : callable, optional
        ``evaluate(A, B, C, alpha, imag) -> metrics``; default exact responses.

    Raises
    ------
    DesignError
        For an empty range, or a model whose poles cannot be placed.
    """
    spec = spec or SearchConfig()
    g1, g2, g3 = spec.grids()
    n = g1.size * g2.size * g3.size
    imag = pole_imaginary_parts(model.A)
    evaluate = evaluate or evaluate_exact
    # Checks that do not depend on alpha run once, before the loop.
    check_controllable(model.A, model.B)
    best: Evaluation | None = None
    landscape = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc="alpha search", unit="comb", mininterval=0.5)
    with ExitStack() as stack:
        writer = None
        if csv_path is not None:
            csv_path = Path(csv_path)
            writer = csv.writer(stack.enter_context(atomic_open(csv_path, "w", newline="")))
            writer.writerow(CSV_HEADER)
        if bar is not None:
            stack.callback(bar.close)
        for alpha in combinations(spec):
            metrics = evaluate(model.A, model.B, model.C, alpha, imag)
            count, score, mo, ms = score_metrics(metrics, spec)
            ev = Evaluation(alpha, metrics, count, score, mo, ms)
            landscape[alpha] = (count, score)
            if writer is not None:
                writer.writerow(_csv_row(ev))
            if best is None or count > best.count or (count == best.count and score < best.score):
                best = ev
            if bar is not None:
                bar.update(1)
    return _finish(model, spec, best, n, imag, csv_path, landscape)


def _finish(model, spec, best, n, imag, csv_path, landscape) -> SearchResult:
    grids = spec.grids()
    on_boundary = []
    for k, (a, g) in enumerate(zip(best.alpha, grids)):
        if g.size > 1 and (np.isclose(a, g[0]) or np.isclose(a, g[-1])):
            on_boundary.append(f"alpha{k + 1}={a:g} on the {'lower' if np.isclose(a, g[0]) else 'upper'} bound")
    meets_all = best.count == len(PAIRS)
    if meets_all:
        msg = f"best alpha {best.alpha} meets the spec on all {len(PAIRS)} pairs"
    else:
        msg = (f"no combination meets the spec on all {len(PAIRS)} pairs; the closest, {best.alpha}, "
               f"meets it on {best.count}")
    if on_boundary:
        msg += "; the best lies on the boundary of the search box (" + ", ".join(on_boundary) + \
               "): the box, not the criteria, chose it"
    sf = design_state_feedback(model.A, model.B, model.C, report_poles(best.alpha, imag), alpha=best.alpha)
    return SearchResult(best, meets_all, on_boundary, n, imag, sf.K, sf.G, sf.poles, csv_path, PLACEMENT, msg,
                        landscape)
