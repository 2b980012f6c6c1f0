"""The report's alpha search: grid, scoring, result and CSV layout (shared by both search paths).

For each combination of (alpha1, alpha2, alpha3) on the grid: place K, compute
G, and measure the 9 reference-to-output step responses of the closed loop.
A pair *meets the spec* when overshoot <= max and settling time <= max.  The
best combination has the most pairs meeting it; ties go to the smallest
``mean overshoot + mean settling time`` (then to the first in grid order, as
MATLAB's ``min`` does).  Ranges, criteria and scoring come from the ``search``
section of the configuration and default to the report's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from ..config import Search
from ..design.placement import PLACEMENT
from ..errors import DesignError
from ..experiments.metrics import PAIRS

#: The ``search`` section's schema, under its earlier name.
SearchConfig = Search


@dataclass(kw_only=True)
class Evaluation:
    """One combination's result.

    Attributes
    ----------
    alpha : tuple of 3 float
    count, score, mean_overshoot, mean_settling
        As :func:`score_rows` defines them.
    overshoot, settling : ndarray (9,)
        Per pair in :data:`PAIRS` order [%, s].
    metrics : dict
        Full :class:`~arm_drake.experiments.metrics.StepMetrics` per pair,
        computed on first use by ``metrics_of`` when not given.
    """

    alpha: tuple
    count: int
    score: float
    mean_overshoot: float
    mean_settling: float
    overshoot: np.ndarray
    settling: np.ndarray
    metrics_of: Callable[[], dict] | None = field(default=None, repr=False)

    @cached_property
    def metrics(self) -> dict:
        return self.metrics_of()

    @classmethod
    def from_metrics(cls, alpha, metrics: dict, spec) -> "Evaluation":
        os_ = np.array([metrics[p].overshoot_pct for p in PAIRS])
        ts = np.array([metrics[p].settling_time_s for p in PAIRS])
        count, score, mo, ms = score_rows(os_, ts, spec.max_overshoot_pct, spec.max_settling_time_s)
        ev = cls(alpha=tuple(alpha), count=int(count), score=float(score), mean_overshoot=float(mo),
                 mean_settling=float(ms), overshoot=os_, settling=ts)
        ev.__dict__["metrics"] = metrics
        return ev


def score_rows(os_, ts, max_os: float, max_ts: float):
    """Per combination (rows of 9 pairs): pairs meeting the spec, score, mean overshoot, mean settling time."""
    count = np.sum((os_ <= max_os) & (ts <= max_ts), axis=-1)
    mo, ms = os_.mean(axis=-1), ts.mean(axis=-1)
    return count, mo + ms, mo, ms


@dataclass(kw_only=True)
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
    skipped : dict
        Reason -> number of combinations that could not be evaluated (their
        poles cannot be placed); they take no part in the ranking and their
        CSV rows hold ``nan``.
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
    skipped: dict = field(default_factory=dict)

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
            "n_skipped": sum(self.skipped.values()),
            "skipped": dict(self.skipped),
            "placement": self.placement,
            "message": self.message,
            "pairs": [
                {"input": i, "output": j, "overshoot_pct": float(self.best.overshoot[k]),
                 "settling_time_s": float(self.best.settling[k]), "settled": bool(np.isfinite(self.best.settling[k]))}
                for k, (i, j) in enumerate(PAIRS)
            ],
        }


CSV_HEADER = ["alpha1", "alpha2", "alpha3", "count_meeting", "score", "mean_overshoot_pct", "mean_settling_time_s"] + [
    f"{kind}_{i}{j}" for (i, j) in PAIRS for kind in ("overshoot_pct", "settling_s")
]


def csv_row(ev: Evaluation) -> list:
    row = [*ev.alpha, ev.count, ev.score, ev.mean_overshoot, ev.mean_settling]
    for o, t in zip(ev.overshoot, ev.settling):
        row += [float(o), float(t)]
    return row


def combinations(spec: SearchConfig) -> Iterator[tuple]:
    g1, g2, g3 = spec.grids()
    for a1 in g1:
        for a2 in g2:
            for a3 in g3:
                yield (float(a1), float(a2), float(a3))




def skipped_text(skipped: dict) -> str:
    """``"12 combination(s) skipped: <reason> (12)"``, or empty."""
    if not skipped:
        return ""
    n = sum(skipped.values())
    return f"{n} combination(s) skipped, their poles cannot be placed: " + "; ".join(
        f"{reason} ({count})" for reason, count in sorted(skipped.items(), key=lambda kv: -kv[1]))


def skip_reason(exc: Exception) -> str:
    """The reason of a refused combination, without the pole values (so equal reasons count together)."""
    text = str(exc)
    head, _, rest = text.partition(": ")
    if head == "poles" and " is repeated " in rest:
        return "a pole is repeated more often than there are inputs"
    return text


def finish(spec, best: Evaluation | None, n: int, imag, *, csv_path, landscape, K, G, poles,
           placement: str = PLACEMENT, skipped: dict | None = None) -> SearchResult:
    """The :class:`SearchResult` of a finished search (boundary check and message).

    Raises
    ------
    DesignError
        When every combination was skipped.
    """
    skipped = dict(skipped or {})
    if best is None:
        raise DesignError(f"search: no combination could be evaluated; {skipped_text(skipped)}")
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
    if skipped:
        msg += "; " + skipped_text(skipped)
    return SearchResult(best=best, meets_all=meets_all, on_boundary=on_boundary, n_combinations=n,
                        imag=np.asarray(imag), K=np.asarray(K), G=np.asarray(G), poles=np.asarray(poles),
                        csv_path=csv_path, placement=placement, message=msg, landscape=landscape, skipped=skipped)
