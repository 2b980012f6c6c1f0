"""The ``digital`` part: sampled controllers against the sample rate, one row a run."""

from __future__ import annotations

from ...config.schema import Scenario
from ...experiments.metrics import NOT_SETTLED
from . import PartView


def _runs_table(payload):
    headers = ["design", "velocity", "rate Hz", "delay", "counts/rev", "meeting spec", "worst overshoot %",
               "worst settling s", "max |z|"]
    rows = [[r["design"], r["velocity_source"], r["sample_rate_hz"], r["delay_samples"],
             r["encoder_counts_per_rev"] or "-", f"{r['n_meeting_spec']}/9",
             "diverged" if r.get("diverged") else r["max_overshoot_pct"],
             NOT_SETTLED if r["max_settling_time_s"] is None else r["max_settling_time_s"],
             r.get("spectral_radius", "-")] for r in payload["runs"]]
    return headers, rows


def slowest_rate_table(payload: dict) -> tuple[list, list]:
    """(headers, rows) of the digital sweep's slowest rates: per design and velocity source, the slowest rate
    from which every faster rate of the sweep meets the spec."""
    rows = [[design, source, "none of the rates" if rate is None else rate]
            for design, by in payload["slowest_rate_meeting_spec_hz"].items() for source, rate in by.items()]
    return ["design", "velocity", "slowest rate Hz meeting the spec"], rows


def _tables(payload):
    return [("", *_runs_table(payload)),
            ("slowest sample rate meeting the spec, every faster rate of the sweep meeting it too",
             *slowest_rate_table(payload))]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    spec = scenario.search
    draw(plotting.rate_plot, result.runs["digital"], result.runs["continuous"], f"{stem}_rates",
         f"{result.payload['experiment']}: the spec against the controller's sample rate",
         settle_max=spec.max_settling_time_s, os_max=spec.max_overshoot_pct)


VIEWS = (PartView(name="digital", tables=_tables, figures=_figures),)
