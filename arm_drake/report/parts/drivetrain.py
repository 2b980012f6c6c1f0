"""The ``drivetrain`` part: every design with each drivetrain effect, all of them, and each effect swept."""

from __future__ import annotations

from ...config.schema import Scenario
from . import PartView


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


def _tables(payload):
    return [(f"; a pair meets the spec when it also ends within {payload['spec']['max_final_error_pct']:g} % of its "
             "step", *drivetrain_table(payload)),
            ("where each design stops meeting the spec, each effect swept alone", *drivetrain_threshold_table(payload))]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    spec, name, payload = scenario.search, result.payload["experiment"], result.payload
    cases = result.runs["drivetrain"]
    ideal = {f"{k} (ideal arm)": plotting.runs_series(v) for k, v in cases.get("ideal", {}).items()}
    for case, by_design in cases.items():
        if case == "ideal":
            continue
        draw(plotting.step_grid, {**{k: plotting.runs_series(v) for k, v in by_design.items()}, **ideal},
             f"{stem}_{case}", f"{name}: {case.replace('_', ' ')}, steps of {payload['step_rad']:g} rad, "
             "unit-normalized", settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
    draw(plotting.sweep_plot, payload["sweeps"], f"{stem}_sweeps", f"{name}: pairs meeting the spec against each "
         "effect's value")


VIEWS = (PartView(name="drivetrain", tables=_tables, figures=_figures),)
