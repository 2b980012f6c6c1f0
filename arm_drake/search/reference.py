"""The straightforward search: one ``control.place`` and one closed loop per combination.

The reference the batched path (:mod:`.batched`) is measured against, and the
path ``arm-drake search --slow`` takes.
"""

from __future__ import annotations

import csv
from contextlib import ExitStack
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np

from ..design.decoupling import design_decoupling
from ..design.placement import (
    check_controllable,
    design_state_feedback,
    pole_imaginary_parts,
    report_poles,
)
from ..errors import DesignError
from ..experiments.metrics import PAIRS, exact_step_metrics, step_metrics
from ..fileio import atomic_open
from .grid import (
    CSV_HEADER,
    Evaluation,
    SearchConfig,
    SearchResult,
    combinations,
    csv_row,
    finish,
    skip_reason,
)


def evaluate_straightforward(A, B, C, alpha, *, imag, dt: float | None = 1e-3, horizon: float | None = None) -> dict:
    """The straightforward loop body: ``control.place``, the closed loop, ``step_response``, metrics.

    The reference the fast path is measured against.  The response is sampled
    every ``dt`` up to ``horizon`` (default: 16 / slowest decay rate, where
    every mode is down by e^-16), the final value is the closed loop's DC gain,
    and the metrics interpolate between samples (:func:`metrics.step_metrics`).
    ``dt=None`` takes python-control's own time vector instead (as MATLAB's
    ``step`` picks one): faster, and less accurate.
    """
    import control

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


def design_for(A, B, C, alpha, *, imag, placement: str = "robust"):
    """The search's state feedback for one combination: robust (Tits-Yang) or decoupling placement."""
    if placement == "decoupling":
        return design_decoupling(A, B, C, report_poles(alpha, imag), alpha=alpha)
    return design_state_feedback(A, B, C, report_poles(alpha, imag), alpha=alpha)


def evaluate_exact(A, B, C, alpha, *, imag, placement: str = "robust") -> dict:
    """Metrics of one combination from the exact closed-loop response."""
    sf = design_for(A, B, C, alpha, imag=imag, placement=placement)
    Acl, Br = sf.closed_loop(A, B)
    return exact_step_metrics(Acl, Br, C, np.eye(C.shape[0]))


def run_search(model, spec: SearchConfig | None = None, csv_path: str | Path | None = None,
               progress: bool = False, *, evaluate: Callable | None = None) -> SearchResult:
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
        ``evaluate(A, B, C, alpha, imag) -> metrics``; default exact responses
        with the spec's ``placement``.

    Combinations whose poles cannot be placed are skipped and counted
    (``result.skipped``), not fatal.

    Raises
    ------
    DesignError
        For an uncontrollable model, or when no combination can be placed.
    """
    spec = spec or SearchConfig()
    g1, g2, g3 = spec.grids()
    n = g1.size * g2.size * g3.size
    imag = pole_imaginary_parts(model.A)
    placement = spec.placement
    evaluate = evaluate or partial(evaluate_exact, placement=placement)
    # Checks that do not depend on alpha run once, before the loop.
    check_controllable(model.A, model.B)
    best: Evaluation | None = None
    landscape = {}
    skipped: dict = {}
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
            if bar is not None:
                bar.update(1)
            try:
                metrics = evaluate(model.A, model.B, model.C, alpha, imag=imag)
            except DesignError as exc:  # this pole set cannot be placed: count it, go on
                reason = skip_reason(exc)
                skipped[reason] = skipped.get(reason, 0) + 1
                landscape[alpha] = (0, float("nan"))
                if writer is not None:
                    writer.writerow([*alpha] + [float("nan")] * (len(CSV_HEADER) - 3))
                continue
            ev = Evaluation.from_metrics(alpha, metrics, spec)
            landscape[alpha] = (ev.count, ev.score)
            if writer is not None:
                writer.writerow(csv_row(ev))
            if best is None or ev.count > best.count or (ev.count == best.count and ev.score < best.score):
                best = ev
    if best is None:
        return finish(spec, None, n, imag, csv_path=csv_path, landscape=landscape, K=None, G=None, poles=None,
                      skipped=skipped)
    sf = design_for(model.A, model.B, model.C, best.alpha, imag=imag, placement=placement)
    return finish(spec, best, n, imag, csv_path=csv_path, landscape=landscape, K=sf.K, G=sf.G, poles=sf.poles,
                  placement=sf.placement, skipped=skipped)


