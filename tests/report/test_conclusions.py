"""Section 9 of reproduce: the report's conclusions, each with its evidence and a verdict the numbers give."""

import copy
import json

from arm_drake.report.conclusions import conclusion_rows

VERDICTS = ("supported", "not supported", "depends", "done here")


def test_section_nine_has_a_row_per_claim_with_its_evidence(reproduced):
    report = (reproduced / "report.md").read_text()
    assert "## 9. The report's conclusions, tested" in report
    rows = json.loads((reproduced / "results.json").read_text())["conclusions"]["rows"]
    claims = [r["claim"] for r in rows]
    assert claims == ["SF settles faster than OBC (Fig5)",
                      "simplicity, reduced computational overhead, ease of implementation",
                      "reduced sensitivity to model errors, robustness",
                      "directly utilizes available state information", "future work: disturbances"]
    for r in rows:
        assert r["verdict"].startswith(VERDICTS) and any(ch.isdigit() for ch in r["evidence"])
        assert f"| {r['claim']} |" in report


def test_the_verdicts_follow_the_numbers(reproduced):
    ev = json.loads((reproduced / "results.json").read_text())["conclusions"]["evidence"]
    base = {r[0]: r[2] for r in conclusion_rows(ev)}
    # the separation principle: with the observer at the true state, SF and OBC respond alike
    assert base["SF settles faster than OBC (Fig5)"].startswith("not supported: equal responses")
    changed = copy.deepcopy(ev)
    changed["fig5_worst_diagonal_settling_s"]["obc_settling_time_s"] *= 1.5
    assert {r[0]: r[2] for r in conclusion_rows(changed)}["SF settles faster than OBC (Fig5)"] == "supported"
    robust = "reduced sensitivity to model errors, robustness"
    assert base[robust].startswith("depends: on where the error enters")
    changed = copy.deepcopy(ev)
    for name in changed["disk_margin"]["output"]:
        if "+" in name:
            changed["disk_margin"]["output"][name] = 0.1  # SF better at both points
    assert {r[0]: r[2] for r in conclusion_rows(changed)}[robust] == "supported"
    changed["disk_margin"]["input"]["pole_placement"] = 0.01  # SF worse where the torque enters
    assert {r[0]: r[2] for r in conclusion_rows(changed)}[robust] == "not supported"
    cost = "simplicity, reduced computational overhead, ease of implementation"
    assert base[cost] == "supported"
    changed = copy.deepcopy(ev)
    changed["update_cost"]["observer"]["multiply_adds"] = 1
    assert {r[0]: r[2] for r in conclusion_rows(changed)}[cost] == "not supported"
