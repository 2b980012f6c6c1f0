"""The ``margins`` part: the stability margins of each controller that runs, at the plant input and output."""

from __future__ import annotations

from ...config.schema import Scenario
from ...experiments.margins import OMEGA
from . import PartView


def _worst(d, point, key):
    values = [c[key] for c in d["margins"][point]["loop_at_a_time"] if c[key] is not None]
    return min(values) if values else "unbounded"


def _columns(payload):
    return [("loop", lambda d: d["loop"]),
            ("input: disk margin (multivariable)", lambda d: d["margins"]["input"]["multivariable"]["disk_margin"]),
            ("input: disk margin (worst channel)", lambda d: _worst(d, "input", "disk_margin")),
            ("input: phase margin deg (worst channel)", lambda d: _worst(d, "input", "phase_margin_deg")),
            ("input: peak |S|", lambda d: d["margins"]["input"]["peak_sensitivity"]),
            ("output: disk margin (multivariable)", lambda d: d["margins"]["output"]["multivariable"]["disk_margin"]),
            ("output: peak |T|", lambda d: d["margins"]["output"]["peak_complementary_sensitivity"])]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    name = result.payload["experiment"]
    sigma = {k: v["sigma"] for k, v in result.runs.items() if "sigma" in v}
    if not sigma:
        return
    for point in ("input", "output"):
        draw(plotting.singular_value_plot, {k: v[point] for k, v in sigma.items()}, OMEGA, f"{stem}_sigma_{point}",
             f"{name}: loop broken at the plant {point}, the linear model at the equilibrium")
    # one kind's loops, alone and with each observer (all kinds' 24 would hide each other): the report's
    # pole placement where it ran, else the first kind
    kinds = {d["name"]: d["kind"] for d in result.payload["designs"] if d["name"] in sigma}
    kind = "pole_placement" if "pole_placement" in kinds.values() else next(iter(kinds.values()))
    chosen = {k: v["input"]["Sjj"] for k, v in sigma.items() if kinds[k] == kind}
    draw(plotting.channel_loop_plot, chosen, OMEGA, f"{stem}_loops_input",
         f"{name}: {kind}, each torque channel's loop l_j = 1/S_jj - 1, broken at the plant input with the other "
         "channels closed (linear model at the equilibrium)", names=["u1", "u2", "u3"])


VIEWS = (PartView(name="margins", columns=_columns, figures=_figures),)
