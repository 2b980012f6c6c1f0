"""The ``steps`` part: the three reference steps of each design (9 input-output pairs)."""

from __future__ import annotations

from ...config.schema import Scenario
from ...experiments.metrics import NOT_SETTLED, OFF_TARGET
from . import PartView


def worst_settling(pairs):
    """The longest settling time of ``pairs``, or ``not settled`` if one has not; with how many settled off
    their target (:data:`~arm_drake.experiments.metrics.OFF_TARGET`)."""
    if not all(p["settled"] for p in pairs):
        return NOT_SETTLED
    worst = max(p["settling_time_s"] for p in pairs)
    off = sum(p.get("settling") == OFF_TARGET for p in pairs)
    return f"{worst:.6g} ({off} {OFF_TARGET})" if off else worst


def _columns(payload):
    return [("pairs meeting spec", lambda d: f"{d['meets_spec']}/9"),
            ("worst settling s", lambda d: worst_settling(d["pairs"])),
            ("worst overshoot %", lambda d: max(p["overshoot_pct"] for p in d["pairs"])),
            ("worst ss error", lambda d: max(p["steady_state_error"] for p in d["pairs"] if p["input"] == p["output"])),
            ("off-diagonal peak", lambda d: d["off_diagonal_peak"]),
            ("peak command |u - u0| N m/rad", lambda d: max(p["peak_command_Nm_per_rad"] for p in d["pairs"]))]


def step_figure(result, scenario: Scenario, stem, draw) -> None:
    """The unit-normalized steps of every design that has them, on one grid with the spec band."""
    from .. import plotting

    spec = scenario.search
    steps = {k: plotting.runs_series(v["steps"]) for k, v in result.runs.items() if "steps" in v}
    if steps:
        draw(plotting.step_grid, steps, f"{stem}_steps", f"{result.payload['experiment']}: unit-normalized steps",
             settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct,
             max_final_error_pct=spec.max_final_error_pct)


VIEWS = (PartView(name="steps", columns=_columns, figures=step_figure),)
