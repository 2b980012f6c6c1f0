"""State feedback vs the observer-based compensator (the report's Fig5), honestly labelled.

Four responses per input-output pair:

``sf``
    State feedback, Drake diagram.
``obc``
    Eq20: Drake's ``LuenbergerObserver`` in the diagram, x_hat(0) = x(0).  By
    the separation principle the estimation error is never excited and the
    response equals ``sf`` exactly.
``obc_estimation_error``
    Eq20 with an initial estimation error (``design.estimation_error``): the
    error decays at the observer poles and shows the observer's real cost.
``obc_report_code``
    The report's code matrix ``A_aug = [[A - BK, -BK], [LC, A - LC]]``,
    ``B_aug = [B; 0] inv(dcgain)`` as plain linear algebra (report erratum E2, docs/report-errata.md):
    neither Eq20 nor its (x, e) form, and the source of the printed 1.5x
    slowdown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.controller import Compensator
from ..design.placement import prescaler
from ..model.linearize import LinearModel
from ..systems.diagrams import MakeReportDiagram
from .metrics import PAIRS, exact_step_metrics
from .simulate import DiagramMetrics, simulate_all


def report_code_matrices(A, B, C, *, K, L):
    """The report's (erroneous) augmented system and its prescaled input matrix.

    Returns
    -------
    A_aug, B_aug_scaled, C_aug : ndarray
    """
    A, B, C, K, L = (np.asarray(v, dtype=float) for v in (A, B, C, K, L))
    n, m = B.shape
    A_aug = np.block([[A - B @ K, -B @ K], [L @ C, A - L @ C]])
    B_aug = np.vstack([B, np.zeros((n, m))])
    C_aug = np.hstack([C, np.zeros_like(C)])
    G_aug = prescaler(A_aug, B_aug, C_aug)
    return A_aug, B_aug @ G_aug, C_aug


def eq20_matrices(A, B, C, *, K, L, G):
    """Eq20: [[A, -BK], [LC, A - BK - LC]], input [BG; BG], output [C 0]."""
    A, B, C, K, L, G = (np.asarray(v, dtype=float) for v in (A, B, C, K, L, G))
    A20 = np.block([[A, -B @ K], [L @ C, A - B @ K - L @ C]])
    B20 = np.vstack([B @ G, B @ G])
    return A20, B20, np.hstack([C, np.zeros_like(C)])


@dataclass(kw_only=True)
class Comparison:
    sf: DiagramMetrics
    obc: DiagramMetrics
    obc_error: DiagramMetrics
    report_code: dict
    report_code_eigenvalues: np.ndarray
    estimation_error: tuple
    diagrams: dict  # name -> ControlDiagram of the SF and OBC runs

    def payload(self) -> dict:
        rows = []
        for (i, j) in PAIRS:
            rows.append({
                "input": i,
                "output": j,
                "sf_settling_time_s": self.sf.metrics[(i, j)].settling_time_s,
                "obc_settling_time_s": self.obc.metrics[(i, j)].settling_time_s,
                "obc_estimation_error_settling_time_s": self.obc_error.metrics[(i, j)].settling_time_s,
                "obc_report_code_settling_time_s": self.report_code[(i, j)].settling_time_s,
            })
        return {"pairs": rows, "estimation_error": list(self.estimation_error)}


def compare(model: LinearModel, comp: Compensator, estimation_error, t_final: float = 8.0,
            *, log_period: float = 1e-3, simulator_config=None) -> Comparison:
    """Run the four variants on the linear ``model`` (see the module docstring)."""
    sf_d = MakeReportDiagram("sf", model, comp, plant="linear")
    obc_d = MakeReportDiagram("obc", model, comp, plant="linear")
    kw = dict(simulator_config=simulator_config, log_period=log_period)
    sf = simulate_all(sf_d, 1.0, t_final, **kw)
    obc = simulate_all(obc_d, 1.0, t_final, **kw)
    obc_err = simulate_all(obc_d, 1.0, t_final, estimation_error=estimation_error, **kw)
    A_aug, B_aug, C_aug = report_code_matrices(model.A, model.B, model.C, K=comp.sf.K, L=comp.L)
    code = exact_step_metrics(A_aug, B_aug, C_aug, np.eye(3))
    return Comparison(sf=sf, obc=obc, obc_error=obc_err, report_code=code,
                      report_code_eigenvalues=np.linalg.eigvals(A_aug), estimation_error=tuple(estimation_error),
                      diagrams={sf_d.name: sf_d, obc_d.name: obc_d})
