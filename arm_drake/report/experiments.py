"""An experiment's outputs: its table, its figures and a folder written whole.

``arm-drake experiment NAME --out DIR`` writes ``DIR/NAME/``: ``results.json``
(the ``--json`` object), ``report.md`` (the table and the figures) and the
figures, PNG and SVG each: step responses with the spec band
(``steps``), the same steps under the torque limits with the applied torques
and the limits (``limited_steps``, ``limited_torques``), the disturbance
response per joint (``disturbance``) and the estimation errors under noise
(``estimation_error``), each where the experiment has that part.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..experiments.margins import OMEGA
from ..fileio import atomic_folder, write_text_atomic
from .html import markdown_to_html
from .tables import format_table, merge_identical_rows, to_json


def digital_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): one row per run of the digital experiment."""
    headers = ["design", "velocity", "rate Hz", "delay", "counts/rev", "meeting spec", "worst overshoot %",
               "worst settling s", "max |z|"]
    rows = [[r["design"], r["velocity_source"], r["sample_rate_hz"], r["delay_samples"],
             r["encoder_counts_per_rev"] or "-", f"{r['n_meeting_spec']}/9",
             "diverged" if r.get("diverged") else r["max_overshoot_pct"],
             "not settled" if r["max_settling_time_s"] is None else r["max_settling_time_s"],
             r.get("spectral_radius", "-")] for r in payload["runs"]]
    return headers, rows


def drivetrain_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): one row per case and design of the drivetrain experiment."""
    headers = ["case", "design", "meeting spec", "max final error rad", "worst settling s", "worst overshoot %",
               "limit cycle", "peak current A", "peak voltage V"]
    rows = []
    for case in payload["cases"]:
        for d in case["designs"]:
            if d["status"] != "ok":
                rows.append([case["name"], d["design"], f"failed: {d['reason']}", *["-"] * 6])
                continue
            cycle = (f"{d['limit_cycle_amplitude_rad']:.3g} rad, {d['limit_cycle_period_s']:.3g} s"
                     if d["limit_cycle"] else "none")
            rows.append([case["name"], d["design"], f"{d['pairs_meeting_spec']}/9", d["max_final_error_rad"],
                         "not settled" if d["max_settling_time_s"] is None else d["max_settling_time_s"],
                         d["max_overshoot_pct"], cycle,
                         max(d["peak_current_A"]) if "peak_current_A" in d else "-",
                         max(d["peak_voltage_V"]) if "peak_voltage_V" in d else "-"])
    return headers, rows


def drivetrain_threshold_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): per effect swept and design, the first value (in growing severity) at which the design
    meets the spec on fewer pairs than on the ideal arm, and the first at which it keeps a limit cycle."""
    rows = [[effect, sw["parameter"], ", ".join(f"{v:g}" for v in sw["values"]), d["name"],
             f"{d['ideal_pairs_meeting_spec']}/9",
             "none of the values" if d["fails_from"] is None else d["fails_from"],
             "none of the values" if d["hunts_from"] is None else d["hunts_from"]]
            for effect, sw in payload["sweeps"].items() for d in sw["designs"]]
    return ["effect", "value swept", "values, growing severity", "design", "ideal arm meeting spec",
            "fewer pairs from", "limit cycle from"], rows


def experiment_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): one row per design, the columns of the parts the experiment ran."""
    parts = set(payload["parts"])  # what the experiment declared and ran (experiments/registry.py)
    if "digital" in parts:
        return digital_table(payload)
    if "drivetrain" in parts:
        return drivetrain_table(payload)
    designs = payload["designs"]
    headers, rows = ["design"], [[d["name"]] for d in designs]

    def column(header, value):
        headers.append(header)
        for row, d in zip(rows, designs):
            row.append("-" if d.get("status") == "failed" else value(d))

    if any(d.get("status") == "failed" for d in designs):  # a design whose run failed: its result is the reason
        headers.append("status")
        for row, d in zip(rows, designs):
            row.append(f"failed: {d['reason']}" if d.get("status") == "failed" else "ok")

    def worst_settling(pairs):
        return max(p["settling_time_s"] for p in pairs) if all(p["settled"] for p in pairs) else "not settled"

    if "steps" in parts:
        column("pairs meeting spec", lambda d: f"{d['meets_spec']}/9")
        column("worst settling s", lambda d: worst_settling(d["pairs"]))
        column("worst overshoot %", lambda d: max(p["overshoot_pct"] for p in d["pairs"]))
        column("worst ss error", lambda d: max(p["steady_state_error"] for p in d["pairs"] if p["input"] == p["output"]))
        column("off-diagonal peak", lambda d: d["off_diagonal_peak"])
        column("peak command |u - u0| N m/rad", lambda d: max(p["peak_command_Nm_per_rad"] for p in d["pairs"]))
    if "disturbance" in parts:
        column("disturbance peak rad (worst joint)", lambda d: max(d["disturbance"]["peak_deviation_rad"]))
        column("disturbance offset rad (worst joint)", lambda d: ("-" if d["disturbance"]["steady_state_error_rad"] is None
                                                    else max(d["disturbance"]["steady_state_error_rad"])))
    if "noise" in parts:
        def worst(values):  # None: the design measures its state (no estimate)
            return "-" if values is None else max(values)

        column("rms angle est. error rad (worst joint)", lambda d: worst(d["noise"]["rms_angle_estimation_error_rad"]))
        column("rms velocity est. error rad/s (worst joint)",
               lambda d: worst(d["noise"]["rms_velocity_estimation_error_rad_s"]))
        column("rms y rad (worst joint)", lambda d: max(d["noise"]["rms_output_error"]))
        column("rms u N m (worst joint)", lambda d: max(d["noise"]["rms_torque_Nm"]))
    if "workspace" in parts:
        column("cells meeting spec", lambda d: f"{round(d['fraction_meeting_spec'] * len(payload['cells']))}"
                                               f"/{len(payload['cells'])}")
        column("fraction", lambda d: d["fraction_meeting_spec"])
        column("diverged cells", lambda d: d["diverged_cells"])
    if "tracking" in parts:
        column("max error rad (worst joint)", lambda d: max(d["tracking"]["max_error_rad"]))
        column("rms error rad (worst joint)", lambda d: max(d["tracking"]["rms_error_rad"]))
        column("tool path error m", lambda d: d["tracking"]["end_effector_max_error_m"])
        column("final error rad (worst joint)", lambda d: max(d["tracking"]["final_error_rad"]))
        column("peak torque / sizing limit (worst joint)", lambda d: max(d["tracking"]["peak_applied_over_limit"]))
    if "tracking_samples" in parts:
        def over_samples(key):
            return lambda d: ("-" if d["tracking_samples"][key] is None
                              else max(np.ravel(d["tracking_samples"][key]["worst"])))

        column("samples: worst max error rad", over_samples("max_error_rad"))
        column("samples: worst final error rad", over_samples("final_error_rad"))
        column("samples: worst tool path error m", over_samples("end_effector_max_error_m"))
        column("samples diverged", lambda d: f"{d['tracking_samples']['diverged']}/{d['tracking_samples']['samples']}")
    if "margins" in parts:
        def worst(d, point, key):
            values = [c[key] for c in d["margins"][point]["loop_at_a_time"] if c[key] is not None]
            return min(values) if values else "unbounded"

        column("loop", lambda d: d["loop"])
        column("input: disk margin (multivariable)", lambda d: d["margins"]["input"]["multivariable"]["disk_margin"])
        column("input: disk margin (worst channel)", lambda d: worst(d, "input", "disk_margin"))
        column("input: phase margin deg (worst channel)", lambda d: worst(d, "input", "phase_margin_deg"))
        column("input: peak |S|", lambda d: d["margins"]["input"]["peak_sensitivity"])
        column("output: disk margin (multivariable)", lambda d: d["margins"]["output"]["multivariable"]["disk_margin"])
        column("output: peak |T|", lambda d: d["margins"]["output"]["peak_complementary_sensitivity"])
    if "limits" in parts:
        column("limited: meeting spec", lambda d: f"{d['limits']['meets_spec']}/9")
        column("limited: worst settling s", lambda d: worst_settling(d["limits"]["pairs"]))
        column("time saturated s", lambda d: max(d["limits"]["time_saturated_s"]))
        column("spec met within limits", lambda d: "yes" if d["limits"]["spec_met_within_limits"] else "no")
        column("steps no limit can hold", lambda d: ", ".join(map(str, d["limits"]["statically_infeasible_steps"]))
               or "none")
    return headers, rows


def experiment_figures(result, scenario, stem_prefix: Path, *, executor=None) -> list[Path]:
    """Write the experiment's figures as ``<stem_prefix>_<figure>.png/.svg``; returns the paths.

    ``executor`` (a process pool) draws the figures side by side, each in a worker (they are independent);
    inline by default."""
    # lazy: matplotlib, only for figures
    from . import plotting

    runs, spec = result.runs, scenario.search
    name = result.payload["experiment"]
    parts = set(result.payload["parts"])
    written, jobs = [], []  # jobs: (plotting function, args, kwargs), drawn at the end

    def draw(fn, *args, **kwargs):
        jobs.append((fn, args, kwargs))

    if "workspace" in parts:
        return plotting.workspace_map(result.payload, f"{stem_prefix}_map",
                                      f"{name}: moves from the design pose (q3 held), "
                                      f"{len(result.payload['cells'])} targets")
    if "tracking" in parts:
        written += plotting.tracking_plot(runs["tracking"], runs["trajectory"], f"{stem_prefix}_tracking",
                                          f"{name}: the large motion", lengths=scenario.arm.link_lengths,
                                          limits=result.payload["sizing_rule_limits_Nm"])
        return written
    if "drivetrain" in parts:
        cases = runs["drivetrain"]
        ideal = {f"{k} (ideal arm)": plotting.runs_series(v) for k, v in cases.get("ideal", {}).items()}
        for case, by_design in cases.items():
            if case == "ideal":
                continue
            draw(plotting.step_grid, {**{k: plotting.runs_series(v) for k, v in by_design.items()}, **ideal},
                 f"{stem_prefix}_{case}", f"{name}: {case.replace('_', ' ')}, steps of "
                 f"{result.payload['step_rad']:g} rad, unit-normalized", settle_max=spec.max_settling_time_s,
                 os_max=spec.max_overshoot_pct)
        draw(plotting.sweep_plot, result.payload["sweeps"], f"{stem_prefix}_sweeps",
             f"{name}: pairs meeting the spec against each effect's value")
        return plotting.render(jobs, executor)
    if "digital" in parts:
        written += plotting.rate_plot(runs["digital"], runs["continuous"], f"{stem_prefix}_rates",
                                      f"{name}: the spec against the controller's sample rate",
                                      settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
        return written
    steps = {k: plotting.runs_series(v["steps"]) for k, v in runs.items() if "steps" in v}
    if steps:
        draw(plotting.step_grid, steps, f"{stem_prefix}_steps", f"{name}: unit-normalized steps",
                                      settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
    limited = {k: v["limited"] for k, v in runs.items() if "limited" in v}
    if limited:
        draw(plotting.step_grid, {k: plotting.runs_series(v) for k, v in limited.items()},
                                      f"{stem_prefix}_limited_steps", f"{name}: steps with torque limits",
                                      settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
        effort = next(d["limits"]["effort_Nm"] for d in result.payload["designs"] if "limits" in d)
        draw(plotting.torque_grid, limited, effort, f"{stem_prefix}_limited_torques",
                                        f"{name}: applied torque with limits")
    dist = {k: v["disturbance"] for k, v in runs.items() if "disturbance" in v}
    if dist:
        d = scenario.disturbance
        draw(plotting.joint_traces, {k: (r.t, r.y) for k, r in dist.items()}, f"{stem_prefix}_disturbance",
                                         f"{name}: {d.shape} of {d.torque_Nm:g} N m on joint {d.joint}",
                                         "deviation [rad]")
    sigma = {k: v["sigma"] for k, v in runs.items() if "sigma" in v}
    if sigma:
        for point in ("input", "output"):
            draw(plotting.singular_value_plot, {k: v[point] for k, v in sigma.items()}, OMEGA,
                                                    f"{stem_prefix}_sigma_{point}",
                                                    f"{name}: loop broken at the plant {point}, the linear model "
                                                    "at the equilibrium")
        # one kind's loops, alone and with each observer (all kinds' 24 would hide each other): the report's
        # pole placement where it ran, else the first kind
        kinds = {d["name"]: d["kind"] for d in result.payload["designs"] if d["name"] in sigma}
        kind = "pole_placement" if "pole_placement" in kinds.values() else next(iter(kinds.values()))
        chosen = {k: v["input"]["Sjj"] for k, v in sigma.items() if kinds[k] == kind}
        draw(plotting.channel_loop_plot, chosen, OMEGA, f"{stem_prefix}_loops_input",
                                              f"{name}: {kind}, each torque channel's loop l_j = 1/S_jj - 1, broken "
                                              "at the plant input with the other channels closed (linear model at "
                                              "the equilibrium)", names=["u1", "u2", "u3"])
    noise = {k: v["noise"] for k, v in runs.items() if "noise" in v and v["noise"].x_hat is not None}
    if noise:
        # the same filter on every design: the traces differ by a hair (separation), so they are drawn once
        draw(plotting.joint_traces, {k: (r.t, (r.x_hat - r.dx)[:3]) for k, r in noise.items()},
                                         f"{stem_prefix}_estimation_error",
                                         f"{name}: estimation error of the joint angles, seed {scenario.noise.seed}",
                                         "x_hat - x [rad]", merge_rtol=0.02)
    return written + plotting.render(jobs, executor)


def settings_lines(payload: dict) -> list[str]:
    """What an experiment ran with, from its own JSON: the spec, the disturbance, the noise, the torque limits."""
    out = []
    spec = payload.get("spec")
    if spec:
        out.append(f"* Spec: overshoot <= {spec['max_overshoot_pct']:g} %, 2 % settling time <= "
                   f"{spec['max_settling_time_s']:g} s, on each of the 9 input-output pairs.")
    parts = set(payload["parts"])
    first = next((d for d in payload.get("designs", []) if d.get("status") != "failed"), {})
    if "disturbance" in parts and first:
        d = first["disturbance"]
        out.append(f"* Disturbance: {d['shape']} of {d['torque_Nm']:g} N m on joint {d['joint']} from "
                   f"t = {d['start_s']:g} s.")
    if "noise" in parts and first:
        n = first["noise"]
        out.append(f"* Noise: measurement intensity {n['measurement_intensity']} rad^2 s, torque intensity "
                   f"{n['process_intensity']} N^2 m^2 s, held {n['sample_period_s']:g} s, seed {n['seed']}.")
    if "limits_source" in payload:
        effort = next((d["limits"]["effort_Nm"] for d in payload["designs"] if "limits" in d), None)
        values = "" if effort is None else f"{[round(v, 4) for v in effort]} N m, "
        out.append(f"* Torque limits: {values}{payload['limits_source']}.")
    return out + ([""] if out else [])


def experiment_heading(payload: dict) -> str:
    """What the experiment's table is of: the experiment and its plant, or, for the margins, the linear loop
    they are taken on."""
    name, plant = payload["experiment"], payload["plant"]
    if "margins" in set(payload["parts"]):
        point = "the gravity-compensated equilibrium" if plant == "nonlinear" else "the scenario's operating point"
        return f"{name}: each controller that runs, linearized with the linear model at {point} ({plant} plant)"
    model = payload.get("model", {})
    used = f", designed on the {model['source']} model at {model['at']}" if "source" in model else ""
    return f"{name}, {plant} plant{used}"


def slowest_rate_table(payload: dict) -> tuple[list, list]:
    """(headers, rows) of the digital sweep's slowest rates: per design and velocity source, the slowest rate
    from which every faster rate of the sweep meets the spec."""
    rows = [[design, source, "none of the rates" if rate is None else rate]
            for design, by in payload["slowest_rate_meeting_spec_hz"].items() for source, rate in by.items()]
    return ["design", "velocity", "slowest rate Hz meeting the spec"], rows


def experiment_sections(payload: dict) -> list[tuple[str, list, list]]:
    """The experiment's tables as ``(caption, headers, rows)``: its main table (designs equal as printed merged
    into one row, ``lqr = time_varying_lqr``, said in the caption) and, for the digital sweep, its slowest
    rates."""
    headers, rows = experiment_table(payload)
    caption = experiment_heading(payload)
    if "digital" in set(payload["parts"]):
        return [(caption, headers, rows),
                ("slowest sample rate meeting the spec, every faster rate of the sweep meeting it too",
                 *slowest_rate_table(payload))]
    if "drivetrain" in set(payload["parts"]):
        return [(caption + f"; a pair meets the spec when it also ends within "
                 f"{payload['spec']['max_final_error_pct']:g} % of its step", headers, rows),
                ("where each design stops meeting the spec, each effect swept alone", *drivetrain_threshold_table(payload))]
    headers, rows, merged = merge_identical_rows(headers, rows)
    if merged:
        caption += (f"; {merged} design{'s' if merged > 1 else ''} equal as printed to another merged into its row "
                    "(a = b)")
    return [(caption, headers, rows)]


def experiment_markdown(payload: dict, figures: list[Path], header: str | None = None) -> str:
    """The settings, the tables and the figures (PNG) as Markdown."""

    lines = [header or f"# arm-drake experiment {payload['experiment']} ({payload['plant']} plant)", ""]
    lines += settings_lines(payload)
    for caption, headers, rows in experiment_sections(payload):
        lines += [f"{caption}:", "", format_table(headers, rows, markdown=True), ""]
    for f in figures:
        if f.suffix == ".png":
            lines += [f"![{f.stem}]({f.name})", ""]
    return "\n".join(lines)


def write_experiment(result, scenario, out: Path, *, executor=None) -> Path:
    """``out/<name>/``: results.json, report.md (and the same as a self-contained report.html) and the figures,
    swapped in whole."""

    name = result.payload["experiment"]
    target = Path(out) / name
    with atomic_folder(target) as work:
        write_text_atomic(work / "results.json", to_json(result.payload) + "\n")
        figures = experiment_figures(result, scenario, work / name, executor=executor)
        text = experiment_markdown(result.payload, figures)
        write_text_atomic(work / "report.md", text)
        write_text_atomic(work / "report.html", markdown_to_html(text, work, f"arm-drake experiment {name}"))
    return target


__all__ = ["drivetrain_table", "drivetrain_threshold_table", "experiment_figures", "experiment_heading", "experiment_markdown", "experiment_sections", "experiment_table",
           "slowest_rate_table", "write_experiment"]
