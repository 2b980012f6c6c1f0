"""Controllers as Drake diagrams: state feedback and the observer-based compensator.

Every system is named so graphviz exports read well, and every builder returns
the diagram with handles to its parts.  Signals (report order, units):

* ``r`` reference, joint-angle step command [rad] (deviation from y0);
* ``u`` commanded joint torque [N m] (absolute: ``u0 + G r - K dx``);
* ``y = C x`` measured joint angles [rad] (absolute for the nonlinear plant,
  deviation for a linear one);
* ``x_hat`` estimated state deviation [rad, rad/s].

The diagram exports one input, ``torque_disturbance`` [N m], added to ``u``
before the plant (the observer sees only the commanded ``u``); simulations fix
it to zero unless given.  More named inputs can be exported the same way.

On the nonlinear ``MultibodyPlant`` the controller is designed on the linear
model at the gravity-compensated equilibrium and commands
``u = u0 - K (x - x0) + G r`` (seed-review E3).
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.systems.estimators import LuenbergerObserver
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LinearSystem,
    LogVectorOutput,
    MatrixGain,
)

from .design import StateFeedbackDesign
from .errors import ModelError
from .linearize import LinearModel
from .model import AddArmPlant, arm_indexing
from .parameters import ArmParameters
from .fileio import write_bytes_atomic, write_text_atomic

PLANTS = ("linear", "nonlinear")
#: Sample period of the loggers [s]; metrics interpolate between samples.
LOG_PERIOD = 1e-3


@dataclass
class ControlDiagram:
    """A built controller diagram and handles to its parts.

    Attributes
    ----------
    diagram : Diagram
    plant : System
        ``LinearSystem`` (state = deviation dx) or ``MultibodyPlant``.
    plant_kind : str
        ``linear`` or ``nonlinear``.
    reference : ConstantVectorSource
        Its value is set per context (see :func:`set_reference`).
    loggers : dict of str -> VectorLogSink
        ``r``, ``y``, ``u``, ``x`` and, with an observer, ``x_hat``.
    observer : LuenbergerObserver or None
    model : LinearModel
        The model the controller was designed on (and the linear plant's).
    design : StateFeedbackDesign
    L : ndarray or None
    x0, u0, y0 : ndarray
        Operating point the controller acts about (zero for a linear plant).
    """

    diagram: Diagram
    plant: object
    plant_kind: str
    reference: ConstantVectorSource
    loggers: dict
    observer: object
    model: LinearModel
    design: StateFeedbackDesign
    L: np.ndarray | None
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    keep_alive: list = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.diagram.get_name()


def _named(builder: DiagramBuilder, system, name: str):
    system.set_name(name)
    return builder.AddSystem(system)


def _build(model: LinearModel, design: StateFeedbackDesign, plant_kind: str, arm: ArmParameters | None,
           L: np.ndarray | None, log_period: float, name: str) -> ControlDiagram:
    if plant_kind not in PLANTS:
        raise ModelError(f"plant: expected one of {', '.join(PLANTS)}, got {plant_kind!r}")
    if plant_kind == "nonlinear":
        if arm is None:
            raise ModelError("arm: the nonlinear plant needs the arm's parameters")
        if not model.is_equilibrium():
            raise ModelError(
                f"model: the nonlinear plant needs a controller designed at an equilibrium (|f0| = "
                f"{np.max(np.abs(model.f0)):.3g}); use the model at='equilibrium' (seed-review E3)"
            )
    builder = DiagramBuilder()
    n, m = model.A.shape[0], model.B.shape[1]
    p = model.C.shape[0]
    keep = []

    reference = _named(builder, ConstantVectorSource(np.zeros(p)), "reference")
    prescaler = _named(builder, MatrixGain(design.G), "prescaler_G")
    feedback = _named(builder, MatrixGain(-design.K), "feedback_minus_K")
    control_sum = _named(builder, Adder(3, m), "control_sum")
    disturbance_sum = _named(builder, Adder(2, m), "torque_disturbance_sum")
    output_C = _named(builder, MatrixGain(model.C), "output_C")

    if plant_kind == "linear":
        x0 = np.zeros(n)
        u0 = np.zeros(m)
        plant = _named(builder, LinearSystem(model.A, model.B, np.eye(n), np.zeros((n, m))), "plant_linear")
        builder.Connect(disturbance_sum.get_output_port(), plant.get_input_port())
        x_port = plant.get_output_port()  # absolute = deviation for the linear plant
        dx_port = x_port
    else:
        x0 = model.x0
        u0 = model.u0
        plant, _ = AddArmPlant(builder, arm)
        idx = arm_indexing(plant)
        to_act = _named(builder, MatrixGain(idx.actuation_matrix().T), "to_plant_actuation")
        to_report = _named(builder, MatrixGain(idx.state_matrix()), "plant_state_to_report")
        minus_x0 = _named(builder, ConstantVectorSource(-x0), "minus_x0")
        deviation = _named(builder, Adder(2, n), "state_deviation")
        builder.Connect(disturbance_sum.get_output_port(), to_act.get_input_port())
        builder.Connect(to_act.get_output_port(), plant.get_actuation_input_port())
        builder.Connect(plant.get_state_output_port(), to_report.get_input_port())
        builder.Connect(to_report.get_output_port(), deviation.get_input_port(0))
        builder.Connect(minus_x0.get_output_port(), deviation.get_input_port(1))
        x_port = to_report.get_output_port()
        dx_port = deviation.get_output_port()
    y0 = model.C @ x0
    u0_src = _named(builder, ConstantVectorSource(u0), "u0_feedforward")

    builder.Connect(reference.get_output_port(), prescaler.get_input_port())
    builder.Connect(prescaler.get_output_port(), control_sum.get_input_port(0))
    builder.Connect(feedback.get_output_port(), control_sum.get_input_port(1))
    builder.Connect(u0_src.get_output_port(), control_sum.get_input_port(2))
    builder.Connect(control_sum.get_output_port(), disturbance_sum.get_input_port(0))
    builder.ExportInput(disturbance_sum.get_input_port(1), "torque_disturbance")
    builder.Connect(x_port, output_C.get_input_port())

    observer = None
    if L is None:
        builder.Connect(dx_port, feedback.get_input_port())
    else:
        observed = LinearSystem(model.A, model.B, model.C, np.zeros((p, m)))
        observed_context = observed.CreateDefaultContext()
        keep += [observed, observed_context]
        observer = LuenbergerObserver(observed, observed_context, np.asarray(L, dtype=float))
        observer = _named(builder, observer, "luenberger_observer")
        if plant_kind == "linear":
            builder.Connect(output_C.get_output_port(), observer.get_observed_system_output_input_port())
            builder.Connect(control_sum.get_output_port(), observer.get_observed_system_input_input_port())
        else:
            minus_y0 = _named(builder, ConstantVectorSource(-y0), "minus_y0")
            y_dev = _named(builder, Adder(2, p), "output_deviation")
            minus_u0 = _named(builder, ConstantVectorSource(-u0), "minus_u0")
            u_dev = _named(builder, Adder(2, m), "input_deviation")
            builder.Connect(output_C.get_output_port(), y_dev.get_input_port(0))
            builder.Connect(minus_y0.get_output_port(), y_dev.get_input_port(1))
            builder.Connect(control_sum.get_output_port(), u_dev.get_input_port(0))
            builder.Connect(minus_u0.get_output_port(), u_dev.get_input_port(1))
            builder.Connect(y_dev.get_output_port(), observer.get_observed_system_output_input_port())
            builder.Connect(u_dev.get_output_port(), observer.get_observed_system_input_input_port())
        builder.Connect(observer.get_estimated_state_output_port(), feedback.get_input_port())

    loggers = {}
    for key, port in (("r", reference.get_output_port()), ("y", output_C.get_output_port()),
                      ("u", control_sum.get_output_port()), ("x", x_port)):
        loggers[key] = LogVectorOutput(port, builder, log_period)
        loggers[key].set_name(f"log_{key}")
    if observer is not None:
        loggers["x_hat"] = LogVectorOutput(observer.get_estimated_state_output_port(), builder, log_period)
        loggers["x_hat"].set_name("log_x_hat")

    diagram = builder.Build()
    diagram.set_name(name)
    return ControlDiagram(diagram, plant, plant_kind, reference, loggers, observer, model, design,
                          None if L is None else np.asarray(L), x0, u0, y0, keep)


def MakeStateFeedbackDiagram(model: LinearModel, design: StateFeedbackDesign, plant: str = "linear",
                             arm: ArmParameters | None = None, log_period: float = LOG_PERIOD) -> ControlDiagram:
    """reference -> G -> adder <- -K <- plant state; u0 feed-forward on the nonlinear plant.

    Parameters
    ----------
    model : LinearModel
        The linear model (the plant itself when ``plant='linear'``).
    design : StateFeedbackDesign
    plant : {"linear", "nonlinear"}
    arm : ArmParameters
        Required for the nonlinear plant.
    log_period : float
        Logger sample period [s].
    """
    return _build(model, design, plant, arm, None, log_period, f"state_feedback_{plant}")


def MakeObserverCompensatorDiagram(model: LinearModel, design: StateFeedbackDesign, L, plant: str = "linear",
                                   arm: ArmParameters | None = None,
                                   log_period: float = LOG_PERIOD) -> ControlDiagram:
    """Drake's ``LuenbergerObserver`` on the linear model, fed y = Cx and the applied u; K acts on x_hat.

    Parameters as :func:`MakeStateFeedbackDiagram`, plus the observer gain ``L`` (6x3).
    """
    return _build(model, design, plant, arm, L, log_period, f"observer_compensator_{plant}")


def export_graphviz(diagram: Diagram, out_stem: str | Path, max_depth: int = 1) -> dict:
    """Write ``<stem>.dot`` and, when graphviz's ``dot`` is on the PATH, ``<stem>.svg``.

    Returns
    -------
    dict
        ``{"dot": path, "svg": path or None, "note": str}``.
    """
    out_stem = Path(out_stem)
    text = diagram.GetGraphvizString(max_depth=max_depth)
    dot_path = write_text_atomic(out_stem.with_suffix(".dot"), text)
    exe = shutil.which("dot")
    if exe is None:
        return {"dot": dot_path, "svg": None, "note": "graphviz 'dot' not on PATH: wrote .dot only (apt-get install graphviz for .svg)"}
    r = subprocess.run([exe, "-Tsvg"], input=text.encode(), capture_output=True, timeout=60)
    if r.returncode != 0:
        return {"dot": dot_path, "svg": None, "note": f"dot failed: {r.stderr.decode(errors='replace').strip()}"}
    svg_path = write_bytes_atomic(out_stem.with_suffix(".svg"), r.stdout)
    return {"dot": dot_path, "svg": svg_path, "note": ""}
