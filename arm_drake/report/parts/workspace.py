"""The ``workspace`` part: the map of point-to-point moves from the design pose over the workspace."""

from __future__ import annotations

from ...config.schema import Scenario
from . import PartView


def _columns(payload):
    n = len(payload["cells"])
    return [("cells meeting spec", lambda d: f"{round(d['fraction_meeting_spec'] * n)}/{n}"),
            ("fraction", lambda d: d["fraction_meeting_spec"]),
            ("diverged cells", lambda d: d["diverged_cells"])]


def _figures(result, scenario: Scenario, stem, draw):
    from .. import plotting

    payload = result.payload
    draw(plotting.workspace_map, payload, f"{stem}_map",
         f"{payload['experiment']}: moves from the design pose (q3 held), {len(payload['cells'])} targets")


VIEWS = (PartView(name="workspace", columns=_columns, figures=_figures),)
