"""The ``workspace`` section: the map of point-to-point moves, with its validation.
"""

import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from .checks import check_list, check_positive
from .controllers import check_kind_list
from .simulation import Simulation, sweep_simulation, validate_simulation


#: The most cells a workspace map may have (each one simulation per design).
MAX_WORKSPACE_CELLS = 10_000


@dataclass(kw_only=True)
class Workspace:
    """The ``workspace`` map: point-to-point moves from the design pose to a grid of targets over q1 and q2.

    A cell meets the spec when every joint's response has an overshoot of at most
    ``search.max_overshoot_pct``, settles within ``search.max_settling_time_s`` (the report's spec) and
    ends within ``max_final_error_pct`` of the cell's largest move of its target (a response that
    settles on the wrong pose does not meet it).

    Attributes
    ----------
    q1_offsets_rad, q2_offsets_rad : list of 2 float
        The targets' range about the design pose (``operating_point.q``) [rad], lower < upper.
    cells : list of 2 int
        Targets per joint over each range, evenly spaced ends included (each >= 2); q3 stays at the
        design pose's. An offset of 0 would be no move: an even count over a symmetric range has none.
    max_final_error_pct : float
        The final error allowed, in % of the cell's largest move; > 0.
    designs : list of str
        Registered controller kinds, designed at the design pose.
    block : int
        Cells per unit of parallel work; > 0.
    simulation : Simulation
        Each move's run (a 4 s horizon sampled every 2 ms at accuracy 1e-7, as the robustness sweep's).
    """

    q1_offsets_rad: list[float] = field(default_factory=lambda: [-1.5, 1.5])
    q2_offsets_rad: list[float] = field(default_factory=lambda: [-1.5, 1.5])
    cells: list[int] = field(default_factory=lambda: [8, 8])
    max_final_error_pct: float = 2.0
    designs: list[str] = field(default_factory=lambda: ["pole_placement", "gravity_compensated", "computed_torque",
                                                       "gain_scheduled"])
    block: int = 8
    simulation: Simulation = field(default_factory=lambda: sweep_simulation())


#: The farthest a map's target may be from the design pose per joint [rad]: one turn (a revolute joint's
#: targets beyond it are the same poses again, and 1e300 rad is no angle at all).
MAX_OFFSET_RAD = 2 * math.pi


def validate_workspace(ws: Workspace) -> None:
    """Check the workspace section; ConfigError naming ``workspace.<field>``."""
    for name in ("q1_offsets_rad", "q2_offsets_rad"):
        lo, hi = check_list(getattr(ws, name), 2, f"workspace.{name}", "offsets [lower, upper] rad")
        if max(abs(lo), abs(hi)) > MAX_OFFSET_RAD:
            raise ConfigError(f"workspace.{name}: expected offsets within one turn of the design pose (|offset| <= "
                              f"{MAX_OFFSET_RAD:.6g} rad), got [{lo:g}, {hi:g}]")
        if not lo < hi:
            raise ConfigError(f"workspace.{name}: expected lower < upper, got [{lo}, {hi}]")
    check_list(ws.cells, 2, "workspace.cells", "integers (targets over q1, q2)")
    for i, n in enumerate(ws.cells):
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ConfigError(f"workspace.cells[{i}]: expected an integer >= 2 (targets over the range), got {n!r}")
    if ws.cells[0] * ws.cells[1] > MAX_WORKSPACE_CELLS:
        raise ConfigError(f"workspace.cells: expected at most {MAX_WORKSPACE_CELLS} cells, got "
                          f"{ws.cells[0]} x {ws.cells[1]} = {ws.cells[0] * ws.cells[1]}")
    offsets = []
    for name, n in (("q1_offsets_rad", ws.cells[0]), ("q2_offsets_rad", ws.cells[1])):
        lo, hi = getattr(ws, name)
        k = -lo / (hi - lo) * (n - 1)  # where 0 falls on the grid, in steps from its lower end
        offsets.append(lo <= 0 <= hi and abs(k - round(k)) < 1e-9)
    if all(offsets):
        raise ConfigError(f"workspace.cells: the grid {ws.cells[0]} x {ws.cells[1]} over q1_offsets_rad "
                          f"{list(ws.q1_offsets_rad)} and q2_offsets_rad {list(ws.q2_offsets_rad)} has a cell at the "
                          "design pose itself, which is no move; expected a grid that leaves it out (an even count "
                          "over a symmetric range)")
    check_positive(ws.max_final_error_pct, "workspace.max_final_error_pct", "a final error [%]")
    if isinstance(ws.block, bool) or not isinstance(ws.block, int) or ws.block <= 0:
        raise ConfigError(f"workspace.block: expected cells per block > 0, got {ws.block!r}")
    check_kind_list(ws.designs, "workspace.designs")
    validate_simulation(ws.simulation, "workspace.simulation")
    if ws.simulation.nonlinear_step != Simulation().nonlinear_step:
        raise ConfigError("workspace.simulation.nonlinear_step: the map's moves are its cells "
                          "(workspace.q1_offsets_rad, q2_offsets_rad, cells); expected it unset")
