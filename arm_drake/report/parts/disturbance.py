"""The ``disturbance`` part: each design under the scenario's joint-torque disturbance."""

from __future__ import annotations

from ...config.schema import Scenario
from . import PartView


def _columns(payload):
    return [("disturbance peak rad (worst joint)", lambda d: max(d["disturbance"]["peak_deviation_rad"])),
            ("disturbance offset rad (worst joint)", lambda d: ("-" if d["disturbance"]["steady_state_error_rad"] is None
                                                                else max(d["disturbance"]["steady_state_error_rad"])))]


def _first(payload):
    return next((d for d in payload.get("designs", []) if d.get("status") != "failed"), None)


def _settings(payload):
    first = _first(payload)
    if first is None:
        return []
    d = first["disturbance"]
    return [f"Disturbance: {d['shape']} of {d['torque_Nm']:g} N m on joint {d['joint']} from t = {d['start_s']:g} s."]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    dist = {k: v["disturbance"] for k, v in result.runs.items() if "disturbance" in v}
    if dist:
        d = scenario.disturbance
        draw(plotting.joint_traces, {k: (r.t, r.y) for k, r in dist.items()}, f"{stem}_disturbance",
             f"{result.payload['experiment']}: {d.shape} of {d.torque_Nm:g} N m on joint {d.joint}", "deviation [rad]")


def _notes(payload):
    """Per design and joint: the peak, the recovery, the offsets (the disturbance alone shows them all)."""
    if set(payload["parts"]) != {"disturbance"}:
        return []
    rows = []
    for des in (d for d in payload["designs"] if "disturbance" in d):
        e = des["disturbance"]
        for j in range(3):
            rec = e["recovery_time_s"][j]
            offset = e["steady_state_offset_rad"]
            predicted = e.get("predicted_steady_state_rad")
            rows.append([des["name"], j + 1, e["peak_deviation_rad"][j], "-" if rec is None else rec,
                         "-" if offset is None else offset[j], "-" if predicted is None else predicted[j],
                         e["final_deviation_rad"][j]])
    return [("each joint under the disturbance", ["design", "joint", "peak deviation rad", "recovery s",
                                                  "steady offset rad", "linear prediction rad",
                                                  "|y| at the end rad"], rows)]


VIEWS = (PartView(name="disturbance", columns=_columns, figures=_figures, settings=_settings, notes=_notes),)
