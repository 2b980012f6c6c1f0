"""The ``limits`` part: each design's steps again with the joint torques limited."""

from __future__ import annotations

from ...config.schema import Scenario
from . import PartView
from .steps import step_figure, worst_settling


def _columns(payload):
    return [("limited: meeting spec", lambda d: f"{d['limits']['meets_spec']}/9"),
            ("limited: worst settling s", lambda d: worst_settling(d["limits"]["pairs"])),
            ("time saturated s", lambda d: max(d["limits"]["time_saturated_s"])),
            ("spec met within limits", lambda d: "yes" if d["limits"]["spec_met_within_limits"] else "no"),
            ("steps no limit can hold", lambda d: ", ".join(map(str, d["limits"]["statically_infeasible_steps"]))
             or "none")]


def _effort(payload):
    return next((d["limits"]["effort_Nm"] for d in payload["designs"] if "limits" in d), None)


def _settings(payload):
    if "limits_source" not in payload:
        return []
    effort = _effort(payload)
    values = "" if effort is None else f"{[round(v, 4) for v in effort]} N m, "
    return [f"Torque limits: {values}{payload['limits_source']}."]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    if "steps" not in result.payload["parts"]:
        step_figure(result, scenario, stem, draw)  # the unlimited reference runs the limited ones compare with
    spec, name = scenario.search, result.payload["experiment"]
    limited = {k: v["limited"] for k, v in result.runs.items() if "limited" in v}
    if limited:
        draw(plotting.step_grid, {k: plotting.runs_series(v) for k, v in limited.items()}, f"{stem}_limited_steps",
             f"{name}: steps with torque limits", settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)
        draw(plotting.torque_grid, limited, _effort(result.payload), f"{stem}_limited_torques",
             f"{name}: applied torque with limits")


VIEWS = (PartView(name="limits", columns=_columns, figures=_figures, settings=_settings),)
