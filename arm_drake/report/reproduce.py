"""``arm-drake reproduce``: the report, recomputed, into a folder.

Writes ``report.md`` (each of our numbers beside the report's printed one, with
the reason for every difference), the same as one self-contained page
``report.html``, and ``results.json``.  Each file is written
whole or not at all.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..config import load_scenario
from ..config.schema import Scenario
from ..design.analysis import analyze
from ..design.controller import design_report_controller, luenberger_factor
from ..design.decoupling import design_decoupling
from ..design.placement import PLACEMENT, pole_imaginary_parts, report_poles
from ..experiments.compare import compare, report_code_matrices
from ..experiments.metrics import PAIRS, exact_step_metrics
from ..experiments.parallel import InlineExecutor, ahead, start_workers
from ..experiments.sections import check_sections
from ..experiments.simulate import simulate_steps
from ..experiments.suite import run_experiment
from ..fileio import atomic_folder, write_text_atomic
from ..model import report_data
from ..model.linearize import linear_model
from ..systems.diagrams import MakeReportDiagram
from ..systems.graphviz import export_graphviz
from ..systems.kinds import design_controller
from .bottom_line import (
    BOTTOM_LINE_SAMPLES,
    beyond_pose_evidence,
    beyond_pose_section,
    bottom_line_findings,
    bottom_line_section,
)
from .conclusions import conclusions_runs, conclusions_section
from .experiments import experiment_figures, experiment_table
from .html import markdown_to_html
from .tables import format_table, model_payload, to_json, versus_rows

#: What the workers' units import (placement: scipy.signal; the margins: python-control and scipy.optimize;
#: figures: matplotlib), imported before the workers are forked, which then inherit them: each would otherwise
#: import them itself, about a second each.
WORKER_MODULES = ("scipy.signal", "scipy.optimize", "control", "matplotlib.figure")


class _Progress:
    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.enabled:
            print(f"[{time.perf_counter() - self.t0:6.1f} s] {msg}", file=sys.stderr, flush=True)


def model_section(cfg: Scenario, progress) -> tuple[list[str], dict]:
    """Model and analysis: Eq15/Eq18 against the as-printed and corrected derivations and Drake."""
    progress("linearizing: eq15, symbolic-as-printed, symbolic, drake (report point and equilibrium)")
    models = {
        "eq15": linear_model(cfg, "eq15", "report"),
        "symbolic-as-printed": linear_model(cfg, "symbolic-as-printed", "report"),
        "symbolic": linear_model(cfg, "symbolic", "report"),
        "drake": linear_model(cfg, "drake", "report"),
        "drake@equilibrium": linear_model(cfg, "drake", "equilibrium"),
    }
    analyses = {k: analyze(m.A, m.B, m.C) for k, m in models.items()}
    results = {k: model_payload(m, analyses[k]) for k, m in models.items()}

    printed = models["eq15"]
    ours = models["symbolic-as-printed"]
    rel_A = float(np.max(np.abs(ours.A - printed.A)) / np.max(np.abs(printed.A)))
    rel_B = float(np.max(np.abs(ours.B - printed.B)) / np.max(np.abs(printed.B)))
    d_sd = float(np.max(np.abs(models["symbolic"].A - models["drake"].A)))
    lines = [
        "## 1. Model (Eq1-Eq15) and analysis (Eq16-Eq18)",
        "",
        f"Configuration: `{cfg.name}`, rotor model `{cfg.arm.rotor_model}`, q0 = "
        f"{np.round(cfg.operating_point.q, 6).tolist()} rad, tau0 = {list(cfg.operating_point.tau)} N m.",
        "",
        "With the report's Jacobian as printed (report erratum E1, docs/report-errata.md) our sympy derivation reproduces Eq15: "
        f"largest relative difference {rel_A:.2e} in A and {rel_B:.2e} in B, within the 6 printed "
        "significant figures. With the corrected J_PM(:,:,3) it equals Drake's linearization of the URDF "
        f"(largest |A_symbolic - A_drake| = {d_sd:.1e}). The two differ as follows "
        "(B(q0) agrees by coincidence at this pose, g(q0) and its derivatives do not):",
        "",
        format_table(["quantity", "Eq15 (printed)", "Drake (corrected)", "difference"],
                     versus_rows(printed, models["drake"]), markdown=True),
        "",
        format_table(
            ["model", "eigenvalues, +-|Im| (Re = 0)", "ctrb rank", "obsv rank", "stability", "|f0|"],
            [
                [k, ", ".join(f"{w:.4f}j" for w in sorted(np.abs(analyses[k].eigenvalues.imag), reverse=True)[::2]),
                 analyses[k].controllability_rank, analyses[k].observability_rank,
                 analyses[k].stability.classification, f"{np.max(np.abs(m.f0)):.4g}"]
                for k, m in models.items()
            ],
            markdown=True,
        ),
        "",
        "Printed Eq18: " + ", ".join(f"{w:+.4f}j" for w in report_data.EQ18_IMAG) + ".",
        "",
        "* The report's point (tau = 0) is not an equilibrium (report erratum E3): gravity drives f0 != 0, "
        "shown in the last column; Eq15 is the Jacobian at a drifting point. At the "
        "gravity-compensated equilibrium u0 = g(q0) = "
        f"{np.round(models['drake@equilibrium'].u0, 6).tolist()} N m, links 2 and 3 are horizontal, "
        "their gravity torque has zero slope, and A has a fourfold zero eigenvalue with Jordan blocks: "
        "unstable, not marginally stable (report erratum E4).",
        "* The report's text says 'Marginally Stable'; its code printed 'Unstable' from rounding noise (report erratum E4). "
        "We classify with a stated tolerance and a Jordan-structure check.",
        "",
    ]
    return lines, {"models": results}


def decoupling_section(cfg: Scenario, eq15, comp, results: dict, *, progress, allow_large: bool = False,
                       search_executor=None) -> list[str]:
    """Section 6: the decoupling design at the printed alpha beside the report's, and the decoupled search
    (its blocks on ``search_executor``; by default a pool of its own)."""
    import dataclasses

    # lazy: scipy's and python-control's placement, only for a search
    from ..search import search

    progress("decoupling: the 9 pairs at the printed alpha and the decoupled search on eq15")
    alpha = report_data.EQ19_ALPHA
    dec = design_decoupling(eq15.A, eq15.B, eq15.C, report_poles(alpha, pole_imaginary_parts(eq15.A)), alpha=alpha)
    robust = exact_step_metrics(*comp.sf.closed_loop(eq15.A, eq15.B), eq15.C, np.eye(3))
    decoupled = exact_step_metrics(*dec.closed_loop(eq15.A, eq15.B), eq15.C, np.eye(3))
    rows = [[f"{i}-{j}", robust[(i, j)].overshoot_pct, robust[(i, j)].settling_time_s,
             decoupled[(i, j)].overshoot_pct, decoupled[(i, j)].settling_time_s] for (i, j) in PAIRS]
    spec = dataclasses.replace(cfg.search, placement="decoupling")
    res = search(eq15, spec, allow_large=allow_large, executor=search_executor)
    results["search_eq15_decoupling"] = res.payload()
    results["decoupling_eq15"] = {f"{i}-{j}": {"robust": robust[(i, j)].as_dict(), "decoupling": decoupled[(i, j)].as_dict()}
                                  for (i, j) in PAIRS}
    return [
        "## 6. Beyond the report: decoupling",
        "",
        "The arm is fully actuated (B's lower block is invertible), so one state feedback places the report's "
        "poles with each pair on its own joint (`!Decoupling`, closed form). At the printed alpha on Eq15, "
        "overshoot [%] and settling time [s] of the exact responses, the report's robust placement beside it:",
        "",
        format_table(["pair", "robust OS", "robust Ts", "decoupling OS", "decoupling Ts"], rows, markdown=True),
        "",
        f"The decoupled search (`arm-drake search --placement decoupling`) over the same box finds "
        f"{tuple(res.best.alpha)} ({res.best.count} pairs meeting, score {res.best.score:.4f}; "
        f"{'; '.join(res.on_boundary) or 'inside the box'}). That is the box's largest alphas, and it must be: "
        "with the off-diagonal responses identically zero (overshoot and settling time 0), each diagonal "
        "response is the second-order step of its own pole pair -alpha_k +- j w_k alone, whose overshoot "
        "exp(-pi alpha_k / w_k) and settling time both fall as alpha_k grows, and the score is their mean. The "
        "report's criteria then only say 'faster is better'; what limits alpha is the torque, which they do not "
        "count (see the torque limits in section 7).",
        "",
    ]


def designs_section(cfg: Scenario, out: Path, results: dict, progress, *, executor=None, run=None) -> list[str]:
    """Section 7: every design through the steps, a disturbance, noise and torque limits (``compare-designs``;
    ``run``, when given, is that experiment started earlier: its ``result()`` is taken here)."""

    progress("designs compared on the nonlinear arm: steps, disturbance, noise, torque limits")
    result = run_experiment("compare-designs", cfg, "nonlinear", executor=executor) if run is None else run.result()
    results["compare_designs"] = result.payload
    figures = experiment_figures(result, cfg, out / "designs", executor=executor)
    d, nz = cfg.disturbance, cfg.noise
    lines = [
        "## 7. Beyond the report: the designs compared on the nonlinear arm",
        "",
        "`arm-drake experiment compare-designs`: the report's pole placement, LQR with the report's unused "
        "weights Q = I, R = 0.1 I (Drake's `LinearQuadraticRegulator`), decoupling and integral action (with "
        f"back-calculation anti-windup), each on the MultibodyPlant: the three {cfg.simulation.nonlinear_step} rad "
        f"steps, a {d.shape} of {d.torque_Nm:g} N m on joint {d.joint} at t = {d.start_s:g} s, measurement and "
        f"torque noise (intensities {nz.measurement_intensity} rad^2 s and {nz.process_intensity} N^2 m^2 s, "
        f"seed {nz.seed}) with Drake's steady-state Kalman filter estimating the state, and the steps again "
        f"with the torques limited ({result.payload['limits_source']}).",
        "",
        format_table(*experiment_table(result.payload), markdown=True),
        "",
    ]
    lines += [f"![{f.stem}]({f.name})" for f in figures if f.suffix == ".png"]
    return lines + [""]


def control_section(cfg: Scenario, progress, out: Path, allow_large: bool = False, *, executor=None
                    ) -> tuple[list[str], dict]:
    """Search, Fig2, Fig5, the nonlinear arm, figures and graphviz, the conclusions and the bottom line's evidence
    (``results["bottom_line"]``); ``executor`` runs the experiments' independent parts."""
    # lazy: scipy's and python-control's placement, only for a search
    from ..search import search

    # lazy: matplotlib, only for figures
    from . import plotting

    dcfg, scfg, simcfg = cfg.design, cfg.search, cfg.simulation
    results: dict = {}
    lines: list[str] = []
    # Sections 7, 9 and 10 run experiments that need nothing of the sections before them: on a local pool they
    # start now, on its workers, while this process runs the searches, Fig2 and Fig5 (one core would otherwise
    # idle through them); inline they run at their sections, as they are written.
    started = start_workers(executor, WORKER_MODULES)
    if started:
        progress("started on the workers ahead of their sections: the designs compared (7), the conclusions' "
                 "margins and sampled runs (9), the perturbed arms, the workspace map and the large motion (10)")
    designs_run = ahead(started, run_experiment, "compare-designs", cfg, "nonlinear", executor=executor)
    conclusions_run = ahead(started, conclusions_runs, cfg, executor=executor)
    beyond_run = ahead(started, beyond_pose_evidence, cfg, executor=executor)
    # the searches' blocks: here, while the pool's workers run the work ahead (a pool of their own would fork
    # this process while those threads run, and a fork copies whatever lock another thread holds at that
    # moment); with no work ahead, on the executor given (inline for --workers 1), or a pool of their own
    search_executor = InlineExecutor() if started else executor
    eq15 = linear_model(cfg, "eq15", "report")
    drake_rep = linear_model(cfg, "drake", "report")
    drake_eq = linear_model(cfg, "drake", "equilibrium")

    # --- search -----------------------------------------------------------------
    searches = {}
    for label, model in (("eq15", eq15), ("drake", drake_rep)):
        progress(f"alpha search on {label} ({scfg.alpha1}, {scfg.alpha2}, {scfg.alpha3})")
        searches[label] = search(model, scfg, out / f"search_{label}.csv", progress=progress.enabled,
                                 allow_large=allow_large, executor=search_executor)
        results[f"search_{label}"] = searches[label].payload()
    s15 = searches["eq15"]
    lines += [
        "## 2. The alpha search (Eq19)",
        "",
        f"Placement: {PLACEMENT}. The report used MATLAB's `place` (Kautsky-Nichols-Van Dooren). With 3 "
        "inputs a pole set does not fix K: the same poles through scipy's YT and KNV0 give different gains and "
        "different cross-coupling responses (report erratum E6, docs/report-errata.md; tested), so the best alphas need not agree with "
        "the printed ones. Settling times are MATLAB R2021a `stepinfo` definitions (report erratum E7) on the exact "
        "closed-loop response.",
        "",
        format_table(
            ["model", "best alpha (ours)", "printed (Eq19)", "pairs meeting", "score", "on boundary", "table"],
            [[k, str(tuple(r.best.alpha)), str(report_data.EQ19_ALPHA), r.best.count, f"{r.best.score:.4f}",
              "; ".join(r.on_boundary) or "no", f"`search_{k}.csv`"] for k, r in searches.items()],
            markdown=True,
        ),
        "",
        f"{s15.message}.",
        "",
    ]

    # --- Fig2 at the printed best ---------------------------------------------------
    progress("Fig2: step metrics at the printed best alpha (5, 7.5, 7.3) on eq15")
    comp = design_report_controller(eq15, report_data.EQ19_ALPHA, luenberger_factor(dcfg),
                                    dcfg.pole_placement.allow_unstable)
    Acl, Br = comp.sf.closed_loop(eq15.A, eq15.B)
    fig2 = exact_step_metrics(Acl, Br, eq15.C, np.eye(3))
    rows = []
    for (i, j) in PAIRS:
        po, pt = report_data.FIG2[(i, j)]
        rows.append([f"{i}-{j}", fig2[(i, j)].overshoot_pct, po, fig2[(i, j)].settling_time_s, pt,
                     f"{100 * (fig2[(i, j)].settling_time_s - pt) / pt:+.1f} %"])
    results["fig2"] = [{"input": i, "output": j, **fig2[(i, j)].as_dict()} for (i, j) in PAIRS]
    dev = {p: 100 * abs(fig2[p].settling_time_s - report_data.FIG2[p][1]) / report_data.FIG2[p][1] for p in PAIRS}
    diag_dev = max(dev[(k, k)] for k in (1, 2, 3))
    off_dev = max(v for (i, j), v in dev.items() if i != j)
    lines += [
        "## 3. Fig2: the closed loop at the printed best poles (Eq15, alpha = 5, 7.5, 7.3)",
        "",
        format_table(["pair", "overshoot % (ours)", "printed", "settling s (ours)", "printed", "difference"],
                     rows, markdown=True),
        "",
        f"Diagonal settling times are within {diag_dev:.1f} % of the printed ones (a test holds them within "
        f"5 %); off-diagonal ones differ by up to {off_dev:.0f} %. Placement is not unique (report erratum E6), but this run "
        "does not show what produced the printed off-diagonal values (report erratum E9, docs/report-errata.md: "
        "no placement tried reproduces them; MATLAB's own step time grid is an unchecked alternative).",
        "",
        "![Fig2](fig2_step_grid.png)",
        "",
    ]

    # --- Fig5 --------------------------------------------------------------------------
    progress("Fig5: state feedback vs observer-based compensator (4 variants, Drake Simulator)")
    cmp = compare(eq15, comp, dcfg.estimation_error, t_final=max(simcfg.t_final, 8.0), log_period=simcfg.log_period,
                  simulator_config=simcfg.simulator)
    results["compare"] = cmp.payload()
    rows = []
    for (i, j) in PAIRS:
        ps, po = report_data.FIG5[(i, j)]
        rows.append([f"{i}-{j}", cmp.sf.metrics[(i, j)].settling_time_s, ps, cmp.obc.metrics[(i, j)].settling_time_s,
                     cmp.obc_error.metrics[(i, j)].settling_time_s, cmp.report_code[(i, j)].settling_time_s, po])
    sf_diag = np.array([cmp.sf.metrics[(k, k)].settling_time_s for k in (1, 2, 3)])
    code_diag = np.array([cmp.report_code[(k, k)].settling_time_s for k in (1, 2, 3)])
    lines += [
        "## 4. Fig5: state feedback (SF) vs observer-based compensator (OBC)",
        "",
        "Settling times [s]. `OBC Eq20` is Drake's LuenbergerObserver in the diagram with x_hat(0) = x(0); "
        f"`OBC Eq20 + error` starts with x_hat(0) - x(0) = {list(dcfg.estimation_error)}; `report code` is the "
        "code's A_aug (report erratum E2) as plain linear algebra.",
        "",
        format_table(["pair", "SF (ours)", "SF printed", "OBC Eq20", "OBC Eq20 + error", "report code", "OBC printed"],
                     rows, markdown=True),
        "",
        f"* OBC Eq20 equals SF: largest settling-time difference "
        f"{max(abs(cmp.obc.metrics[p].settling_time_s - cmp.sf.metrics[p].settling_time_s) for p in PAIRS):.2g} s "
        "(separation principle: the estimation error is never excited).",
        f"* The report's code matrix is slower on the diagonal by {np.round(code_diag / sf_diag, 2).tolist()}x: "
        "that, not the observer, is the printed 1.5x slowdown. Its eigenvalues are not the controller's "
        "and observer's poles together (tested).",
        "* With an initial estimation error the transients grow (see the figure); the settling times, measured "
        "to 2 % of each response's own peak error as MATLAB defines them, can then even come out shorter.",
        "",
        "![Fig5](fig5_sf_vs_obc.png)",
        "",
    ]

    # --- the nonlinear arm ------------------------------------------------------------
    progress("nonlinear arm: SF and OBC on the MultibodyPlant at the gravity-compensated equilibrium")
    comp_eq = design_controller(drake_eq, dcfg, noise=cfg.noise)
    nl = {}
    diagrams = {
        **cmp.diagrams,  # the linear SF and OBC diagrams Fig5 ran
        "state_feedback_nonlinear": MakeReportDiagram("sf", drake_eq, comp_eq, plant="nonlinear", arm=cfg.arm),
        "observer_compensator_nonlinear": MakeReportDiagram("obc", drake_eq, comp_eq, plant="nonlinear",
                                                            arm=cfg.arm),
    }
    for key in ("state_feedback_nonlinear", "observer_compensator_nonlinear"):
        nl[key] = simulate_steps(diagrams[key], cfg)
        results[key] = nl[key].payload()
    lin_eq = exact_step_metrics(*comp_eq.sf.closed_loop(drake_eq.A, drake_eq.B), drake_eq.C, np.eye(3))
    rows = []
    for (i, j) in PAIRS:
        a, b = nl["state_feedback_nonlinear"].metrics[(i, j)], nl["observer_compensator_nonlinear"].metrics[(i, j)]
        rows.append([f"{i}-{j}", lin_eq[(i, j)].settling_time_s, a.settling_time_s, b.settling_time_s,
                     f"{100 * a.steady_state_error:.3f} %", f"{100 * b.steady_state_error:.3f} %"])
    lines += [
        "## 5. Beyond the report: the nonlinear arm",
        "",
        f"Designed at the equilibrium u0 = g(q0) ({comp_eq.sf.placement}, poles "
        f"{np.round(comp_eq.sf.poles, 4).tolist()}; pattern imaginary parts from that model's "
        f"open-loop eigenvalues {np.round(pole_imaginary_parts(drake_eq.A), 4).tolist()}), commanding u = u0 - K (x - x0) + G r "
        f"on the MultibodyPlant; a {simcfg.nonlinear_step} rad step on each joint in turn. Settling times [s] and "
        "steady-state error relative to the step:",
        "",
        format_table(["pair", "linear model", "SF nonlinear", "OBC nonlinear", "SF ss error", "OBC ss error"], rows,
                     markdown=True),
        "",
    ]

    # --- beyond the report: decoupling and the designs compared -------------------------
    lines += decoupling_section(cfg, eq15, comp, results, progress=progress, allow_large=allow_large,
                               search_executor=search_executor)
    lines += designs_section(cfg, out, results, progress, executor=executor, run=designs_run)

    # --- figures and graphviz ------------------------------------------------------------
    progress("figures and graphviz")
    t_end = 4.0
    A_aug, B_aug, C_aug = report_code_matrices(eq15.A, eq15.B, eq15.C, K=comp.sf.K, L=comp.L)
    spec = {"settle_max": scfg.max_settling_time_s, "os_max": scfg.max_overshoot_pct}
    plotting.render([  # side by side on the executor's workers
        (plotting.step_grid, ({"SF (exact, eq15)": plotting.exact_series(Acl, Br, eq15.C, t_end)},
                              out / "fig2_step_grid", "Fig2: closed loop at alpha = (5, 7.5, 7.3), Eq15"),
         {**spec, "metrics": fig2}),
        (plotting.step_grid, ({"SF": plotting.runs_series(cmp.sf.runs), "OBC Eq20": plotting.runs_series(cmp.obc.runs),
                               "OBC Eq20 + estimation error": plotting.runs_series(cmp.obc_error.runs),
                               "report code A_aug": plotting.exact_series(A_aug, B_aug, C_aug,
                                                                          float(cmp.sf.runs[0].t[-1]))},
                              out / "fig5_sf_vs_obc", "Fig5: SF vs OBC"), spec),
        (plotting.landscape, (s15, out / "search_landscape"), {}),
        (plotting.pole_map, ({"open loop (eq15)": np.linalg.eigvals(eq15.A), "closed loop": comp.sf.poles,
                              "observer": comp.observer_poles, "report code A_aug": cmp.report_code_eigenvalues},
                             out / "pole_map", "poles at alpha = (5, 7.5, 7.3)"), {}),
    ], executor)
    notes = []
    for key, cd in diagrams.items():
        info = export_graphviz(cd.diagram, out / "diagrams" / key)
        if info["note"] and info["note"] not in notes:
            notes.append(info["note"])
    results["graphviz_note"] = "; ".join(notes)
    for note in notes:  # on the console too, not only inside report.md
        print(f"arm-drake: {note}", file=sys.stderr)
    lines += [
        "## 8. Figures and diagrams",
        "",
        "`fig2_step_grid`, `fig5_sf_vs_obc`, `search_landscape`, `pole_map` (.png, .svg); "
        "`diagrams/*.dot` (and .svg when graphviz is installed). " + ("; ".join(notes)),
        "",
        "![landscape](search_landscape.png) ![poles](pole_map.png)",
        "",
    ]
    lines += conclusions_section(cfg, results, progress, executor=executor, run=conclusions_run)
    progress(f"beyond the pose: {BOTTOM_LINE_SAMPLES} perturbed arms, the workspace map and the large motion")
    beyond = beyond_run.result()
    lines += beyond_pose_section(beyond)
    findings = bottom_line_findings(results, beyond, scfg)
    results["bottom_line"] = {"evidence": beyond, "findings": findings}
    return lines, results


def reproduce(config_path, out: Path, progress: bool = True, sections=("model", "control"),
              *, scenario_name: str | None = None, overrides=None, allow_large: bool = False, executor=None) -> dict:
    """Run every section and write ``report.md``, ``results.json`` and the figures into ``out``.

    ``report.md`` opens with the bottom line (:mod:`~arm_drake.report.bottom_line`) when the control
    sections run. ``executor`` (a process pool, a Dask client's executor; inline by default) runs the
    experiments' independent parts, with the inline run's results.

    The folder is built beside ``out`` and swapped in at the end
    (:func:`~arm_drake.fileio.atomic_folder`): an interrupted or failed run
    leaves the previous report whole, and a second run on the same folder is
    refused while the first one writes.
    """
    say = _Progress(progress)
    cfg = load_scenario(config_path, scenario_name, overrides)
    check_sections(cfg, "reproduce")
    if "control" in sections:
        # lazy: scipy's and python-control's placement, only for a search
        from ..search import check_size

        check_size(cfg.search, allow_large)  # before any work
    say(f"configuration: {cfg.name}")
    out = Path(out)
    with atomic_folder(out) as work:
        results = _write_report(cfg, work, say, sections, allow_large, executor=executor)
    say(f"wrote {out / 'report.md'} and {out / 'results.json'}")
    return results


def _write_report(cfg: Scenario, out: Path, say, sections, allow_large: bool = False, *, executor=None) -> dict:
    lines = [
        "# arm_drake: the report reproduced",
        "",
        f"Generated by `arm-drake reproduce` (configuration `{cfg.name}`); every number below is computed "
        "by this run, beside the report's printed one where it prints one.",
        "",
    ]
    header = len(lines)
    results: dict = {"config": cfg.name}
    if "model" in sections:
        text, data = model_section(cfg, say)
        lines += text
        results.update(data)
    if "control" in sections:
        text, data = control_section(cfg, say, out, allow_large, executor=executor)
        lines += text
        results.update(data)
        lines[header:header] = bottom_line_section(data["bottom_line"]["findings"])  # the answer first
    write_text_atomic(out / "results.json", to_json(results) + "\n")
    text = "\n".join(lines) + "\n"
    write_text_atomic(out / "report.md", text)
    write_text_atomic(out / "report.html", markdown_to_html(text, out, "arm_drake: the report reproduced"))
    return results
