"""Simulator runs of the controller diagrams and step metrics from their loggers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator

from .errors import ConfigError
from .metrics import step_metrics
from .search import PAIRS
from .systems import ControlDiagram

#: Integrator target accuracy (Drake's default RK3 with error control).
ACCURACY = 1e-9


@dataclass(frozen=True)
class SimulationConfig:
    """The ``simulation`` section.

    Attributes
    ----------
    t_final : float
        Simulated time per step response [s]; > 0.
    log_period : float
        Logger sample period [s]; > 0.
    nonlinear_step : float
        Reference step on the nonlinear arm [rad] (a unit step would leave the
        linear region); > 0.
    accuracy : float
        Integrator target accuracy; > 0.
    """

    t_final: float = 6.0
    log_period: float = 1e-3
    nonlinear_step: float = 0.05
    accuracy: float = ACCURACY
    FIELDS = ("t_final", "log_period", "nonlinear_step", "accuracy")

    @classmethod
    def from_mapping(cls, data) -> "SimulationConfig":
        from .parameters import _check_keys, _number

        data = dict(_check_keys(data or {}, cls.FIELDS, "simulation"))
        kw = {}
        for k in cls.FIELDS:
            if k in data:
                v = _number(data[k], f"simulation.{k}")
                if v <= 0:
                    raise ConfigError(f"simulation.{k}: expected a value > 0, got {v}")
                kw[k] = v
        return cls(**kw)


@dataclass
class StepRun:
    """Logs of one step on reference channel ``input`` (1-based)."""

    input: int
    amplitude: float
    t: np.ndarray
    r: np.ndarray
    y: np.ndarray  # deviation from y0, shape (3, T)
    u: np.ndarray  # commanded torque, shape (3, T)
    x: np.ndarray  # state (report order; absolute for the nonlinear plant)
    x_hat: np.ndarray | None


def run_step(cd: ControlDiagram, input_index: int, amplitude: float = 1.0, t_final: float = 6.0,
             estimation_error=None, x_initial_offset=None, disturbance=None,
             accuracy: float = ACCURACY) -> StepRun:
    """Simulate a step of ``amplitude`` on reference channel ``input_index`` (1-based).

    Parameters
    ----------
    cd : ControlDiagram
    input_index : int
        1, 2 or 3.
    amplitude : float
        Step size [rad].
    t_final : float
        [s]
    estimation_error : array_like (6,), optional
        x_hat(0) - (x(0) - x0) for a diagram with an observer.
    x_initial_offset : array_like (6,), optional
        x(0) - x0 (default 0: the plant starts at the operating point).
    disturbance : array_like (3,), optional
        Constant joint-torque disturbance [N m] (default 0).
    """
    if input_index not in (1, 2, 3):
        raise ValueError(f"input_index: expected 1, 2 or 3, got {input_index}")
    diagram = cd.diagram
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    r = np.zeros(3)
    r[input_index - 1] = amplitude
    ref_ctx = cd.reference.GetMyMutableContextFromRoot(root)
    cd.reference.get_mutable_source_value(ref_ctx).set_value(r)
    diagram.GetInputPort("torque_disturbance").FixValue(root, np.zeros(3) if disturbance is None else np.asarray(disturbance, float))
    dx0 = np.zeros(6) if x_initial_offset is None else np.asarray(x_initial_offset, float)
    plant_ctx = cd.plant.GetMyMutableContextFromRoot(root)
    if cd.plant_kind == "linear":
        plant_ctx.SetContinuousState(dx0)
    else:
        from .model import arm_indexing

        idx = arm_indexing(cd.plant)
        cd.plant.SetPositionsAndVelocities(plant_ctx, idx.to_plant_state(cd.x0 + dx0))
    if cd.observer is not None:
        obs_ctx = cd.observer.GetMyMutableContextFromRoot(root)
        e0 = np.zeros(6) if estimation_error is None else np.asarray(estimation_error, float)
        obs_ctx.SetContinuousState(dx0 + e0)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(accuracy)
    simulator.Initialize()
    simulator.AdvanceTo(t_final)
    logs = {k: lg.FindLog(root) for k, lg in cd.loggers.items()}
    t = logs["y"].sample_times()
    y = logs["y"].data() - cd.y0[:, None]
    if not np.all(np.isfinite(y)):
        raise FloatingPointError(f"{cd.name}: simulation diverged (non-finite output)")
    return StepRun(input_index, amplitude, t, logs["r"].data(), y, logs["u"].data(), logs["x"].data(),
                   logs["x_hat"].data() if "x_hat" in logs else None)


@dataclass
class DiagramMetrics:
    """Per-pair step metrics (normalized by the step amplitude) and peak |u| per input."""

    metrics: dict  # (input, output) -> StepMetrics
    peak_u: dict  # input -> max |u - u0| [N m] per unit of amplitude
    runs: list

    def payload(self) -> dict:
        return {
            "pairs": [
                {"input": i, "output": j, **self.metrics[(i, j)].as_dict(), "peak_abs_u_Nm": self.peak_u[i]}
                for (i, j) in PAIRS
            ]
        }


def simulate_all(cd: ControlDiagram, amplitude: float = 1.0, t_final: float = 6.0, estimation_error=None,
                 accuracy: float = ACCURACY) -> DiagramMetrics:
    """Three runs (a step on each reference channel) and the metrics of all 9 pairs."""
    metrics, peak_u, runs = {}, {}, []
    for i in (1, 2, 3):
        run = run_step(cd, i, amplitude, t_final, estimation_error, accuracy=accuracy)
        runs.append(run)
        for j in (1, 2, 3):
            target = 1.0 if i == j else 0.0
            metrics[(i, j)] = step_metrics(run.t, run.y[j - 1] / amplitude, target=target)
        peak_u[i] = float(np.max(np.abs(run.u - cd.u0[:, None])) / amplitude)
    return DiagramMetrics(metrics, peak_u, runs)


def build_for(cfg, diagram: str, plant: str, source: str = "drake", alpha=None, at: str | None = None):
    """Design the report's controller for ``cfg`` and build the chosen diagram.

    By default (``at=None``) the linear plant uses ``source`` at the report's
    point and the nonlinear plant is designed at the gravity-compensated
    equilibrium (seed-review E3).  ``alpha`` overrides ``design.alpha``.

    Returns
    -------
    ControlDiagram
    """
    from .design import design_report_controller
    from .linearize import linear_model
    from .systems import MakeObserverCompensatorDiagram, MakeStateFeedbackDiagram

    if diagram not in ("sf", "obc"):
        raise ValueError(f"diagram: expected 'sf' or 'obc', got {diagram!r}")
    dcfg, simcfg = cfg.design, cfg.simulation
    at = at or ("equilibrium" if plant == "nonlinear" else "report")
    model = linear_model(cfg, source, at)
    comp = design_report_controller(model, alpha or dcfg.alpha, dcfg.observer_factor, dcfg.allow_unstable)
    if diagram == "sf":
        return MakeStateFeedbackDiagram(model, comp.sf, plant, cfg.arm, simcfg.log_period)
    return MakeObserverCompensatorDiagram(model, comp.sf, comp.L, plant, cfg.arm, simcfg.log_period)


def diagram_script(diagram: str, plant: str, argv=None, doc: str = "") -> int:
    """Shared ``main()`` of the scripts in ``diagrams/``: build, simulate, export graphviz and a plot."""
    import argparse
    from pathlib import Path

    from . import plotting
    from .parameters import load_config
    from .systems import export_graphviz

    ap = argparse.ArgumentParser(description=doc.strip().splitlines()[0] if doc else None)
    ap.add_argument("--out", default="out", help="output folder (default ./out)")
    ap.add_argument("--config", help="YAML configuration merged over the default")
    ap.add_argument("--source", default="drake", help="linear model source for the linear plant (default drake)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    scfg, simcfg = cfg.search, cfg.simulation
    cd = build_for(cfg, diagram, plant, args.source)
    out = Path(args.out)
    info = export_graphviz(cd.diagram, out / cd.name)
    amp = simcfg.nonlinear_step if plant == "nonlinear" else 1.0
    res = simulate_all(cd, amp, simcfg.t_final, accuracy=simcfg.accuracy)
    paths = plotting.step_grid({cd.name: plotting.runs_series(res.runs)}, out / f"{cd.name}_steps",
                               f"{cd.name}: step responses (step {amp} rad, normalized)",
                               scfg.max_settling_time_s, scfg.max_overshoot_pct, res.metrics)
    print(f"wrote {info['dot']}" + (f", {info['svg']}" if info["svg"] else "") + ", " + ", ".join(map(str, paths)))
    if info["note"]:
        print(info["note"])
    return 0
