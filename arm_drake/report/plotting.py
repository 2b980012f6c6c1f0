"""Figures (matplotlib, Agg): step grids with the spec band, SF vs OBC, search landscape, pole maps.

Each figure is written as PNG and SVG, each file whole or not at all.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..config.schema import Scenario
from ..experiments.metrics import (
    DEFAULT_MAX_FINAL_ERROR_PCT,
    NOT_SETTLED,
    OFF_TARGET,
    ExactStepResponse,
    settling_verdict,
)
from ..experiments.parallel import ProcessPool
from ..experiments.tracking import desired_angles
from ..fileio import write_bytes_atomic
from ..model.kinematics import forward_kinematics
from ..systems.graphviz import export_graphviz


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize, layout=None, **subplot_kw):
    """(figure, axes) of a figure that is only ever written to files: no pyplot, so no GUI backend is involved
    (whatever ``MPLBACKEND`` names) and nothing is kept in pyplot's figure registry."""
    fig = Figure(figsize=figsize, layout=layout)
    return fig, fig.subplots(nrows, ncols, **subplot_kw)


def save_figure(fig, stem: str | Path) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.svg``, the same bytes in every run; returns the paths.

    The SVG's ids come from a fixed hash salt and neither file carries a date
    or a version string.
    """
    stem = Path(stem)
    out = []
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        metadata = {"Date": None, "Creator": None} if ext == "svg" else {"Software": None}
        with matplotlib.rc_context({"svg.hashsalt": "arm_drake"}):
            # a figure with a layout engine (constrained) is laid out already: "tight" would lay it out again
            tight = None if fig.get_layout_engine() is not None else "tight"
            fig.savefig(buf, format=ext, dpi=110, bbox_inches=tight, metadata=metadata)
        out.append(write_bytes_atomic(stem.with_suffix("." + ext), buf.getvalue()))
    return out


def render(jobs, executor=None) -> list[Path]:
    """Draw figure jobs ``(plotting function, args, kwargs)``, each writing its own files; the paths, in the
    jobs' order.

    On ``executor`` (a local process pool) each job is drawn in a worker, side by side: the figures are
    independent, and drawing them is most of a report's serial time. Inline without one, for a single job
    (nothing to overlap), and for any other executor: a Dask cluster's workers would write the files on their
    own machines.
    """
    if not isinstance(executor, ProcessPool) or len(jobs) < 2:
        return [p for fn, args, kwargs in jobs for p in fn(*args, **kwargs)]
    futures = [executor.submit(fn, *args, **kwargs) for fn, args, kwargs in jobs]
    return [p for f in futures for p in f.result()]


def spec_band(ax, target, settle_max, os_max, *, t_end):
    """The spec on a step panel: the 2 % settling band (shaded, its edges drawn), the overshoot limit and the
    settling-time limit (red dotted)."""
    if target != 0:
        ax.axhspan(target * 0.98, target * 1.02, color="tab:green", alpha=0.35, lw=0)
        for edge in (0.98, 1.02):
            ax.axhline(target * edge, color="tab:green", lw=0.7)
        ax.axhline(target * (1 + os_max / 100.0), color="tab:red", lw=0.8, ls=":")
    ax.axvline(settle_max, color="tab:red", lw=0.8, ls=":")
    ax.set_xlim(0, t_end)


#: Line styles of the series of one figure, with colours C0..C9 in turn: 10 series are told apart by colour,
#: and a style set repeats only past that.
STYLES = ["-", "--", "-.", ":"]


def series_style(k: int) -> dict:
    """Colour and line style of a figure's series ``k``: a colour each (matplotlib's C0..C9), the style
    changing with each colour and again after ten."""
    return {"color": f"C{k % 10}", "ls": STYLES[(k + k // 10) % len(STYLES)]}


def legend_outside(fig, axes, *, ncol: int = 4, **kwargs):
    """One legend for the figure, below its panels (outside the data): the labelled lines of ``axes``, each
    label once."""
    handles, labels = [], []
    for ax in np.atleast_1d(axes).flat:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(ncol, len(labels)), fontsize=8,
                   frameon=False, **kwargs)


def step_grid(series: dict, stem, title: str, *, settle_max: float = 3.0, os_max: float = 5.0, metrics=None,
              merge_rtol: float = 1e-6, max_final_error_pct: float = DEFAULT_MAX_FINAL_ERROR_PCT):
    """A 3x3 grid: row = output, column = input.

    Parameters
    ----------
    series : dict
        label -> (t, Y) with Y of shape (T, 3 outputs, 3 inputs).
    metrics : dict, optional
        (input, output) -> StepMetrics of the first series, annotated per panel (a pair that did not settle
        on its target, within ``max_final_error_pct`` % of its step, says so).
    merge_rtol : float
        Series within this of each other (relative to the largest value) are drawn once, named together
        (:func:`merge_close_series`): two identical designs would hide each other.
    """
    series = merge_close_series(series, merge_rtol)
    fig, axes = new_figure(3, 3, figsize=(11, 8.6), sharex=True, layout="constrained")
    t_end = 0
    for k, (label, (t, Y)) in enumerate(series.items()):
        t_end = max(t_end, float(t[-1]))
        for i in range(3):
            for j in range(3):
                axes[j, i].plot(t, Y[:, j, i], lw=1.6, label=label, **series_style(k))
    for i in range(3):
        for j in range(3):
            ax = axes[j, i]
            spec_band(ax, 1.0 if i == j else 0.0, settle_max, os_max, t_end=t_end)
            ax.set_title(f"input {i + 1} -> output {j + 1}", fontsize=9)
            ax.grid(alpha=0.3)
            if metrics is not None:
                m = metrics[(i + 1, j + 1)]
                verdict = settling_verdict(m.settled, 100.0 * m.steady_state_error, max_final_error_pct)
                ts = NOT_SETTLED if verdict == NOT_SETTLED else f"{m.settling_time_s:.3f}s"
                off = (f"\n{OFF_TARGET} ({100.0 * m.steady_state_error:.3g} % off)" if verdict == OFF_TARGET else "")
                ax.text(0.98, 0.05, f"OS {m.overshoot_pct:.3g}%\nTs {ts}{off}",
                        transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
            if j == 2:
                ax.set_xlabel("t [s]")
            if i == 0:
                ax.set_ylabel("output / step [-]")
    legend_outside(fig, axes)
    fig.suptitle(title + f"\n(green: the 2 % settling band; red dotted: {os_max:g} % overshoot and {settle_max:g} s)")
    return save_figure(fig, stem)


def torque_grid(limited: dict, effort, stem, title: str):
    """A 3x3 grid of applied torques (row = joint, column = step input) per design, with the +-limits.

    Parameters
    ----------
    limited : dict
        label -> three StepRun (with ``u_applied``), one per input.
    effort : sequence of 3 float
        The limits [N m].
    """
    merged = merge_close_series({label: (runs[0].t, np.stack([r.u_applied for r in runs]))
                                 for label, runs in limited.items()
                                 if all(r.t.shape == runs[0].t.shape for r in runs)}, 1e-6)
    fig, axes = new_figure(3, 3, figsize=(11, 8.6), sharex=True, layout="constrained")
    for k, (label, (t, U)) in enumerate(merged.items()):
        for i in range(U.shape[0]):
            for j in range(3):
                axes[j, i].plot(t, U[i, j], lw=1.4, label=label, **series_style(k))
    for i in range(3):
        for j in range(3):
            ax = axes[j, i]
            low, high = ax.get_ylim()
            span = max(high - low, 1e-9)
            # the limits where they are near the transient; off scale they would squash it flat
            limits = (effort[j], -effort[j])
            shown = [v for v in limits if low - span <= v <= high + span]
            for value in shown:
                ax.axhline(value, color="tab:red", lw=0.8, ls=":")
            off = [f"{v:+.3g}" for v in limits if v not in shown]
            if off:  # inside the panel, so the titles stay one short line each
                ax.text(0.98, 0.04, f"limit {' and '.join(off)} N m off scale", transform=ax.transAxes,
                        ha="right", va="bottom", fontsize=7, color="tab:red")
            ax.set_title(f"step on input {i + 1}: joint {j + 1}", fontsize=9)
            ax.grid(alpha=0.3)
            if j == 2:
                ax.set_xlabel("t [s]")
            if i == 0:
                ax.set_ylabel("applied torque [N m]")
    legend_outside(fig, axes)
    fig.suptitle(title + "\n(red dotted: the limits)")
    return save_figure(fig, stem)


def merge_close_series(series: dict, rtol: float) -> dict:
    """``label -> (t, Y)`` with series within ``rtol`` of each other (relative to the largest value) kept once,
    under all their labels and how far apart they are.

    Examples
    --------
    >>> import numpy as np
    >>> from arm_drake.report.plotting import merge_close_series
    >>> t, y = np.arange(3.0), np.ones((3, 3))
    >>> list(merge_close_series({"a": (t, y), "b": (t, y + 1e-9), "c": (t, 2 * y), "d": (t, 2 * y)}, 1e-6))
    ['a = b (within 1e-09)', 'c = d']
    """
    merged: dict = {}  # first label -> (t, Y, names, largest difference)
    for label, (t, Y) in series.items():
        for first, (t2, Y2, names, diff) in merged.items():
            scale = max(float(np.max(np.abs(Y2))), 1e-300)
            gap = float(np.max(np.abs(Y - Y2))) if Y.shape == Y2.shape else np.inf
            if gap <= rtol * scale:
                merged[first] = (t2, Y2, names + [label], max(diff, gap))
                break
        else:
            merged[label] = (t, Y, [label], 0.0)
    return {(" = ".join(names) + (f" (within {diff:.2g})" if diff > 0 else "")): (t, Y)
            for t, Y, names, diff in merged.values()}


def joint_traces(series: dict, stem, title: str, ylabel: str, *, merge_rtol: float = 1e-12):
    """Three panels (one per joint) of ``label -> (t, Y)`` with Y of shape (3, T).

    Series within ``merge_rtol`` of each other (relative to the largest value)
    are drawn once, labelled with all their names and how far apart they are:
    four traces on top of each other would only hide each other.
    """
    series = merge_close_series(series, merge_rtol)
    fig, axes = new_figure(3, 1, figsize=(9, 7.6), sharex=True, layout="constrained")
    for k, (label, (t, Y)) in enumerate(series.items()):
        for j in range(3):
            axes[j].plot(t, Y[j], lw=1.2, label=label, **series_style(k))
    for j in range(3):
        axes[j].set_ylabel(f"joint {j + 1}: {ylabel}", fontsize=8)
        axes[j].grid(alpha=0.3)
    axes[2].set_xlabel("t [s]")
    legend_outside(fig, axes, ncol=3)
    fig.suptitle(title)
    return save_figure(fig, stem)


def exact_series(A, B, C, t_end: float = 4.0, *, n: int = 800):
    t = np.linspace(0, t_end, n)
    return t, ExactStepResponse(A, B, C)(t)


def runs_series(runs):
    """(t, Y) from three StepRun logs (unit amplitude per input)."""
    t = runs[0].t
    Y = np.stack([r.y / r.amplitude for r in runs], axis=2).transpose(1, 0, 2)
    return t, Y


def landscape(result, stem):
    """Score over (alpha2, alpha3) at the best alpha1, with the count meeting the spec."""
    a1 = result.best.alpha[0]
    pts = [(a[1], a[2], v[0], v[1]) for a, v in result.landscape.items() if np.isclose(a[0], a1)]
    a2 = np.unique([p[0] for p in pts])
    a3 = np.unique([p[1] for p in pts])
    S = np.full((a3.size, a2.size), np.nan)
    N = np.full((a3.size, a2.size), np.nan)
    for x, y, c, s in pts:
        S[np.searchsorted(a3, y), np.searchsorted(a2, x)] = s
        N[np.searchsorted(a3, y), np.searchsorted(a2, x)] = c
    fig, ax = new_figure(figsize=(7, 5.5))
    # pixel edges half a step outside the grid values, so each cell is centred on its alpha
    h2 = (a2[1] - a2[0]) / 2 if a2.size > 1 else 0.05
    h3 = (a3[1] - a3[0]) / 2 if a3.size > 1 else 0.05
    ext = [a2[0] - h2, a2[-1] + h2, a3[0] - h3, a3[-1] + h3]
    im = ax.imshow(S, origin="lower", extent=ext, aspect="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, label="mean overshoot [%] + mean settling time [s]")
    if a2.size > 1 and a3.size > 1:
        cs = ax.contour(a2, a3, N, levels=np.arange(0.5, 9.5, 1.0), colors="w", linewidths=0.7)
        ax.clabel(cs, fmt=lambda v: f"{v + 0.5:.0f} meet", fontsize=7)
    ax.plot(result.best.alpha[1], result.best.alpha[2], "r*", ms=14, label=f"best {result.best.alpha}")
    ax.set_xlabel("alpha2 [1/s]")
    ax.set_ylabel("alpha3 [1/s]")
    ax.set_title(f"search landscape at alpha1 = {a1:g}")
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, stem)


def pole_map(sets: dict, stem, title: str = "poles"):
    """Scatter of pole sets in the complex plane: label -> array of complex."""
    fig, ax = new_figure(figsize=(7, 5))
    markers = ["x", "o", "s", "^"]
    for k, (label, p) in enumerate(sets.items()):
        p = np.asarray(p)
        ax.plot(p.real, p.imag, markers[k % 4], ms=8, mfc="none", label=label)
    ax.axvline(0, color="k", lw=0.8)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("Re [1/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return save_figure(fig, stem)


def tracking_plot(runs: dict, trajectory, stem, title: str, *, lengths, limits):
    """The large motion: desired and actual angles, the tracking error and the torques with the sizing-rule
    limits down the left, the tool path in the base frame on the right, where it has the room of all three.

    A colour per design (the desired motion black), a line style per joint (1 solid, 2 dashed, 3 dotted);
    designs whose runs are identical are drawn once, named together. The legends are below the panels."""
    fig = Figure(figsize=(14, 9), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=[1.5, 1.0])
    ax_q = fig.add_subplot(grid[0, 0])
    ax_e = fig.add_subplot(grid[1, 0], sharex=ax_q)
    ax_u = fig.add_subplot(grid[2, 0], sharex=ax_q)
    ax_path = fig.add_subplot(grid[:, 1])
    joint_ls = ["-", "--", ":"]
    merged = merge_close_series({name: (t, np.vstack([x[:3], u])) for name, (t, x, u) in runs.items()}, 1e-9)
    t0 = next(iter(merged.values()))[0]
    qd = desired_angles(trajectory, t0)
    for j in range(3):
        ax_q.plot(t0, qd[j], color="k", lw=0.8, ls=joint_ls[j])
    path = np.array([forward_kinematics(qd[:, k], lengths)[:2] for k in range(qd.shape[1])])
    ax_path.plot(path[:, 0], path[:, 1], color="k", lw=1.0, label="desired")
    for d, (name, (t, xu)) in enumerate(merged.items()):
        color = f"C{d % 10}"
        q, u = xu[:3], xu[3:]
        qd = desired_angles(trajectory, t)
        for j in range(3):
            ax_q.plot(t, q[j], color=color, ls=joint_ls[j], lw=1.2)
            ax_e.semilogy(t, np.maximum(np.abs(qd[j] - q[j]), 1e-16), color=color, ls=joint_ls[j], lw=1.0)
            ax_u.plot(t, u[j], color=color, ls=joint_ls[j], lw=1.0)
        tool = np.array([forward_kinematics(q[:, k], lengths)[:2] for k in range(q.shape[1])])
        ax_path.plot(tool[:, 0], tool[:, 1], color=color, lw=1.3, label=name)
    for j, lim in enumerate(limits):
        for sign in (1, -1):
            ax_u.axhline(sign * lim, color="0.45", lw=0.7, ls=joint_ls[j])
    ax_q.set(ylabel="joint angle [rad]", title="desired (black) and actual angles")
    ax_e.set(ylabel="|q_d - q| [rad]", title="tracking error")
    ax_u.set(xlabel="t [s]", ylabel="torque [N m]", title="applied torque (grey: the sizing-rule limits)")
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title="tool path in the report's base frame")
    ax_path.set_aspect("equal", adjustable="datalim")  # true proportions, the panel's whole area used
    for ax in (ax_q, ax_e, ax_u, ax_path):
        ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D

    # one legend below the panels: the designs by colour, then the joints by line style
    handles, labels = ax_path.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.3", ls=ls) for ls in joint_ls]
    labels += ["joint 1 (left panels)", "joint 2", "joint 3"]
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title)
    return save_figure(fig, stem)


def workspace_map(payload: dict, stem_prefix, title: str) -> list[Path]:
    """One heat map per design over the targets' q1 and q2 offsets: the worst joint's final error in % of
    the cell's largest move (colour, log scale), cells meeting the spec marked with a dot, diverged cells
    hatched; ``<stem_prefix>_<design>.png/.svg``."""
    from matplotlib.colors import LogNorm

    ws = payload["workspace"]
    d1, d2 = np.asarray(ws["q1_offsets_rad"]), np.asarray(ws["q2_offsets_rad"])
    written = []
    for design in payload["designs"]:
        name = design["name"]
        err = np.full((d1.size, d2.size), np.nan)
        meets = np.zeros_like(err, dtype=bool)
        diverged = np.zeros_like(meets)
        for c in payload["cells"]:
            i, j = divmod(c["index"], d2.size)
            e = c["metrics"][name]
            meets[i, j] = c["designs"][name]
            if e["diverged"]:
                diverged[i, j] = True
                continue
            move = np.max(np.abs(np.subtract(c["target_q_rad"], payload["model"]["x0"][:3])))
            err[i, j] = max(100.0 * max(e["final_error_rad"]) / move, 1e-6)
        fig, ax = new_figure(figsize=(6.4, 5.2), layout="constrained")
        mesh = ax.pcolormesh(d2, d1, err, shading="nearest", cmap="viridis",
                             norm=LogNorm(vmin=1e-6, vmax=max(100.0, np.nanmax(err) if np.any(np.isfinite(err)) else 100.0)))
        threshold = payload["spec"]["max_final_error_pct"]
        bar = fig.colorbar(mesh, ax=ax, label="worst final error [% of the move]")
        # the spec's threshold on the colour scale, and where the map crosses it
        bar.ax.axhline(threshold, color="tab:red", lw=2.0)
        bar.ax.text(1.05, threshold, f" {threshold:g} %", transform=bar.ax.get_yaxis_transform(), color="tab:red",
                    va="center", ha="left", fontsize=8, clip_on=False)
        finite = np.where(np.isfinite(err), err, np.nan)
        if d1.size > 1 and d2.size > 1 and np.nanmin(finite) < threshold < np.nanmax(finite):
            ax.contour(d2, d1, finite, levels=[threshold], colors="tab:red", linewidths=1.2)
        ii, jj = np.nonzero(meets)
        ax.plot(d2[jj], d1[ii], "o", color="white", mec="black", ms=5, ls="none", label="meets the spec")
        ii, jj = np.nonzero(diverged)
        ax.plot(d2[jj], d1[ii], "x", color="tab:red", ms=7, ls="none", label="diverged")
        ax.set(xlabel="q2 - q2,0 [rad]", ylabel="q1 - q1,0 [rad]",
               title=f"{name}: {design['fraction_meeting_spec']:.0%} of the cells meet the spec")
        from matplotlib.lines import Line2D

        handles = ax.get_legend_handles_labels()[0] + [Line2D([], [], color="tab:red", lw=1.2)]
        labels = ax.get_legend_handles_labels()[1] + [f"{threshold:g} % of the move"]
        fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7, frameon=False)
        fig.suptitle(title, fontsize=9)
        written += save_figure(fig, f"{stem_prefix}_{name}")
    return written


def rate_plot(runs: list, continuous: dict, stem, title: str, *, settle_max: float, os_max: float):
    """Worst overshoot and worst settling time of each design and velocity source against the sample rate,
    the continuous loop's as a dotted line, the spec as a red dashed one."""
    fig, axes = new_figure(1, 2, figsize=(13, 4.6), layout="constrained", sharex=True)
    designs = list(continuous)
    sources = sorted({r["velocity_source"] for r in runs})
    for d, design in enumerate(designs):
        for s_i, src in enumerate(sources):
            pts = sorted((r["sample_rate_hz"], np.nan if r["max_overshoot_pct"] is None else r["max_overshoot_pct"],
                          r["max_settling_time_s"]) for r in runs
                         if r["design"] == design and r["velocity_source"] == src and r["delay_samples"] == 0
                         and r["encoder_counts_per_rev"] is None)
            if not pts:
                continue
            rate = [p[0] for p in pts]
            style = dict(color=f"C{d}", ls=["-", "--", ":"][s_i % 3], marker="o", ms=4, label=f"{design}, {src}")
            axes[0].semilogx(rate, [p[1] for p in pts], **style)
            axes[1].semilogx(rate, [np.nan if p[2] is None else p[2] for p in pts], **style)
        for ax, key in zip(axes, ("max_overshoot_pct", "max_settling_time_s")):
            value = continuous[design][key]
            if value is not None:
                ax.axhline(value, color=f"C{d}", lw=0.8, ls=(0, (1, 2)))
    for ax, limit, label in zip(axes, (os_max, settle_max), ("worst overshoot [%]", "worst settling time [s]")):
        ax.axhline(limit, color="tab:red", ls="--", lw=1.0)
        ax.set_xlabel("sample rate [Hz]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=7)
    fig.suptitle(title)
    return save_figure(fig, stem)


def sweep_plot(sweeps: dict, stem, title: str):
    """One panel per effect swept: the pairs meeting the spec (of 9) against the value, one line per design;
    a ring marks a value at which the design keeps a limit cycle, a cross one whose run failed."""
    fig, axes = new_figure(1, len(sweeps), figsize=(3.2 * len(sweeps), 3.6), layout="constrained", squeeze=False)
    for ax, (effect, sw) in zip(axes[0], sweeps.items()):
        for k, d in enumerate(sw["designs"]):
            pts = d["points"]
            x = [p["value"] for p in pts]
            y = [p["pairs_meeting_spec"] if p["status"] == "ok" else 0 for p in pts]
            style = series_style(k)
            ax.plot(x, y, marker="o", ms=3, lw=1.2, label=d["name"], **style)
            cyc = [(p["value"], p["pairs_meeting_spec"]) for p in pts if p["status"] == "ok" and p["limit_cycle"]]
            if cyc:
                ax.scatter(*zip(*cyc), s=60, facecolors="none", edgecolors=style.get("color", "k"))
            bad = [p["value"] for p in pts if p["status"] != "ok"]
            if bad:
                ax.scatter(bad, [0] * len(bad), marker="x", color=style.get("color", "k"))
        ax.set_xscale("log")
        ax.set_ylim(-0.5, 9.5)
        ax.set_xlabel(sw["parameter"], fontsize=8)
        ax.set_title(effect.replace("_", " "), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("pairs meeting the spec (of 9)")
    legend_outside(fig, list(axes[0]), ncol=4)
    fig.suptitle(title)
    return save_figure(fig, stem)


def singular_value_plot(sigmas: dict, omega, stem, title: str):
    """Largest singular value of S and of T [dB] against omega [rad/s]: a row per loop (state feedback, with
    the Luenberger observer, with the Kalman filter, with the disturbance observer), S left and T right, a
    colour per kind in every row.

    Designs whose curves agree to 1e-6 are one line, named together (several kinds share a loop at the
    operating point)."""
    loops = ("state_feedback", "luenberger", "kalman", "disturbance_observer")
    rows = [lp for lp in loops if any((n.partition("+")[2] or "state_feedback") == lp for n in sigmas)]
    kinds = list(dict.fromkeys(n.partition("+")[0] for n in sigmas))
    fig, axes = new_figure(len(rows), 2, figsize=(13, 2.2 + 3.0 * len(rows)), layout="constrained", sharex=True,
                           squeeze=False)
    distinct = 0
    for r, loop in enumerate(rows):
        curves = {name: (np.asarray(omega), 20 * np.log10(np.vstack([np.max(sv["S"], axis=0),
                                                                      np.max(sv["T"], axis=0)])))
                  for name, sv in sigmas.items() if (name.partition("+")[2] or "state_feedback") == loop}
        merged = merge_close_series(curves, 1e-6)
        distinct += len(merged)
        for label, (w, db) in merged.items():
            k = kinds.index(label.split(" = ")[0].partition("+")[0])
            for ax, row in zip(axes[r], db):
                ax.semilogx(w, row, lw=1.2, label=label, **series_style(k))
        for ax, what in zip(axes[r], ("S", "T")):
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_title(f"{loop.replace('_', ' ')}: largest singular value of {what}", fontsize=10)
            ax.set_ylabel("sigma_max [dB]")
            ax.grid(alpha=0.3, which="both")
        axes[r, 1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("omega [rad/s]")
    fig.suptitle(title + f"\n({len(sigmas)} loops, {distinct} distinct curves)")
    return save_figure(fig, stem)


def channel_loop_plot(sensitivities: dict, omega, stem, title: str, *, names):
    """Per channel j of the loop broken at the plant input, ``l_j = 1 / S_jj - 1`` (the others closed): its
    Bode magnitude [dB] and phase [deg], and its Nyquist curve with the critical point -1 and the unit circle.

    ``sensitivities``: design -> the diagonal S_jj of S on ``omega``, complex (channels, frequencies). Designs
    whose S_jj agree to 1e-6 (S is bounded where l is not) are one line, named together."""
    merged = {label: (w, 1.0 / S - 1.0) for label, (w, S) in merge_close_series(
        {k: (np.asarray(omega), np.asarray(v)) for k, v in sensitivities.items()}, 1e-6).items()}
    n = len(names)
    fig, axes = new_figure(3, n, figsize=(4.3 * n, 10), layout="constrained", squeeze=False)
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 361))
    for k, (label, (w, L)) in enumerate(merged.items()):
        style = series_style(k)
        for j in range(n):
            lj = L[j]
            axes[0, j].semilogx(w, 20 * np.log10(np.abs(lj)), lw=1.2, label=label, **style)
            axes[1, j].semilogx(w, np.degrees(np.unwrap(np.angle(lj))), lw=1.2, **style)
            axes[2, j].plot(lj.real, lj.imag, lw=1.2, **style)
            axes[2, j].plot(lj.real, -lj.imag, lw=0.6, alpha=0.5, **style)  # negative frequencies
    for j, name in enumerate(names):
        axes[0, j].axhline(0.0, color="k", lw=0.6)
        axes[0, j].set(title=f"channel {name}: |l| [dB]", xlabel="omega [rad/s]")
        axes[1, j].set(title=f"channel {name}: phase of l [deg]", xlabel="omega [rad/s]")
        for ref in (-180.0, 180.0):
            axes[1, j].axhline(ref, color="tab:red", lw=0.7, ls=":")
        ax = axes[2, j]
        ax.plot(circle.real, circle.imag, color="0.6", lw=0.7)
        ax.plot([-1.0], [0.0], "x", color="tab:red", ms=9, mew=2)
        ax.set(title=f"channel {name}: Nyquist (x: -1)", xlabel="Re l", ylabel="Im l", aspect="equal")
        ax.set_xlim(-3, 3)
        ax.set_ylim(-3, 3)
        for row in range(3):
            axes[row, j].grid(alpha=0.3, which="both")
    legend_outside(fig, axes, ncol=3)
    fig.suptitle(title)
    return save_figure(fig, stem)


def write_diagram_outputs(cd, res, scenario: Scenario, out) -> list[Path]:
    """What a ``diagrams/`` script writes into ``out``: the graphviz export and the step grid.

    Returns the paths written (``.dot``, ``.svg`` when graphviz is installed, ``.png``, ``.svg``).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> cd = ad.build_for(s, "sf", "linear", source="eq15")
    >>> paths = ad.write_diagram_outputs(cd, ad.simulate_steps(cd, s), s, "out")
    >>> sorted(p.name for p in paths if p.suffix == ".png")
    ['state_feedback_linear_steps.png']
    """

    out = Path(out)
    info = export_graphviz(cd.diagram, out / cd.name)
    amp = res.runs[0].amplitude
    paths = step_grid({cd.name: runs_series(res.runs)}, out / f"{cd.name}_steps",
                      f"{cd.name}: step responses (step {amp} rad, normalized)",
                      settle_max=scenario.search.max_settling_time_s, os_max=scenario.search.max_overshoot_pct,
                      metrics=res.metrics, max_final_error_pct=scenario.search.max_final_error_pct)
    if info["note"]:  # graphviz missing: say so, on stderr (stdout may carry JSON)
        import sys

        print(f"arm-drake: {info['note']}", file=sys.stderr)
    return [p for p in (info["dot"], info["svg"]) if p] + list(paths)
