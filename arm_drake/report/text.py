"""What the commands print on a terminal, from their JSON: one function a command, so the command line only
parses, runs and prints."""

from __future__ import annotations

import numpy as np

from ..experiments.metrics import settling_cell
from .tables import format_table

#: Said once above a table of input-output pairs.
PAIR_NOTE = "pair i-j: a step on reference input i, seen on output j (joint angle j); metrics per unit step"


def used(source: str, at: str, plant: str) -> dict:
    """What a command ran on, for its JSON: the model source, the operating point, the plant."""
    return {"source": source, "at": at, "plant": plant}


def used_line(source: str, at: str, plant: str) -> str:
    """The same, as the first line of a command's text output."""
    point = {"report": "the report's point (tau = 0, not an equilibrium)",
             "equilibrium": "the gravity-compensated equilibrium u0 = g(q0)"}.get(at, at)
    return f"model {source} at {point}; {plant} plant"


def search_text(payload: dict, *, message: str, csv: str | None = None) -> str:
    """``arm-drake search``: the best pattern's pairs."""
    lines = [used_line(payload["source"], payload["at"], payload["plant"]), message,
             f"placement: {payload['placement']}", PAIR_NOTE,
             format_table(["pair", "overshoot %", "settling s"],
                          [[f"{p['input']}-{p['output']}", p["overshoot_pct"], p["settling_time_s"]]
                           for p in payload["pairs"]])]
    return "\n".join(lines + ([f"table: {csv}"] if csv else []))


def simulate_text(payload: dict) -> str:
    """``arm-drake simulate``: the nine pairs' metrics."""
    return "\n".join([
        used_line(payload["source"], payload["at"], payload["plant"]),
        f"{payload['diagram']}: alpha {payload['alpha'] and tuple(payload['alpha'])}, step {payload['step_rad']} rad",
        PAIR_NOTE,
        format_table(["pair", "overshoot %", "settling s", "rise s", "ss error", "peak command N m/rad",
                      "peak applied N m/rad"],
                     [[f"{p['input']}-{p['output']}", p["overshoot_pct"], settling_cell(p),
                       p["rise_time_s"] if p["rise_time_s"] is not None else "-", p["steady_state_error"],
                       p["peak_command_Nm_per_rad"], p["peak_applied_Nm_per_rad"]] for p in payload["pairs"]])])


def compare_text(payload: dict) -> str:
    """``arm-drake compare``: the four variants' settling times per pair."""
    return "\n".join([
        used_line(payload["source"], payload["at"], payload["plant"]),
        format_table(["pair", "SF s", "OBC Eq20 s", "OBC Eq20 + error s", "report code s"],
                     [[f"{p['input']}-{p['output']}", p["sf_settling_time_s"], p["obc_settling_time_s"],
                       p["obc_estimation_error_settling_time_s"], p["obc_report_code_settling_time_s"]]
                      for p in payload["pairs"]])])


def sample_text(payload: dict) -> str:
    """``arm-drake robustness --sample K``: the sample's parameters and each design's pairs."""
    lines = [f"sample {payload['k']} (seed {payload['seed']}): parameters / nominal",
             format_table(["parameter", "value / nominal"], list(payload["parameters"].items()))]
    for des in payload["designs"]:
        lines += [f"{des['name']}:",
                  format_table(["pair", "overshoot %", "settling s", "ss error"],
                               [[f"{p['input']}-{p['output']}", "-" if p["overshoot_pct"] is None else p["overshoot_pct"],
                                 settling_cell(p),
                                 "-" if p["steady_state_error"] is None else p["steady_state_error"]]
                                for p in des["pairs"]])]
    return "\n".join(lines)


def excitation_text(log, ident, path) -> str:
    """``arm-drake excite``: what was logged, how, and the torques it took."""
    return "\n".join([
        f"wrote {path}: {log.t.size} samples over {log.t[-1]:g} s, every {ident.sample_period_s:g} s",
        f"motion: {ident.harmonics} harmonics of {ident.base_frequency_hz:g} Hz about operating_point.q, the best "
        f"of {ident.candidates} candidates (seed {ident.seed}); regressor condition number {log.condition_number:.4g}",
        f"tracked by {ident.design}; noise {ident.measurement_noise_std_rad:g} rad on the angles, "
        f"{ident.torque_noise_std_Nm:g} N m on the torques",
        f"peak |u| per joint [N m]: {', '.join(f'{v:.4g}' for v in np.max(np.abs(log.u), axis=1))}"])


def identification_text(res: dict) -> str:
    """``arm-drake identify``: the base parameters, the friction, M(q0), g(q0) and the held-out check."""
    rms = res["validation"]["torque_rms_error_Nm"]
    lines = [f"identified from {res['data']}: {res['fit']['rows']} rows (filter {res['fit']['filter_window_samples']} "
             f"samples, condition number {res['fit']['condition_number']:.4g})",
             format_table(["base parameter", "estimate", "std error"],
                          [[b["name"], b["estimate"], b["std_error"]] for b in res["base_parameters"]]), "",
             format_table(["joint", "viscous N m s/rad", "std error", "Coulomb N m", "std error"],
                          [[f["joint"], f["viscous_Nm_s_per_rad"], f["viscous_std_error"], f["coulomb_Nm"],
                            f["coulomb_std_error"]] for f in res["friction"]]), "",
             f"M(q0) [kg m^2]: {np.round(res['mass_matrix_at_q0'], 6).tolist()}",
             f"g(q0) [N m]: {np.round(res['gravity_at_q0_Nm'], 6).tolist()}",
             f"held-out torque rms error [N m]: {', '.join(f'{v:.3g}' for v in rms)} "
             f"({res['validation']['samples']} samples)"]
    if "written_scenario" in res:
        worst = max(abs(v) for v in res["written_scenario"]["base_parameter_residual"])
        lines.append(f"wrote {res['written_scenario']['path']}: a physical arm with these base parameters (largest "
                     f"miss {worst:.3g}: the link axes hold the centres of mass)")
    return "\n".join(lines)


__all__ = ["PAIR_NOTE", "compare_text", "excitation_text", "identification_text", "sample_text", "search_text",
           "simulate_text", "used", "used_line"]
