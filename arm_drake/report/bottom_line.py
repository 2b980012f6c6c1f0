"""The bottom line of ``arm-drake reproduce``: the report's design on a real arm, near the top of ``report.md``.

A controls engineer comes to the report with one question: does its design work on an arm that is
nonlinear, sampled by a processor, read through encoders, built with parameter errors, moved across its
workspace, and pushed by a gain or phase change? Every answer here is this run's number (never typed in),
each with its verdict and the section that shows it:

* the spec at the pose, on the nonlinear arm (section 7's ``compare-designs``);
* the slowest sample rate by velocity source, and the run with a delay and a coarse encoder (section 9's
  sampled runs);
* a small Monte Carlo over the scenario's parameter spreads, the workspace map and the large motion, run
  here for the report's design alone (section 10);
* the balanced disk margins at the plant input and output, with the simultaneous gain range and phase
  each guarantees (section 9's ``margins``).

The values go into ``results["bottom_line"]``; a test checks that each equals the JSON value it summarizes.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

from ..config.schema import Scenario
from ..experiments.metrics import NOT_SETTLED
from ..experiments.parallel import InlineExecutor
from ..experiments.robustness import make_job, run_sweep, summarize
from ..experiments.suite import run_experiment
from .tables import format_table

#: The report's design, as a registered kind.
DESIGN = "pole_placement"

#: Perturbed arms of the bottom line's Monte Carlo (``robustness.uncertainty``, ``robustness.seed``): enough
#: to see the spread in about a second, not the full ``arm-drake robustness`` sweep.
BOTTOM_LINE_SAMPLES = 16

#: The gain change [dB] every channel should survive at once for a margin to be called comfortable: a factor
#: 2, the classical single-loop rule of thumb (6 dB), asked here of the balanced disk margin
#: (alpha >= 2/3 guarantees it, with 36.9 deg of phase).
COMFORTABLE_GAIN_DB = 20 * math.log10(2.0)


def _fmt(v, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def _rates(v) -> str:
    return "no rate tried" if v is None else f"{v:g} Hz"


def beyond_pose_evidence(cfg: Scenario, *, executor=None) -> dict:
    """The report's design on perturbed arms, over the workspace and along the large motion (section 10).

    Runs ``BOTTOM_LINE_SAMPLES`` arms of ``robustness.uncertainty``, ``experiment workspace`` and
    ``experiment tracking``, each for :data:`DESIGN` alone.
    """
    # the report's design in each section, whichever designs the scenario's own sections list
    cfg = dataclasses.replace(cfg, robustness=dataclasses.replace(cfg.robustness, samples=BOTTOM_LINE_SAMPLES,
                                                                  designs=[DESIGN]),
                              workspace=dataclasses.replace(cfg.workspace, designs=[DESIGN]),
                              trajectory=dataclasses.replace(cfg.trajectory, designs=[DESIGN]))
    rb = cfg.robustness
    job = make_job(cfg)
    with InlineExecutor() if executor is None else contextlib.nullcontext(executor) as ex:
        robustness = summarize(run_sweep(job, rb.samples, block=rb.block, executor=ex))
    workspace = run_experiment("workspace", cfg, executor=executor).payload
    tracking = run_experiment("tracking", cfg, executor=executor).payload
    return {"robustness": robustness, "workspace": workspace, "tracking": tracking}


def _design(payload: dict) -> dict:
    return next(d for d in payload["designs"] if d["name"] == DESIGN)


def bottom_line_findings(results: dict, beyond: dict, spec) -> list[dict]:
    """One finding per question: ``{"finding", "values", "verdict", "section", "sentence"}``, every value taken
    from ``results`` (the run's JSON) or ``beyond`` (:func:`beyond_pose_evidence`)."""
    ev = results["conclusions"]["evidence"]
    out = []

    def add(finding, values, verdict, *, section, sentence):
        out.append({"finding": finding, "values": values, "verdict": verdict, "section": section,
                    "sentence": f"**{verdict}.** {sentence} (section {section})."})

    pose = _design(results["compare_designs"])
    if pose.get("status") == "failed":  # the run itself is the finding
        add("the spec at the pose", {"pairs_meeting_spec": 0, "reason": pose["reason"]}, "Fails on the nonlinear arm",
            section=7, sentence=f"At the pose, on the nonlinear arm, the report's design fails: {pose['reason']}")
    else:
        pairs, n = pose["pairs"], pose["meets_spec"]
        worst_os = max(p["overshoot_pct"] for p in pairs)
        worst_ts = max(p["settling_time_s"] for p in pairs) if all(p["settled"] for p in pairs) else None
        add("the spec at the pose", {"pairs_meeting_spec": n, "max_overshoot_pct": worst_os,
                                     "max_settling_time_s": worst_ts},
            "Meets the spec" if n == 9 else f"Misses the spec on {9 - n} of 9 pairs", section=7,
            sentence=f"On the nonlinear arm at the pose, the report's design meets the spec (overshoot <= "
                     f"{spec.max_overshoot_pct:g} %, settling <= {spec.max_settling_time_s:g} s) on {n}/9 pairs: "
                     f"worst overshoot {_fmt(worst_os)} %, worst settling time "
                     f"{_fmt(worst_ts) + ' s' if worst_ts is not None else NOT_SETTLED}")

    slow = ev["slowest_rate_meeting_spec_hz"]
    tried = ", ".join(f"{r:g}" for r in ev["digital_rates_hz"])
    add("the slowest sample rate", dict(slow),
        "Meets the spec when sampled fast enough" if all(v is not None for v in slow.values())
        else "Misses the spec at every rate tried for some velocity source", section=9,
        sentence=f"Run by a processor (zero-order hold, of {tried} Hz), it meets the spec from {_rates(slow['ideal'])} with "
        f"measured velocities, from {_rates(slow['difference'])} with differenced encoder angles and from "
        f"{_rates(slow['observer'])} with a discrete observer")

    c = ev["digital_coarse"]
    add("encoder and delay", dict(c),
        "Meets the spec" if c["n_meeting_spec"] == 9 else f"Misses the spec on {9 - c['n_meeting_spec']} of 9 pairs",
        section=9, sentence=f"At {c['sample_rate_hz']:g} Hz with a delay of {c['delay_samples']} "
                            f"sample{'' if c['delay_samples'] == 1 else 's'} and a "
                            f"{c['encoder_counts_per_rev']}-count encoder (differenced angles), it meets the spec "
                            f"on {c['n_meeting_spec']}/9 pairs")

    rb = beyond["robustness"]
    d = rb["designs"][0]
    spreads = ", ".join(f"{k.replace('_', ' ')} +-{100 * v:g} %" for k, v in rb["uncertainty"].items()
                        if isinstance(v, (int, float)) and v)
    dist = d["distributions"]
    values = {"samples": rb["samples"], "n_meeting_spec": d["n_meeting_spec"],
              "fraction_meeting_spec": d["fraction_meeting_spec"],
              "worst_settling_time_s": dist["max_settling_time_s"]["worst"],
              "worst_steady_state_error": dist["max_steady_state_error"]["worst"]}
    missed = rb["samples"] - d["n_meeting_spec"]
    sse = values["worst_steady_state_error"]
    # the report's spec (overshoot, settling to the response's own final value) does not count an offset: a
    # perturbed arm's gravity is not the nominal one the design compensates, so say how far off it settles
    band = 0.02
    verdict = (f"Misses the spec on {missed} of {rb['samples']} arms" if missed else
               f"Meets the spec on all {rb['samples']} arms" + ("" if sse is None or sse <= band else
                                                               ", but settles off the target"))
    add("parameter errors", values, verdict, section=10,
        sentence=f"On {rb['samples']} arms drawn with {spreads} ({rb['uncertainty']['distribution']}, seed {rb['seed']}), "
        f"designed on the nominal one, it meets the spec on {d['n_meeting_spec']}/{rb['samples']}; the worst "
        f"settling time is {_fmt(values['worst_settling_time_s'])} s, and the worst arm settles "
        f"{_fmt(None if sse is None else 100 * sse)} % of the step away from the target, which the spec (overshoot "
        f"and settling to the response's own final value) does not count")

    ws = beyond["workspace"]
    frac = _design(ws)["fraction_meeting_spec"]
    cells = len(ws["cells"])
    add("the workspace", {"fraction_meeting_spec": frac, "cells": cells},
        "Meets the spec across the workspace" if frac == 1.0 else "A design for the pose, not the workspace", section=10,
        sentence=f"Of {cells} moves from the pose across the workspace (offsets of q1 up to "
        f"+-{max(map(abs, ws['workspace']['q1_offsets_rad'])):g} rad, of q2 up to "
        f"+-{max(map(abs, ws['workspace']['q2_offsets_rad'])):g} rad), {100 * frac:.0f} % meet the spec and end within "
        f"{ws['spec']['max_final_error_pct']:g} % of the move")

    tr = beyond["tracking"]
    t = _design(tr)["tracking"]
    waypoints = tr["trajectory"]["waypoints_rad"]
    move = max(abs(b - a) for a, b in zip(waypoints[0], waypoints[-1]))
    lag, final = max(t["max_error_rad"]), max(t["final_error_rad"])
    limit = ws["spec"]["max_final_error_pct"] / 100 * move
    add("a large motion", {"max_error_rad": lag, "final_error_rad": final, "largest_move_rad": move,
                           "end_effector_max_error_m": t["end_effector_max_error_m"]},
        "Tracks a large motion" if lag <= limit else "Lags behind a large motion", section=10,
        sentence=f"Along the large motion (a {tr['trajectory']['profile']} move of up to {move:.3g} rad per joint in "
        f"{tr['trajectory']['duration_s']:g} s), it lags up to {lag:.3g} rad ({math.degrees(lag):.1f} deg; the tool "
        f"{100 * t['end_effector_max_error_m']:.3g} cm) and ends {final:.3g} rad off, against "
        f"{ws['spec']['max_final_error_pct']:g} % of the move ({limit:.3g} rad)")

    disk = ev["disk"]
    for point, where in (("input", "plant input (the torques)"), ("output", "plant output (the measured signals)")):
        m = disk[point][DESIGN]
        low, high = m["disk_gain_margin_db"]
        obs = disk[point].get(f"{DESIGN}+luenberger")
        comfortable = high is None or high >= COMFORTABLE_GAIN_DB
        gain_text = ("any gain increase" if high is None else
                     f"gains of {10 ** (low / 20):.2f}x to {10 ** (high / 20):.2f}x ({low:+.1f} to {high:+.1f} dB)")
        add(f"disk margin at the {point}", {"disk_margin": m["disk_margin"], "disk_gain_margin_db": [low, high],
                                            "disk_phase_margin_deg": m["disk_phase_margin_deg"],
                                            "with_luenberger": None if obs is None else obs["disk_margin"]},
            "Comfortable" if comfortable else "Thin", section=9,
            sentence=f"At the {where}, its balanced disk margin is {m['disk_margin']:.3g}: the loop stays stable for "
            f"{gain_text} or phase changes of +-{m['disk_phase_margin_deg']:.1f} deg, on every channel at once "
            f"({'at least' if comfortable else 'less than'} the 6 dB rule of thumb)"
            + ("" if obs is None else f"; with its Luenberger observer it is {obs['disk_margin']:.3g}"))
    return out


def beyond_pose_section(beyond: dict) -> list[str]:
    """Section 10's Markdown: the evidence the bottom line draws on that no other section shows."""
    rb, ws, tr = beyond["robustness"], beyond["workspace"], beyond["tracking"]
    d = rb["designs"][0]
    rows = [[k.replace("_", " "), _fmt(v["median"]), _fmt(v["p95"]), _fmt(v["worst"])]
            for k, v in d["distributions"].items()]
    t = _design(tr)["tracking"]
    return [
        "## 10. Beyond the pose: parameter errors, the workspace, a large motion",
        "",
        f"The report's design ({DESIGN}) alone. On {rb['samples']} perturbed arms (`arm-drake robustness "
        f"--samples {rb['samples']}`, seed {rb['seed']}), {d['n_meeting_spec']} meet the spec:",
        "",
        format_table(["per arm, over its 9 pairs", "median", "95th percentile", "worst"], rows, markdown=True),
        "",
        f"Over the workspace (`arm-drake experiment workspace`, {len(ws['cells'])} moves from the pose): "
        f"{100 * _design(ws)['fraction_meeting_spec']:.0f} % meet the spec. Along the large motion "
        "(`arm-drake experiment tracking`): largest error per joint "
        f"{[round(float(v), 4) for v in t['max_error_rad']]} rad, final error "
        f"{[round(float(v), 4) for v in t['final_error_rad']]} "
        f"rad, tool {t['end_effector_max_error_m']:.3g} m.",
        "",
    ]


def bottom_line_section(findings: list[dict]) -> list[str]:
    """The bottom line's Markdown: one sentence per finding."""
    return ["## Bottom line: the report's design on a real arm", "",
            "Each sentence is this run's number, its verdict and the section that shows it.", ""] + \
        [f"* {f['sentence']}" for f in findings] + [""]


__all__ = ["BOTTOM_LINE_SAMPLES", "COMFORTABLE_GAIN_DB", "DESIGN", "beyond_pose_evidence", "beyond_pose_section",
           "bottom_line_findings", "bottom_line_section"]
