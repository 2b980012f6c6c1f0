"""The bottom line of reproduce: each number equals the JSON value it summarizes, each verdict follows its number."""

import copy
import json

import pytest

from arm_drake.report.bottom_line import DESIGN, bottom_line_findings


@pytest.fixture(scope="module")
def results(reproduced):
    return json.loads((reproduced / "results.json").read_text())


def _by(results):
    return {f["finding"]: f for f in results["bottom_line"]["findings"]}


def _design(payload):
    return next(d for d in payload["designs"] if d["name"] == DESIGN)


def test_the_bottom_line_opens_the_report_with_one_sentence_per_finding(reproduced, results):
    report = (reproduced / "report.md").read_text()
    sections = [line for line in report.splitlines() if line.startswith("## ")]
    assert sections[0] == "## Bottom line: the report's design on a real arm"
    assert sections[1].startswith("## 1. Model")
    findings = results["bottom_line"]["findings"]
    assert [f["finding"] for f in findings] == [
        "the spec at the pose", "the slowest sample rate", "encoder and delay", "parameter errors", "the workspace",
        "a large motion", "disk margin at the input", "disk margin at the output"]
    top = report.split("## 1. Model")[0]
    for f in findings:
        assert f"* {f['sentence']}" in top
        assert f["sentence"].startswith(f"**{f['verdict']}.**") and f["sentence"].endswith(f"(section {f['section']}).")
        assert f"## {f['section']}. " in report  # the section it points to exists


def test_each_number_equals_the_json_value_it_summarizes(results):
    by, ev = _by(results), results["conclusions"]["evidence"]
    pose = _design(results["compare_designs"])
    assert by["the spec at the pose"]["values"]["pairs_meeting_spec"] == pose["meets_spec"]
    assert by["the spec at the pose"]["values"]["max_settling_time_s"] == max(p["settling_time_s"]
                                                                               for p in pose["pairs"])
    assert f"on {pose['meets_spec']}/9 pairs" in by["the spec at the pose"]["sentence"]
    slowest = by["the slowest sample rate"]["values"]
    assert slowest == ev["slowest_rate_meeting_spec_hz"]
    runs = ev["digital_runs"]
    for source, rate in slowest.items():  # the slowest rate with every faster one meeting, from the runs
        plain = {r["sample_rate_hz"]: r["n_meeting_spec"] for r in runs
                 if r["velocity_source"] == source and r["delay_samples"] == 0 and r["encoder_counts_per_rev"] is None}
        assert rate is not None and all(n == 9 for f, n in plain.items() if f >= rate)
        slower = [f for f in plain if f < rate]
        assert not slower or plain[max(slower)] < 9  # and the next slower one misses
        assert f"from {rate:g} Hz" in by["the slowest sample rate"]["sentence"]
    coarse = [r for r in runs if r["encoder_counts_per_rev"] is not None]
    assert len(coarse) == 1 and by["encoder and delay"]["values"]["n_meeting_spec"] == coarse[0]["n_meeting_spec"]
    assert f"{coarse[0]['encoder_counts_per_rev']}-count encoder" in by["encoder and delay"]["sentence"]
    rb = results["bottom_line"]["evidence"]["robustness"]
    assert by["parameter errors"]["values"]["n_meeting_spec"] == rb["designs"][0]["n_meeting_spec"]
    assert by["parameter errors"]["values"]["worst_steady_state_error"] == \
        rb["designs"][0]["distributions"]["max_steady_state_error"]["worst"]
    ws = results["bottom_line"]["evidence"]["workspace"]
    assert by["the workspace"]["values"]["fraction_meeting_spec"] == _design(ws)["fraction_meeting_spec"]
    assert f"{100 * _design(ws)['fraction_meeting_spec']:.0f} % meet" in by["the workspace"]["sentence"]
    tr = _design(results["bottom_line"]["evidence"]["tracking"])["tracking"]
    assert by["a large motion"]["values"]["max_error_rad"] == max(tr["max_error_rad"])
    assert f"lags up to {max(tr['max_error_rad']):.3g} rad" in by["a large motion"]["sentence"]
    for point in ("input", "output"):
        f = by[f"disk margin at the {point}"]
        assert f["values"]["disk_margin"] == ev["disk_margin"][point][DESIGN]  # the margins experiment's number
        assert f["values"]["with_luenberger"] == ev["disk_margin"][point][f"{DESIGN}+luenberger"]
        assert f"balanced disk margin is {ev['disk_margin'][point][DESIGN]:.3g}" in f["sentence"]


def test_the_verdicts_follow_the_numbers(results):
    beyond, spec = results["bottom_line"]["evidence"], _Spec()
    base = {f["finding"]: f["verdict"] for f in bottom_line_findings(results, beyond, spec)}
    assert base == {f["finding"]: f["verdict"] for f in results["bottom_line"]["findings"]}
    changed = copy.deepcopy(results)
    _design(changed["compare_designs"])["meets_spec"] = 7
    changed["conclusions"]["evidence"]["digital_coarse"]["n_meeting_spec"] = 8
    changed["conclusions"]["evidence"]["disk"]["input"][DESIGN].update(disk_margin=0.5,
                                                                      disk_gain_margin_db=[-4.4, 4.4])
    moved = copy.deepcopy(beyond)
    _design(moved["workspace"])["fraction_meeting_spec"] = 1.0
    _design(moved["tracking"])["tracking"]["max_error_rad"] = [1e-4, 1e-4, 1e-4]
    moved["robustness"]["designs"][0]["n_meeting_spec"] = moved["robustness"]["samples"] - 3
    after = {f["finding"]: f["verdict"] for f in bottom_line_findings(changed, moved, spec)}
    assert after["the spec at the pose"] == "Misses the spec on 2 of 9 pairs"
    assert after["encoder and delay"] == "Misses the spec on 1 of 9 pairs"
    assert after["disk margin at the input"] == "Thin"
    assert after["the workspace"] == "Meets the spec across the workspace"
    assert after["a large motion"] == "Tracks a large motion"
    assert after["parameter errors"] == f"Misses the spec on 3 of {moved['robustness']['samples']} arms"


class _Spec:
    max_overshoot_pct, max_settling_time_s = 5.0, 3.0


def test_the_evidence_is_the_reports_design_whatever_the_sections_list():
    from arm_drake.config import load_scenario
    from arm_drake.report.bottom_line import beyond_pose_evidence

    s = load_scenario(text="workspace: {designs: [computed_torque], cells: [2, 2]}\n"
                           "trajectory: {designs: [computed_torque]}\nrobustness: {designs: [lqr]}")
    beyond = beyond_pose_evidence(s)
    assert [d["name"] for d in beyond["workspace"]["designs"]] == [DESIGN]
    assert [d["name"] for d in beyond["tracking"]["designs"]] == [DESIGN]
    assert [d["name"] for d in beyond["robustness"]["designs"]] == [DESIGN] and beyond["robustness"]["samples"] == 16


def test_a_failed_run_at_the_pose_is_the_finding(results):
    changed = copy.deepcopy(results)
    pose = _design(changed["compare_designs"])
    pose.clear()
    pose.update(name=DESIGN, status="failed", reason="pole_placement_nonlinear: the run diverged")
    f = bottom_line_findings(changed, results["bottom_line"]["evidence"], _Spec())[0]
    assert f["verdict"] == "Fails on the nonlinear arm" and "the run diverged" in f["sentence"]


def test_the_readme_quotes_the_whole_bottom_line(results):
    # the README quotes the default scenario's bottom line: a sentence per finding, pointing to the same sections
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    section = readme.split("## The bottom line", 1)[1].split("\n## ", 1)[0]  # that section alone
    quoted = [line for line in section.splitlines() if line.startswith("* **")]
    findings = results["bottom_line"]["findings"]
    assert len(quoted) == len(findings)
    assert [q.rsplit("(section ", 1)[1] for q in quoted] == [f"{f['section']})." for f in findings]
