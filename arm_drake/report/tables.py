"""Readable tables, JSON payloads and atomically written output files."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..design.analysis import Analysis, analyze
from ..fileio import atomic_open
from ..model.linearize import LinearModel


def format_matrix(M, name: str = "", fmt: str = "{:>11.6g}") -> str:
    """A matrix as aligned text rows, with an optional title line."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    rows = ["  ".join(fmt.format(0.0 if v == 0 else v) for v in row) for row in M]
    head = [f"{name} ({M.shape[0]}x{M.shape[1]})"] if name else []
    return "\n".join(head + ["  " + r for r in rows])


#: Width of a plain-text table where ``COLUMNS`` does not say (characters).
DEFAULT_WIDTH = 100
#: A header wraps onto lines of at least this many characters (or its longest word).
MIN_HEADER_WIDTH = 10


def terminal_width() -> int:
    """``COLUMNS`` if it is a whole number >= 40, else :data:`DEFAULT_WIDTH`."""
    try:
        width = int(os.environ.get("COLUMNS", ""))
    except ValueError:
        return DEFAULT_WIDTH
    return width if width >= 40 else DEFAULT_WIDTH


def format_table(headers: Sequence[str], rows: Iterable[Sequence[Any]], markdown: bool = False, *,
                 max_width: int | None = None) -> str:
    """A plain-text (aligned) or Markdown table.

    A plain-text table fits ``max_width`` characters (default
    :func:`terminal_width`): long headers wrap onto several lines, and a table
    still too wide is split into column groups, each repeating the columns that
    name its rows: the fewest leading columns whose values tell every row apart
    (the design, or the design, velocity source and rate of a digital run).

    Examples
    --------
    >>> from arm_drake.report.tables import format_table
    >>> print(format_table(["design", "worst settling time s"], [["lqr", 3.5]], max_width=40))
    design  worst settling time s
    ------  ---------------------
    lqr     3.5
    """
    import textwrap

    rows = [[_cell(c) for c in r] for r in rows]
    headers = list(headers)
    if markdown:
        # a "|" inside a cell (|u - u0|, |f0|) would end the cell: escaped, as GitHub and Python-Markdown read it
        def line(cells):
            return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

        out = [line(headers), "|" + "|".join("---" for _ in headers) + "|"] + [line(r) for r in rows]
        return "\n".join(out)
    max_width = max_width or terminal_width()
    cells = [max((len(r[i]) for r in rows), default=0) for i in range(len(headers))]
    natural = sum(max(len(h), c) for h, c in zip(headers, cells)) + 2 * (len(headers) - 1)
    if natural <= max_width:
        widths = [max(len(h), c) for h, c in zip(headers, cells)]
    else:  # wrap the headers down to their cells (or their longest word)
        widths = [max(c, MIN_HEADER_WIDTH if len(h) > MIN_HEADER_WIDTH else len(h), *(len(w) for w in h.split()))
                  for h, c in zip(headers, cells)]
    key = _key_columns(rows, len(headers))
    if sum(widths[:key]) + 2 * key + max(widths[key:], default=0) > max_width:
        key = 1  # names too wide to repeat beside the widest other column: the first column alone
    groups, current = [], list(range(key))
    for i in range(key, len(headers)):
        if sum(widths[k] for k in current + [i]) + 2 * len(current) > max_width and len(current) > key:
            groups.append(current)
            current = list(range(key))
        current.append(i)
    groups.append(current)
    blocks = []
    for cols in groups:
        wrapped = [textwrap.wrap(headers[i], widths[i]) or [""] for i in cols]
        height = max(len(w) for w in wrapped)
        lines = ["  ".join((w[k] if k < len(w) else "").ljust(widths[i]) for w, i in zip(wrapped, cols)).rstrip()
                 for k in range(height)]
        lines.append("  ".join("-" * widths[i] for i in cols))
        lines += ["  ".join(r[i].ljust(widths[i]) for i in cols).rstrip() for r in rows]
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def _key_columns(rows, n: int) -> int:
    """The fewest leading columns (at least 1) whose values tell the rows apart."""
    for k in range(1, n):
        if len({tuple(r[:k]) for r in rows}) == len(rows):
            return k
    return 1


def merge_identical_rows(headers: Sequence[str], rows: Iterable[Sequence[Any]]) -> tuple[list, list, int]:
    """``(headers, rows, merged)``: rows whose cells after the first agree as printed (6 significant digits)
    kept once, their first cells joined with " = " (``lqr = time_varying_lqr``); ``merged`` counts the rows
    folded into another.

    Examples
    --------
    >>> from arm_drake.report.tables import merge_identical_rows
    >>> merge_identical_rows(["design", "margin"], [["lqr", 0.5], ["pp", 1.0], ["tvlqr", 0.5]])
    (['design', 'margin'], [['lqr = tvlqr', '0.5'], ['pp', '1']], 1)
    """
    kept: dict = {}
    for r in rows:
        cells = [_cell(c) for c in r]
        kept.setdefault(tuple(cells[1:]), []).append(cells[0])
    out = [[" = ".join(names), *rest] for rest, names in kept.items()]
    return list(headers), out, sum(len(names) - 1 for names in kept.values())


def _cell(c: Any) -> str:
    if isinstance(c, float):
        return f"{c:.6g}"
    if isinstance(c, complex):
        return f"{c.real:+.4f}{c.imag:+.4f}j"
    return str(c)


def complex_pairs(values) -> list[list[float]]:
    """Complex numbers as ``[re, im]`` lists (JSON has no complex type)."""
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def _clean(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (np.floating, float)):
        v = float(x)
        if not math.isfinite(v):
            raise ValueError(f"refusing to write a non-finite number ({v}) to JSON")
        return v
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def to_json(payload: Any) -> str:
    """JSON text of ``payload`` (numpy converted; NaN or inf rejected, never written)."""
    return json.dumps(_clean(payload), indent=2, allow_nan=False)


def model_payload(model: LinearModel, analysis: Analysis | None = None) -> dict:
    """The ``arm-drake model --json`` object."""
    analysis = analysis or analyze(model.A, model.B, model.C)
    return {
        "A": model.A,
        "B": model.B,
        "C": model.C,
        "D": model.D,
        "q0": model.q0,
        "v0": model.v0,
        "u0": model.u0,
        "f0": model.f0,
        "eigenvalues": complex_pairs(analysis.eigenvalues),
        "controllability_rank": analysis.controllability_rank,
        "observability_rank": analysis.observability_rank,
        "stability": analysis.stability.classification,
        "source": model.source,
        "at": model.at,
    }


def model_text(model: LinearModel, analysis: Analysis | None = None) -> str:
    """Human-readable report of a linear model and its analysis."""
    analysis = analysis or analyze(model.A, model.B, model.C)
    parts = [
        f"source: {model.source}   at: {model.at}",
        f"  {model.note}",
        "",
        format_table(
            ["", "joint 1", "joint 2", "joint 3"],
            [["q0 [rad]", *model.q0], ["v0 [rad/s]", *model.v0], ["u0 [N m]", *model.u0],
             ["f0 accel [rad/s^2]", *model.f0[3:]]],
        ),
        "",
        format_matrix(model.A, "A"),
        format_matrix(model.B, "B"),
        format_matrix(model.C, "C", "{:>4.0f}"),
        format_matrix(model.D, "D", "{:>4.0f}"),
        "",
        format_table(["#", "eigenvalue"], [[i + 1, complex(e)] for i, e in enumerate(analysis.eigenvalues)]),
        "",
        format_table(
            ["property", "value"],
            [
                ["controllability rank", f"{analysis.controllability_rank} of 6 (SVD, rtol {analysis.rank_rtol:g})"],
                ["observability rank", f"{analysis.observability_rank} of 6 (SVD, rtol {analysis.rank_rtol:g})"],
                ["stability", analysis.stability.classification],
                ["  because", analysis.stability.reason],
                ["equilibrium", "yes" if model.is_equilibrium() else f"no, |f0| = {np.max(np.abs(model.f0)):.4g}"],
            ],
        ),
    ]
    return "\n".join(parts)


def versus_rows(a: LinearModel, b: LinearModel) -> list[list[Any]]:
    """Rows comparing the dynamic blocks of two models (A21, B2, eigenvalues, f0)."""
    ea, eb = analyze(a.A, a.B, a.C).eigenvalues, analyze(b.A, b.B, b.C).eigenvalues
    rows = []
    for i in range(3):
        for j in range(3):
            x, y = a.A[3 + i, j], b.A[3 + i, j]
            rows.append([f"A[{4 + i},{1 + j}]", x, y, y - x])
    for i in range(3):
        for j in range(3):
            x, y = a.B[3 + i, j], b.B[3 + i, j]
            rows.append([f"B[{4 + i},{1 + j}]", x, y, y - x])
    ia = np.sort(np.abs(ea.imag))[::2][::-1]
    ib = np.sort(np.abs(eb.imag))[::2][::-1]
    for k in range(3):
        rows.append([f"|Im eig| {k + 1}", float(ia[k]), float(ib[k]), float(ib[k] - ia[k])])
    for i in range(3):
        rows.append([f"f0 accel {i + 1}", a.f0[3 + i], b.f0[3 + i], b.f0[3 + i] - a.f0[3 + i]])
    return rows


#: Columns of :func:`write_steps_csv`, each naming its unit and convention: ``_dev`` a deviation from the
#: operating point, ``_abs`` an absolute value.
STEPS_CSV_COLUMNS = ("step", "t_s", "y1_dev_rad", "y2_dev_rad", "y3_dev_rad", "u1_abs_Nm", "u2_abs_Nm", "u3_abs_Nm",
                     "u_applied1_abs_Nm", "u_applied2_abs_Nm", "u_applied3_abs_Nm")


def write_steps_csv(res, path) -> Path:
    """The time series of a step simulation as CSV, written whole or not at all.

    One row per sample and step: ``step`` names the step (``input1`` ...),
    ``t_s`` [s], ``y1_dev_rad..y3_dev_rad`` the output's deviation from y0
    [rad], ``u1_abs_Nm..u3_abs_Nm`` the commanded torque [N m] (absolute, the
    hold torque u0 included), ``u_applied1_abs_Nm..`` the torque the plant
    received (after any torque limit) [N m]. Each header names its unit and
    whether it is a deviation (``_dev``) or absolute (``_abs``).

    Parameters
    ----------
    res : DiagramMetrics
        From :func:`arm_drake.simulate_steps`.
    path : path

    Examples
    --------
    >>> import csv, arm_drake as ad
    >>> s = ad.default_scenario()
    >>> res = ad.simulate_steps(ad.build_for(s, "sf", "linear", source="eq15"), s)
    >>> rows = list(csv.DictReader(open(ad.write_steps_csv(res, "steps.csv"))))
    >>> len(rows) == 3 * res.runs[0].t.size, rows[0]["step"], float(rows[-1]["y3_dev_rad"]) > 0.99
    (True, 'input1', True)
    """
    import csv


    with atomic_open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(STEPS_CSV_COLUMNS)
        for run in res.runs:
            block = np.vstack([run.t[None, :], run.y, run.u, run.u_applied]).T
            name = f"input{run.input}"
            w.writerows([name, *(repr(float(v)) for v in row)] for row in block)
    return Path(path)
