"""Benchmark of the nonlinear step responses: dense output against the 1 kHz-logger path.

Baseline, measured in the same process: the path before the platform change,
rebuilt here through the public API (the same closed loop plus
``LogVectorOutput`` loggers every 1 ms on r, y, u and x, Drake's RK3 at
accuracy 1e-9), whose publish events force an integrator step boundary every
millisecond.  Fast path: :func:`arm_drake.experiments.simulate.simulate_steps`
(RK5 at 1e-9, no loggers, the integrator's dense output sampled at 1 ms).

Prints the median wall time of each (the single run: median of 5x the repeats), the ratio, the real-time factor of one
6 s step response, and the largest settling-time difference between the two.

    python benchmarks/simulate.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def _median(fn, repeat, with_min=False):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    if with_min:
        return statistics.median(ts), min(ts), out
    return statistics.median(ts), out


def logger_path(scenario, model, comp, diagram_kind):
    """The previous path: loggers every 1 ms, RK3 at 1e-9; returns the 9-pair metrics."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from arm_drake.experiments.metrics import step_metrics
    from arm_drake.systems.closed_loop import AddClosedLoop
    from arm_drake.systems.controllers import (
        MakeObserverBasedController,
        MakeStateFeedbackController,
    )

    amp, t_final = scenario.simulation.nonlinear_step, scenario.simulation.t_final
    metrics = {}
    for i in (1, 2, 3):
        builder = DiagramBuilder()
        if diagram_kind == "sf":
            ctrl = MakeStateFeedbackController(comp.sf, model.x0, model.u0)
        else:
            ctrl = MakeObserverBasedController(comp.sf, comp.L, model, x0=model.x0, u0=model.u0)
        loop = AddClosedLoop(builder, ctrl, plant="nonlinear", model=model, arm=scenario.arm)
        builder.ExportInput(loop.reference, "reference")
        builder.ExportInput(loop.torque_disturbance, "torque_disturbance")
        logs = {k: LogVectorOutput(getattr(loop, k), builder, 1e-3) for k in ("output", "actuation", "state")}
        diagram = builder.Build()
        sim = Simulator(diagram)
        ctx = sim.get_mutable_context()
        r = np.zeros(3)
        r[i - 1] = amp
        diagram.GetInputPort("reference").FixValue(ctx, r)
        diagram.GetInputPort("torque_disturbance").FixValue(ctx, np.zeros(3))
        loop.set_initial_state(ctx)
        sim.get_mutable_integrator().set_target_accuracy(1e-9)
        sim.Initialize()
        sim.AdvanceTo(t_final)
        log = logs["output"].FindLog(ctx)
        y = log.data() - loop.y0[:, None]
        for j in (1, 2, 3):
            metrics[(i, j)] = step_metrics(log.sample_times(), y[j - 1] / amp, target=1.0 if i == j else 0.0)
    return metrics


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (the median is printed)")
    args = ap.parse_args(argv)

    from arm_drake.config import default_scenario
    from arm_drake.systems.kinds import design_controller
    from arm_drake.experiments.closed_loops import build_for
    from arm_drake.experiments.simulate import run_step, simulate_steps
    from arm_drake.model.linearize import linear_model

    scenario = default_scenario()
    model = linear_model(scenario, "drake", "equilibrium")
    comp = design_controller(model, scenario.design)
    t_final = scenario.simulation.t_final
    print(f"{'measurement':58s} {'seconds':>9s} {'ratio':>8s}")
    for kind in ("sf", "obc"):
        cd = build_for(scenario, kind, "nonlinear")
        t_base, m_base = _median(lambda: logger_path(scenario, model, comp, kind), args.repeat)
        t_fast, res = _median(lambda: simulate_steps(cd, scenario), args.repeat)
        t_one, t_one_min, run = _median(lambda: run_step(cd, 1, scenario.simulation.nonlinear_step, t_final,
                                                         simulator_config=scenario.simulation.simulator),
                                        5 * args.repeat, with_min=True)
        d_ts = max(abs(res.metrics[p].settling_time_s - m_base[p].settling_time_s) for p in m_base)
        print(f"{cd.name + ': 1 kHz loggers, RK3 (baseline, 3 runs)':58s} {t_base:9.4f} {1.0:8.2f}")
        print(f"{cd.name + ': dense output, RK5 (3 runs, 9 pairs)':58s} {t_fast:9.4f} {t_base / t_fast:8.2f}")
        print(f"{cd.name + f': one {t_final:g} s step, x real time (median)':58s} {t_one:9.4f} {t_final / t_one:8.0f}")
        print(f"{cd.name + f': one {t_final:g} s step, x real time (fastest)':58s} {t_one_min:9.4f} "
              f"{t_final / t_one_min:8.0f}")
        print(f"{cd.name + ': max |settling difference| vs baseline [s]':58s} {d_ts:9.2e}")
        print(f"{cd.name + ': integrator steps of one step response':58s} {run.steps:9d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
