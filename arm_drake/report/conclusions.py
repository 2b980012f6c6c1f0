"""Section 9 of ``arm-drake reproduce``: the report's conclusions, each against this package's evidence.

The report concludes that state feedback (SF) beats the observer-based
compensator (OBC) for "its simplicity, reduced sensitivity to model errors,
robustness, reduced computational overhead, and ease of implementation", that
it "directly utilizes available state information", and leaves disturbances
to future work. Each row's verdict is computed from the numbers beside it
(nothing is written in advance): *supported*, *not supported*, or *depends*
(and on what).
"""

from __future__ import annotations

import dataclasses

from ..config.schema import Scenario
from ..experiments.suite import run_experiment
from .tables import format_table

#: The digital evidence: the report's design at these rates, each velocity source.
CONCLUSION_RATES_HZ = [5.0, 10.0, 20.0, 50.0, 200.0]


#: What the evidence keeps of each sampled run.
RUN_FIELDS = ("sample_rate_hz", "delay_samples", "encoder_counts_per_rev", "velocity_source", "n_meeting_spec")


def _fmt(v, digits=3):
    return "-" if v is None else f"{v:.{digits}g}"


#: The designs whose margins the conclusions compare: the report's state feedback and its two observers.
MARGIN_DESIGNS = ("pole_placement", "pole_placement+luenberger", "pole_placement+kalman")


def conclusions_runs(cfg: Scenario, *, executor=None) -> dict:
    """The experiments the verdicts rest on, which need nothing of the other sections: the margins of
    :data:`MARGIN_DESIGNS` and the report's design sampled at :data:`CONCLUSION_RATES_HZ` (``{"margins",
    "digital"}``, their payloads); ``executor`` runs their designs and runs."""
    margins = run_experiment("margins", cfg, "nonlinear", only=MARGIN_DESIGNS, executor=executor).payload
    digital_cfg = dataclasses.replace(cfg, digital=dataclasses.replace(
        cfg.digital, sample_rates_hz=list(CONCLUSION_RATES_HZ), designs=["pole_placement"]))
    digital = run_experiment("digital", digital_cfg, "nonlinear", executor=executor).payload
    return {"margins": margins, "digital": digital}


def conclusions_evidence(cfg: Scenario, results: dict, *, executor=None, runs: dict | None = None) -> dict:
    """The numbers the verdicts rest on (into ``results["conclusions"]``): ``runs`` (:func:`conclusions_runs`,
    run here on ``executor`` when not given) with sections 4 and 7 of ``results``."""
    pairs = results["compare"]["pairs"]
    diag = [p for p in pairs if p["input"] == p["output"]]
    worst = {k: max(p[k] for p in diag) for k in ("sf_settling_time_s", "obc_settling_time_s",
                                                   "obc_estimation_error_settling_time_s")}
    runs = conclusions_runs(cfg, executor=executor) if runs is None else runs
    names, margins, digital = MARGIN_DESIGNS, runs["margins"], runs["digital"]
    by = {d["name"]: d["margins"] for d in margins["designs"]}
    # the margins with the gain range [dB] and phase [deg] each guarantees (for the bottom line), and the margins
    disk_full = {point: {n: by[n][point]["multivariable"] for n in names} for point in ("input", "output")}
    disk = {point: {n: m["disk_margin"] for n, m in by_name.items()} for point, by_name in disk_full.items()}
    coarse = next(r for r in digital["runs"] if r["delay_samples"] or r["encoder_counts_per_rev"] is not None)
    disturbance = {d["kind"]: d["disturbance"] for d in results["compare_designs"]["designs"]}
    offset = {k: max(v["steady_state_error_rad"]) if v.get("steady_state_error_rad") else None
              for k, v in disturbance.items()}
    return {"fig5_worst_diagonal_settling_s": worst, "disk_margin": disk, "disk": disk_full,
            "digital_coarse": {k: coarse[k] for k in RUN_FIELDS},
            "digital_runs": [{k: r[k] for k in RUN_FIELDS} for r in digital["runs"]],
            "slowest_rate_meeting_spec_hz": digital["slowest_rate_meeting_spec_hz"]["pole_placement"],
            "digital_rates_hz": digital["sample_rates_hz"], "update_cost": digital["update_cost"],
            "disturbance_offset_rad": offset}


def conclusion_rows(ev: dict) -> list[list[str]]:
    """One row per claim: claim, evidence, verdict (computed from ``ev``)."""
    rows = []
    s = ev["fig5_worst_diagonal_settling_s"]
    same = abs(s["sf_settling_time_s"] - s["obc_settling_time_s"]) <= 1e-6 * s["sf_settling_time_s"]
    slower = s["obc_estimation_error_settling_time_s"] - s["sf_settling_time_s"]
    rows.append(["SF settles faster than OBC (Fig5)",
                 f"worst diagonal settling: SF {_fmt(s['sf_settling_time_s'])} s, OBC {_fmt(s['obc_settling_time_s'])} "
                 f"s, OBC with the initial estimation error {_fmt(s['obc_estimation_error_settling_time_s'])} s",
                 (f"not supported: equal responses when the observer starts at the true state (the separation "
                  f"principle); the initial estimation error moves the worst settling by {slower:+.3g} s" if same else
                  "supported" if s["sf_settling_time_s"] < s["obc_settling_time_s"] else "not supported")])
    c = ev["update_cost"]
    ideal, diff, obs = (c[k]["multiply_adds"] for k in ("ideal", "difference", "observer"))
    rows.append(["simplicity, reduced computational overhead, ease of implementation",
                 f"multiply-adds per update: SF on measured velocities {ideal}, SF on differenced encoder angles "
                 f"{diff}, SF on a discrete observer (what OBC runs) {obs}",
                 "supported" if ideal < obs and diff < obs else "not supported"])
    d = ev["disk_margin"]
    sf_in, sf_out = d["input"]["pole_placement"], d["output"]["pole_placement"]
    obs_in = min(v for k, v in d["input"].items() if "+" in k)
    obs_out = max(v for k, v in d["output"].items() if "+" in k)
    better_in, worse_out = sf_in > obs_in, sf_out < obs_out
    verdict = ("depends: on where the error enters: more margin at the plant input (torque gain and phase), "
               "less at the measured signals" if better_in and worse_out else
               "supported" if better_in else "not supported")
    rows.append(["reduced sensitivity to model errors, robustness",
                 f"multivariable disk margin at the plant input: SF {_fmt(sf_in)}, OBC (Luenberger / Kalman) "
                 f"{_fmt(d['input']['pole_placement+luenberger'])} / {_fmt(d['input']['pole_placement+kalman'])}; "
                 f"at the measured signals: SF {_fmt(sf_out)} (6 states), OBC "
                 f"{_fmt(d['output']['pole_placement+luenberger'])} / {_fmt(d['output']['pole_placement+kalman'])} "
                 "(3 angles); the Monte Carlo sweep runs SF only", verdict])
    r = ev["slowest_rate_meeting_spec_hz"]
    rows.append(["directly utilizes available state information",
                 f"slowest sample rate meeting the spec (of {', '.join(f'{x:g}' for x in ev['digital_rates_hz'])} "
                 f"Hz): measured velocities {_fmt(r['ideal'])} Hz, differenced encoder angles "
                 f"{_fmt(r['difference'])} Hz, discrete observer {_fmt(r['observer'])} Hz",
                 "depends: on velocities being measured; the arm's encoders give angles only" +
                 (", and differencing them needs a faster loop than the observer"
                  if r["difference"] is not None and r["observer"] is not None and r["difference"] > r["observer"]
                  else "")])
    off = ev["disturbance_offset_rad"]
    rows.append(["future work: disturbances",
                 f"section 7: the step disturbance leaves a steady offset of {_fmt(off.get('pole_placement'))} rad "
                 f"under the report's state feedback, {_fmt(off.get('integral'))} rad with integral action",
                 "done here: state feedback alone keeps an offset; integral action removes it"
                 if (off.get("pole_placement") or 0) > 10 * (off.get("integral") or 0) else "done here"])
    return rows


def conclusions_section(cfg: Scenario, results: dict, progress, *, executor=None, run=None) -> list[str]:
    """Section 9's Markdown; the evidence goes into ``results["conclusions"]``. ``run``, when given, is
    :func:`conclusions_runs` started earlier: its ``result()`` is taken here."""
    progress("the report's conclusions, tested: margins and sampled runs of its design")
    ev = conclusions_evidence(cfg, results, executor=executor, runs=None if run is None else run.result())
    rows = conclusion_rows(ev)
    results["conclusions"] = {"evidence": ev, "rows": [dict(zip(("claim", "evidence", "verdict"), r)) for r in rows]}
    return [
        "## 9. The report's conclusions, tested",
        "",
        "Each claim of the report's conclusion beside this run's evidence (`arm-drake experiment margins`, "
        "`arm-drake experiment digital`, sections 4 and 7), and the verdict those numbers give.",
        "",
        format_table(["claim", "evidence", "verdict"], rows, markdown=True),
        "",
    ]


__all__ = ["CONCLUSION_RATES_HZ", "MARGIN_DESIGNS", "conclusion_rows", "conclusions_evidence", "conclusions_runs",
           "conclusions_section"]
