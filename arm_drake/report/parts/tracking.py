"""The ``tracking`` and ``tracking_samples`` parts: each design along the large motion, and on perturbed arms."""

from __future__ import annotations

import numpy as np

from ...config.schema import Scenario
from . import PartView


def _columns(payload):
    return [("max error rad (worst joint)", lambda d: max(d["tracking"]["max_error_rad"])),
            ("rms error rad (worst joint)", lambda d: max(d["tracking"]["rms_error_rad"])),
            ("tool path error m", lambda d: d["tracking"]["end_effector_max_error_m"]),
            ("final error rad (worst joint)", lambda d: max(d["tracking"]["final_error_rad"])),
            ("peak torque / sizing limit (worst joint)", lambda d: max(d["tracking"]["peak_applied_over_limit"]))]


def _over_samples(key):
    return lambda d: ("-" if d["tracking_samples"][key] is None else max(np.ravel(d["tracking_samples"][key]["worst"])))


def _sample_columns(payload):
    return [("samples: worst max error rad", _over_samples("max_error_rad")),
            ("samples: worst final error rad", _over_samples("final_error_rad")),
            ("samples: worst tool path error m", _over_samples("end_effector_max_error_m")),
            ("samples diverged", lambda d: f"{d['tracking_samples']['diverged']}/{d['tracking_samples']['samples']}")]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    draw(plotting.tracking_plot, result.runs["tracking"], result.runs["trajectory"], f"{stem}_tracking",
         f"{result.payload['experiment']}: the large motion", lengths=scenario.arm.link_lengths,
         limits=result.payload["sizing_rule_limits_Nm"])


VIEWS = (PartView(name="tracking", columns=_columns, figures=_figures),
         PartView(name="tracking_samples", columns=_sample_columns))
