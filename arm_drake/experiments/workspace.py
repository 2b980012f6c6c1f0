"""The workspace map: where each design still meets the report's spec for a point-to-point move.

Every cell of the ``workspace`` grid is a target pose: the design pose (``operating_point.q``) with q1 and
q2 offset over their ranges, q3 kept. From rest at the design pose, the reference steps to the target on
all three joints at once, and the nonlinear arm runs ``workspace.simulation.t_final`` seconds. A design
meets the spec in a cell when, on every joint, the overshoot is at most ``search.max_overshoot_pct``, the
response settles (2 % band, :func:`~arm_drake.experiments.metrics.step_metrics`) within
``search.max_settling_time_s``, and it ends within ``workspace.max_final_error_pct`` % of the cell's
largest move of its target.

The unit of parallel work is :func:`evaluate_cells`, a pure function of a picklable
:class:`WorkspaceJob` and cell indices; each worker builds one diagram per design and reuses it for
every cell (the reference is an input, the initial state a context value), so the map costs one
simulation per cell and design. Mapped inline, over a process pool or a Dask client's executor, it
gives identical results.

Gain scheduling designs a node of its table when a run first needs it. Inline, the one process's table
serves every cell. Over workers, each would design the same nodes again (all moves start at the design
pose and cross the same cells): there, the nodes of the cells the moves span are designed first, spread
over the workers (:func:`design_nodes`), and every worker starts from the whole table.
"""

from __future__ import annotations

import dataclasses
import pickle
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..boundary import count, instance
from ..config.arm import ArmParameters
from ..config.schema import Scenario
from ..errors import DesignError, SimulationError
from ..model.linearize import LinearModel, linear_model
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import design_state_feedback_of, spec_for
from ..systems.kinds.gain_scheduled import GainScheduledDesign, clear_tables, table_for
from .integrator import simulator_config_of
from .metrics import step_metrics
from .parallel import InlineExecutor, map_units
from .progress import progress_bar
from .robustness import simulation_fields
from .sections import loop_sections
from .simulate import check_stable_loop, run_reference


@dataclass(frozen=True, kw_only=True)
class WorkspaceJob:
    """What every block of cells needs, picklable (no Drake objects).

    Attributes
    ----------
    arm : Arm
    model : LinearModel
        The linearization at the design pose's equilibrium (the designs' operating point).
    designs : tuple of (str, StateFeedbackDesign)
    targets : ndarray (N, 3)
        The cells' target poses [rad], row-major over (q1, q2).
    simulation : dict
        ``t_final``, ``log_period``, ``divergence_bound``, ``simulator`` (Drake's ``SimulatorConfig`` fields).
    spec : tuple
        (max overshoot %, max settling s, max final error % of the largest move).
    torque_limits : tuple of 3 float or None
        ``arm.effort_limits`` [N m]: a Drake ``Saturation`` before the arm, as in the step experiments.
    scheduled_nodes : tuple of (str, dict)
        Per gain-scheduled design, table nodes already designed (``SchedulingTable.nodes()``), which each
        worker's table starts from; empty: every node is designed where a run needs it.
    """

    arm: ArmParameters
    model: LinearModel
    designs: tuple
    targets: np.ndarray
    simulation: dict
    spec: tuple
    torque_limits: tuple | None = None
    scheduled_nodes: tuple = ()


def workspace_offsets(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The offsets [rad] of q1 and q2 from the design pose, per grid axis."""
    ws = scenario.workspace
    return (np.linspace(*ws.q1_offsets_rad, ws.cells[0]), np.linspace(*ws.q2_offsets_rad, ws.cells[1]))


def make_workspace_job(scenario: Scenario) -> WorkspaceJob:
    """Design ``workspace.designs`` at the design pose and lay out the grid of targets.

    Raises
    ------
    DesignError
        When a design cannot be done (the message starts with the kind).
    SimulationError
        When a design's loop is unstable at the design pose: its cells would not be results.
    """
    model = linear_model(scenario, "drake", "equilibrium")
    ws = scenario.workspace
    designs = tuple((kind, design_state_feedback_of(model, spec_for(kind, scenario), name_errors=True))
                    for kind in ws.designs)
    for kind, sf in designs:
        check_stable_loop(sf.loop_poles(model.A, model.B), kind, "its moves diverge; the map's cells would not "
                          "be results")
    d1, d2 = workspace_offsets(scenario)
    q0 = np.asarray(model.q0, dtype=float)
    targets = np.array([q0 + [a, b, 0.0] for a in d1 for b in d2])
    limits = loop_sections(scenario, "nonlinear")["torque_limits"]
    return WorkspaceJob(arm=scenario.arm, model=model, designs=designs, targets=targets,
                        simulation=simulation_fields(ws.simulation),
                        torque_limits=None if limits is None else tuple(float(v) for v in limits),
                        spec=(scenario.search.max_overshoot_pct, scenario.search.max_settling_time_s,
                              ws.max_final_error_pct))


@lru_cache(maxsize=2)
def _loops(job_bytes: bytes):
    # one set of diagrams per worker process and job, reused for every cell
    job = pickle.loads(job_bytes)
    designs = dict(job.designs)
    for name, nodes in job.scheduled_nodes:
        table_for(job.arm, designs[name].spec()).add_nodes(nodes)
    return [(name, MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=job.arm, torque_limits=job.torque_limits))
            for name, sf in job.designs]


#: How far beyond the box of the design pose and the targets [rad] the moves' table nodes are designed ahead:
#: the arm overshoots a little, and q3, held at the design pose, moves a little. A node outside is designed
#: when a run needs it, as inline.
NODE_MARGIN_RAD = 0.05
#: Table nodes per unit of parallel work (about 1.5 s of placements).
NODES_PER_UNIT = 16


def scheduled_node_plan(job: WorkspaceJob) -> list[tuple[str, list]]:
    """Per gain-scheduled design of ``job``, the table nodes its moves need: the corners of every cell of the
    box of the design pose and the targets, :data:`NODE_MARGIN_RAD` wider on each side."""
    poses = np.vstack([np.asarray(job.model.q0, dtype=float)[None, :], job.targets])
    lower, upper = poses.min(axis=0) - NODE_MARGIN_RAD, poses.max(axis=0) + NODE_MARGIN_RAD
    return [(name, table_for(job.arm, sf.spec()).nodes_between(lower, upper))
            for name, sf in job.designs if isinstance(sf, GainScheduledDesign)]


def design_nodes(job: WorkspaceJob, unit) -> tuple[str, dict]:
    """``unit = (design name, nodes)``: those nodes of the design's table, ``(name, {node: (u0, K, G)})``. A node
    whose placement fails is left out: a run that needs it reports the failure, as it would inline."""
    name, nodes = unit
    table = table_for(job.arm, dict(job.designs)[name].spec())
    designed = {}
    for node in nodes:
        try:
            designed[tuple(node)] = table.node(node)
        except DesignError:
            continue
    return name, designed


def with_scheduled_nodes(job: WorkspaceJob, *, executor, progress: bool = False) -> WorkspaceJob:
    """``job`` with the nodes of :func:`scheduled_node_plan` designed over ``executor`` (a bar counting them)."""
    plan = scheduled_node_plan(job)
    units = [(name, nodes[a:a + NODES_PER_UNIT]) for name, nodes in plan for a in range(0, len(nodes), NODES_PER_UNIT)]
    if not units:
        return job
    tables = {name: {} for name, _ in plan}
    bar = progress_bar(sum(len(nodes) for _, nodes in plan), "workspace: gain tables", "node", progress)
    for (name, designed), (_, asked) in zip(map_units(executor, design_nodes, job, units,
                                                      kept="nothing of the map is kept; run it again"), units):
        tables[name].update(designed)
        bar.update(len(asked))
    bar.close()
    return dataclasses.replace(job, scheduled_nodes=tuple(tables.items()))


def clear_caches() -> None:
    """Forget this process's diagrams and gain tables (a benchmark timing a cold map; a forked worker inherits
    its parent's)."""
    _loops.cache_clear()
    clear_tables()


def move_metrics(t, y, r, spec) -> dict:
    """One design's entry for one move: per joint overshoot [%], settling time [s] (None: not settled) and final
    error [rad]; ``meets_spec``.

    Parameters
    ----------
    t : ndarray (T,)
    y : ndarray (3, T)
        The joint angles' deviation from the design pose [rad].
    r : ndarray (3,)
        The target's deviation from the design pose [rad].
    spec : tuple
        (max overshoot %, max settling s, max final error % of the largest |r|).
    """
    max_os, max_ts, max_final_pct = spec
    ms = [step_metrics(t, y[j], target=float(r[j])) for j in range(3)]
    final = np.abs(y[:, -1] - r)
    meets = bool(all(m.settled and m.settling_time_s <= max_ts and m.overshoot_pct <= max_os for m in ms)
                 and np.all(final <= max_final_pct / 100.0 * np.max(np.abs(r))))
    return {"meets_spec": meets, "overshoot_pct": [m.overshoot_pct for m in ms],
            "settling_time_s": [m.settling_time_s if m.settled else None for m in ms],
            "final_error_rad": final.tolist(), "diverged": False}


def evaluate_cells(job: WorkspaceJob, indices) -> list[dict]:
    """The cells ``indices``: per cell ``index``, ``target_q_rad``, ``designs {name: meets_spec}`` and ``metrics
    {name: overshoot_pct, settling_time_s, final_error_rad, diverged}`` (:func:`move_metrics`; a diverged run
    does not meet the spec and has no metrics). A pure function of its arguments."""
    loops = _loops(pickle.dumps(job))
    sim = job.simulation
    config = simulator_config_of(sim["simulator"])
    q0 = np.asarray(job.model.q0, dtype=float)
    out = []
    for i in indices:
        r = job.targets[i] - q0
        entry = {"index": int(i), "target_q_rad": job.targets[i].tolist(), "designs": {}, "metrics": {}}
        for name, cd in loops:
            try:
                run = run_reference(cd, r, sim["t_final"], simulator_config=config, log_period=sim["log_period"],
                                    divergence_bound=sim["divergence_bound"], what=f"move to {np.round(job.targets[i], 4).tolist()} rad")
            except SimulationError:
                entry["designs"][name], entry["metrics"][name] = False, {"diverged": True}
                continue
            m = move_metrics(run.t, run.y, r, job.spec)
            # what the law asked and what the arm got (the same without limits) [N m, absolute]
            m["peak_command_Nm"] = np.max(np.abs(run.u), axis=1).tolist()
            m["peak_applied_Nm"] = np.max(np.abs(run.u_applied), axis=1).tolist()
            entry["designs"][name] = m.pop("meets_spec")
            entry["metrics"][name] = m
        out.append(entry)
    return out


def run_workspace(job: WorkspaceJob, *, executor, block: int, progress: bool = False) -> dict:
    """Map the cells over ``executor`` in blocks of ``block``; the payload's ``cells`` and ``designs`` parts
    (``progress``: a bar counting the cells).

    Raises
    ------
    SimulationError
        A worker or the Dask scheduler was lost (one line).
    """
    instance(job, WorkspaceJob, "run_workspace(job)", "a WorkspaceJob (arm_drake.make_workspace_job)")
    block = count(block, "run_workspace(block)", "cells per block")
    if not isinstance(executor, InlineExecutor):  # inline, the process's one table serves every cell already
        job = with_scheduled_nodes(job, executor=executor, progress=progress)
    n = len(job.targets)
    units = [list(range(a, min(a + block, n))) for a in range(0, n, block)]
    bar = progress_bar(n, "workspace", "cell", progress)
    cells = []
    for part in map_units(executor, evaluate_cells, job, units, kept="nothing of the map is kept; run it again"):
        cells += part
        bar.update(len(part))
    bar.close()
    def peak(name, key):  # over the cells that ran to the end (a diverged move has no torques)
        ran = [c["metrics"][name][key] for c in cells if not c["metrics"][name]["diverged"]]
        return np.max(ran, axis=0).tolist() if ran else None

    designs = [{"name": name, "kind": sf.kind,
                "fraction_meeting_spec": sum(c["designs"][name] for c in cells) / n,
                "diverged_cells": sum(c["metrics"][name]["diverged"] for c in cells),
                "peak_command_Nm": peak(name, "peak_command_Nm"), "peak_applied_Nm": peak(name, "peak_applied_Nm"),
                "effort_limits_Nm": None if job.torque_limits is None else list(job.torque_limits)}
               for name, sf in job.designs]
    return {"cells": cells, "workspace_designs": designs}


__all__ = ["WorkspaceJob", "clear_caches", "design_nodes", "evaluate_cells", "make_workspace_job", "move_metrics",
           "run_workspace", "scheduled_node_plan", "with_scheduled_nodes", "workspace_offsets"]
