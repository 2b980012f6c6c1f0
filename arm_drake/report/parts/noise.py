"""The ``noise`` part: each design (its K on an observer's estimate) under seeded measurement and torque noise."""

from __future__ import annotations

from ...config.schema import Scenario
from . import PartView


def _worst(values):  # None: the design measures its state (no estimate)
    return "-" if values is None else max(values)


def _columns(payload):
    return [("rms angle est. error rad (worst joint)", lambda d: _worst(d["noise"]["rms_angle_estimation_error_rad"])),
            ("rms velocity est. error rad/s (worst joint)",
             lambda d: _worst(d["noise"]["rms_velocity_estimation_error_rad_s"])),
            ("rms y rad (worst joint)", lambda d: max(d["noise"]["rms_output_error"])),
            ("rms u N m (worst joint)", lambda d: max(d["noise"]["rms_torque_Nm"]))]


def _settings(payload):
    first = next((d for d in payload.get("designs", []) if d.get("status") != "failed"), None)
    if first is None:
        return []
    n = first["noise"]
    return [f"Noise: measurement intensity {n['measurement_intensity']} rad^2 s, torque intensity "
            f"{n['process_intensity']} N^2 m^2 s, held {n['sample_period_s']:g} s, seed {n['seed']}."]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    noise = {k: v["noise"] for k, v in result.runs.items() if "noise" in v and v["noise"].x_hat is not None}
    if noise:
        # the same filter on every design: the traces differ by a hair (separation), so they are drawn once
        draw(plotting.joint_traces, {k: (r.t, (r.x_hat - r.dx)[:3]) for k, r in noise.items()},
             f"{stem}_estimation_error",
             f"{result.payload['experiment']}: estimation error of the joint angles, seed {scenario.noise.seed}",
             "x_hat - x [rad]", merge_rtol=0.02)


VIEWS = (PartView(name="noise", columns=_columns, figures=_figures, settings=_settings),)
