"""The ``drivetrain`` part: every design with each drivetrain effect, all of them, and each effect swept."""

from __future__ import annotations

from ...config.schema import Scenario
from ...experiments.metrics import NOT_SETTLED, OFF_TARGET
from . import PartView


def drivetrain_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): one row per case and design of the drivetrain experiment."""
    headers = ["case", "design", "meeting spec", "max final error rad", "worst settling s", "worst overshoot %",
               "limit cycle", "peak torque N m", "peak current A", "peak voltage V"]
    rows = []
    for case in payload["cases"]:
        for d in case["designs"]:
            if d["status"] != "ok":
                rows.append([case["name"], d["design"], f"failed: {d['reason']}", *["-"] * 7])
                continue
            cycle = (f"{d['limit_cycle_amplitude_rad']:.3g} rad, {d['limit_cycle_period_s']:.3g} s"
                     if d["limit_cycle"] else "none")
            off = d.get("pairs_settled_off_target", 0)
            rows.append([case["name"], d["design"],
                         f"{d['pairs_meeting_spec']}/9" + (f" ({off} {OFF_TARGET})" if off else ""),
                         d["max_final_error_rad"],
                         NOT_SETTLED if d["max_settling_time_s"] is None else d["max_settling_time_s"],
                         d["max_overshoot_pct"], cycle, max(d["peak_torque_Nm"]),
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


def best_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): per case, the design meeting the spec on the most pairs and what it costs."""
    rows = []
    for b in payload["best"]:
        if b["design"] is None:
            rows.append([b["case"], "every design failed", "-", "-", "-", "-"])
            continue
        rows.append([b["case"], b["design"], f"{b['pairs_meeting_spec']}/9",
                     ", ".join(f"{v:.3g}" for v in b["peak_torque_Nm"]), b["input_disk_margin"],
                     b["output_disk_margin"]])
    return ["case", "best design", "meeting spec", "peak torque N m (joints 1-3)", "disk margin in",
            "disk margin out"], rows


#: What each case puts on the arm, from its drivetrain's JSON.
def _effect(case: dict) -> str:
    d, name = case["drivetrain"], case["name"]
    parts = []
    if name in ("friction", "all"):
        parts.append(f"{d['coulomb_friction_Nm'][0]:g} N m Coulomb and {d['viscous_friction_Nm_s_per_rad'][0]:g} "
                     "N m s/rad viscous friction")
    if name in ("backlash", "all") and any(d["backlash_rad"]):
        parts.append(f"{d['backlash_rad'][0]:g} rad of play")
    if name in ("elasticity", "all"):
        parts.append(f"{d['joint_stiffness_Nm_per_rad'][0]:g} N m/rad joints")
    if name in ("motor_limits", "all") and d["motor"] is not None:
        parts.append(f"a {d['motor']['current_limit_A'][0]:g} A motor")
    return ", ".join(parts)


def drivetrain_findings(payload: dict) -> list[str]:
    """One sentence per effect (and all of them): the design meeting the spec on the most pairs and at what
    cost, beside the report's pole placement."""
    cases = {c["name"]: c for c in payload["cases"]}
    out = []
    for b in payload["best"]:
        if b["case"] == "ideal":
            continue
        case = cases[b["case"]]
        what = "With everything at once" if b["case"] == "all" else f"With {b['case'].replace('_', ' ')}"
        head = f"{what} ({_effect(case)})"
        if b["design"] is None:
            out.append(f"{head}: every design failed.")
            continue
        report = next((d for d in case["designs"] if d["design"] == "pole_placement"), None)
        tail = ""
        if report is not None and b["design"] != "pole_placement":
            tail = (f"; the report's pole placement {report['pairs_meeting_spec']}/9" if report["status"] == "ok"
                    else "; the report's pole placement failed")
        out.append(f"{head}: {b['design']} meets the spec on {b['pairs_meeting_spec']}/9 pairs, its torque peaking "
                   f"at {max(b['peak_torque_Nm']):.3g} N m, with disk margins of {b['input_disk_margin']:.3g} at "
                   f"the plant input and {b['output_disk_margin']:.3g} at its output{tail}.")
    return out


def _tables(payload):
    return [("; per case, the design meeting the spec on the most pairs (ties: the larger input disk margin, then "
             f"the smaller peak torque); the margins: {payload['margins_note']}", *best_table(payload)),
            (f"; a pair meets the spec when it also ends within {payload['spec']['max_final_error_pct']:g} % of its "
             "step", *drivetrain_table(payload)),
            ("where each design stops meeting the spec, each effect swept alone", *drivetrain_threshold_table(payload))]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    spec, name, payload = scenario.search, result.payload["experiment"], result.payload
    cases = result.runs["drivetrain"]
    # the kinds as the report designs them and each case's best design (every remedy would crowd the grid)
    remedies = {d["name"] for d in payload["designs"] if "remedies" in d}
    best = {b["case"]: b["design"] for b in payload["best"]}
    ideal = {f"{k} (ideal arm)": plotting.runs_series(v) for k, v in cases.get("ideal", {}).items()
             if k not in remedies}
    for case, by_design in cases.items():
        if case == "ideal":
            continue
        shown = {k: v for k, v in by_design.items() if k not in remedies or k == best.get(case)}
        draw(plotting.step_grid, {**{k: plotting.runs_series(v) for k, v in shown.items()}, **ideal},
             f"{stem}_{case}", f"{name}: {case.replace('_', ' ')}, steps of {payload['step_rad']:g} rad, "
             "unit-normalized", settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
    draw(plotting.sweep_plot, payload["sweeps"], f"{stem}_sweeps", f"{name}: pairs meeting the spec against each "
         "effect's value")


VIEWS = (PartView(name="drivetrain", tables=_tables, figures=_figures, findings=drivetrain_findings),)
