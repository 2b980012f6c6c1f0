"""The parts' views: what each part of an experiment shows, one module a part, each one registration.

A part (``steps``, ``disturbance``, ``workspace``, ...) is what an experiment's JSON carries per design
or as a whole. Its view (:class:`PartView`) says how the report layer shows it: the columns it adds to the
designs' table, or whole tables of its own; its figures; its settings lines. ``report.md``,
``report.html``, the terminal text of ``arm-drake experiment`` and ``reproduce`` iterate the views of
the parts a payload names (``payload["parts"]``), in registration order; nothing names a part.

A new part is its own module defining a :class:`PartView` plus one :func:`register_part` (which also makes the
name a part experiments may declare, with its run on each design where it has one). A plugin module does the
same from outside the package.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ...errors import ConfigError
from ...experiments.registry import Part, PartRun, add_part, remove_part


@dataclass(frozen=True, kw_only=True)
class PartView:
    """How one part shows.

    Attributes
    ----------
    name : str
        The part's name (``payload["parts"]``).
    columns : callable, optional
        ``columns(payload) -> [(header, value(design) -> cell), ...]``: the columns this part adds to the
        table of designs (a failed design's cells are ``-``).
    tables : callable, optional
        ``tables(payload) -> [(caption, headers, rows), ...]``: tables of the part's own, which replace the
        table of designs (an experiment whose rows are runs or cases, not designs). The first one's caption
        is given the experiment's heading.
    figures : callable, optional
        ``figures(result, scenario, stem, draw)``: asks for the part's figures with
        ``draw(plotting_function, *args, **kwargs)``, each writing ``<stem>_<figure>.png/.svg`` and returning
        its paths (drawn side by side on an executor).
    settings : callable, optional
        ``settings(payload) -> [str, ...]``: what the part ran with, one sentence a line (``report.md`` lists
        them, the terminal prints them).
    notes : callable, optional
        ``notes(payload) -> [(caption, headers, rows), ...]``: tables the terminal text adds below the others.
    findings : callable, optional
        ``findings(payload) -> [str, ...]``: what the run found, one sentence a line, from its JSON
        (``report.md`` lists them before the tables, the terminal prints them after the settings).
    """

    name: str
    columns: Callable | None = None
    tables: Callable | None = None
    figures: Callable | None = None
    settings: Callable | None = None
    notes: Callable | None = None
    findings: Callable | None = None


_VIEWS: dict[str, PartView] = {}


def register_part(view: PartView, *, summary: str = "", run: PartRun | None = None) -> PartView:
    """Register ``view`` and make its name a part experiments may declare.

    Parameters
    ----------
    view : PartView
    summary : str
        One line of what the part is.
    run : PartRun, optional
        Its run on each design, for experiments that run their designs through
        ``ExperimentContext.run(cases, NAME=True)``; without one, the experiment makes the part's JSON.

    Raises
    ------
    ConfigError
        For a name already taken (a built-in part's among them).
    """
    if not isinstance(view, PartView):
        raise ConfigError(f"part: expected a PartView, got {type(view).__name__}")
    if view.name in _VIEWS:
        raise ConfigError(f"part.name: {view.name!r} is registered already; expected a new name")
    if run is not None and not isinstance(run, PartRun):
        raise ConfigError(f"part.run: expected a PartRun, got {type(run).__name__}")
    add_part(Part(name=view.name, summary=summary, run=run))
    _VIEWS[view.name] = view
    return view


def unregister_part(name: str) -> None:
    """Remove a part of the user's (a test's, say) and its view; the built-in parts stay.

    Raises
    ------
    ConfigError
        For a built-in part.
    """
    if name in _BUILTIN:
        raise ConfigError(f"part: {name!r} is built in; expected a part registered by you")
    _VIEWS.pop(name, None)
    remove_part(name)


def part_views(payload: dict) -> list[PartView]:
    """The views of the parts ``payload`` ran, in registration order (a part with no view shows nothing)."""
    ran = set(payload["parts"])
    return [v for name, v in _VIEWS.items() if name in ran]


# the built-in parts, registered in the order of the designs' table's columns and of the figures (each module
# imports PartView from here, so they come after it)
from . import digital, disturbance, drivetrain, limits, margins, noise, steps, tracking, workspace  # noqa: E402

for _module in (steps, disturbance, noise, workspace, tracking, margins, limits, digital, drivetrain):
    for _view in _module.VIEWS:
        _VIEWS[_view.name] = _view
_BUILTIN = frozenset(_VIEWS)

__all__ = ["PartView", "part_views", "register_part", "unregister_part"]
