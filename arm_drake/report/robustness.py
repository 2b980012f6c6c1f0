"""A robustness sweep's outputs: its table, its figures and its summary folder.

``arm-drake robustness --out DIR`` keeps the samples in ``DIR/blocks/`` (the
resumable part) and writes ``DIR/summary/`` whole or not at all:
``results.json`` (the ``--json`` object), ``report.md`` and, per design, the
histograms of the per-sample metrics with the spec lines
(``<design>_histograms``), the 3x3 envelope of every step response (min-max
band and median, ``<design>_envelope``) and the parameters that move the spec
ratio most against it (``<design>_scatter``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..experiments.robustness import TRACE_POINTS, parameter_names, sample_metrics
from ..fileio import atomic_folder, write_text_atomic
from .tables import format_table, to_json
from .text import used_line


def robustness_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): per design, the fraction meeting the spec and the metrics' median / 95th pct / worst."""

    def cell(st):
        fmt = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
        worst = fmt(st["worst"]) if st["n_not_finite"] == 0 else f"{st['n_not_finite']} not settled"
        return f"{fmt(st['median'])} / {fmt(st['p95'])} / {worst}"

    headers = ["design", "meeting spec", "overshoot % (median / p95 / worst)", "settling s", "ss error",
               "peak torque N m", "most influential", "worst sample"]
    rows = []
    for d in payload["designs"]:
        dist = d["distributions"]
        frac = d["fraction_meeting_spec"]
        rows.append([d["name"], "-" if frac is None else f"{100 * frac:.1f} %", cell(dist["max_overshoot_pct"]),
                     cell(dist["max_settling_time_s"]), cell(dist["max_steady_state_error"]),
                     cell(dist["peak_torque_Nm"]), d.get("most_influential_parameter") or "-",
                     d["worst_sample"]["k"] if "worst_sample" in d else "-"])
    return headers, rows


#: Titles and axis labels (with units) of the per-sample metric histograms.
HISTOGRAM_TITLES = {"max_overshoot_pct": "worst overshoot of the 9 pairs",
                    "max_settling_time_s": "worst 2 % settling time of the 9 pairs",
                    "max_steady_state_error": "worst steady-state error of the 3 diagonal pairs",
                    "peak_torque_Nm": "peak |torque| over the joints"}
HISTOGRAM_AXES = {"max_overshoot_pct": "overshoot [%]", "max_settling_time_s": "settling time [s]",
                  "max_steady_state_error": "steady-state error [per unit step]", "peak_torque_Nm": "torque [N m]"}


def sweep_text(payload: dict, *, computed: int, reused: int) -> str:
    """``arm-drake robustness``: the sweep's summary table."""
    lines = [used_line(payload["model"]["source"], payload["model"]["at"], payload["plant"])
             + " (each sample's arm; the designs made on the nominal one's model)",
             f"robustness: {payload['samples']} samples (seed {payload['seed']}, {payload['n_valid']} valid, "
             f"{computed} computed, {reused} reused), spreads {payload['uncertainty']}"]
    if payload["truncated"]:
        lines.append(f"truncated to physical values: {payload['truncated']}")
    return "\n".join(lines + [format_table(*robustness_table(payload))])


def robustness_figures(sweep, payload: dict, folder: Path) -> list[Path]:
    """The figures of every design into ``folder``; returns the paths (PNG and SVG)."""
    # lazy: matplotlib, only for figures
    from .plotting import new_figure, save_figure, spec_band

    a, job = sweep.arrays, sweep.job
    max_os, max_ts = job.spec
    valid = a["valid"].astype(bool)
    t = np.linspace(0.0, job.simulation["t_final"], TRACE_POINTS)
    written = []
    for d, entry in enumerate(payload["designs"]):
        name = entry["name"]
        m = sample_metrics(a, d)
        fig, axes = new_figure(1, 4, figsize=(14, 3.8), layout="constrained")
        spec = {"max_overshoot_pct": max_os, "max_settling_time_s": max_ts}
        for ax, (key, v) in zip(axes, m.items()):
            v = v[valid]
            finite = v[np.isfinite(v)]
            ax.hist(finite, bins=max(5, min(40, finite.size // 3 + 1)), color="tab:blue", alpha=0.8)
            if key in spec:
                ax.axvline(spec[key], color="tab:red", ls="--", lw=1.2, label="spec")
                ax.legend(fontsize=8)
            extra = f" ({v.size - finite.size} not settled)" if finite.size < v.size else ""
            ax.set_title(HISTOGRAM_TITLES.get(key, key) + extra, fontsize=9)
            ax.set_xlabel(HISTOGRAM_AXES.get(key, key))
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("samples")
        fig.suptitle(f"{name}: per-sample worst metrics over {int(valid.sum())} samples")
        written += save_figure(fig, Path(folder) / f"{name}_histograms")

        fig, axes = new_figure(3, 3, figsize=(11, 8), sharex=True, layout="constrained")
        Y = a["traces"][valid, d]  # (S, 9, T)
        for p in range(9):
            i, j = divmod(p, 3)
            ax = axes[j, i]
            y = Y[:, p]
            ok = np.all(np.isfinite(y), axis=1)
            if ok.any():
                ax.fill_between(t, np.min(y[ok], axis=0), np.max(y[ok], axis=0), color="tab:blue", alpha=0.25,
                                lw=0, label="min-max")
                ax.plot(t, np.median(y[ok], axis=0), color="tab:blue", lw=1.4, label="median")
            spec_band(ax, 1.0 if i == j else 0.0, max_ts, max_os, t_end=float(t[-1]))
            ax.set_title(f"input {i + 1} -> output {j + 1}", fontsize=9)
            ax.grid(alpha=0.3)
            if j == 2:
                ax.set_xlabel("t [s]")
            if i == 0:
                ax.set_ylabel("output / step [-]")
        axes[0, 0].legend(fontsize=8, loc="center right")
        fig.suptitle(f"{name}: envelope of the unit-normalized steps over {int(valid.sum())} samples")
        written += save_figure(fig, Path(folder) / f"{name}_envelope")

        corr = entry.get("rank_correlation_with_spec_ratio") or {}
        top = sorted((k for k, v in corr.items() if v is not None), key=lambda k: -abs(corr[k]))[:6]
        if top:
            names = parameter_names()
            factors = a["factors"].reshape(a["factors"].shape[0], -1)[valid]
            ratio = np.maximum(m["max_overshoot_pct"] / max_os, m["max_settling_time_s"] / max_ts)[valid]
            fig, axes = new_figure(1, len(top), figsize=(3 * len(top), 3.4), squeeze=False, layout="constrained")
            for ax, key in zip(axes[0], top):
                ax.scatter(factors[:, names.index(key)], np.where(np.isfinite(ratio), ratio, np.nan), s=8)
                ax.axhline(1.0, color="tab:red", ls="--", lw=1)
                ax.set_title(f"{key}: rho {corr[key]:+.2f}", fontsize=9)
                ax.set_xlabel("value / nominal")
                ax.grid(alpha=0.3)
            axes[0, 0].set_ylabel("spec ratio (<= 1 meets)")
            fig.suptitle(f"{name}: the parameters that move the spec ratio most (Spearman rho)")
            written += save_figure(fig, Path(folder) / f"{name}_scatter")
    return written


def robustness_markdown(payload: dict, figures: list[Path]) -> str:
    lines = [f"# arm-drake robustness: {payload['samples']} samples, seed {payload['seed']}", "",
             f"Valid samples: {payload['n_valid']}; rebuilt plants: {payload['n_rebuilt']}; parameter paths: "
             + ", ".join(f"{k} ({v})" for k, v in payload["parameter_paths"].items()) + ".",
             f"Truncated to physical values: {payload['truncated'] or 'none'}.", "",
             format_table(*robustness_table(payload), markdown=True), ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures if f.suffix == ".png"]
    return "\n".join(lines) + "\n"


def write_robustness(sweep, payload: dict, out: Path) -> Path:
    """``out/summary/``: results.json, report.md and the figures, swapped in whole."""

    target = Path(out) / "summary"
    with atomic_folder(target) as work:
        write_text_atomic(work / "results.json", to_json(payload) + "\n")
        figures = robustness_figures(sweep, payload, work)
        write_text_atomic(work / "report.md", robustness_markdown(payload, figures))
    return target


__all__ = ["robustness_figures", "robustness_markdown", "robustness_table", "sweep_text", "write_robustness"]
