"""The plant with the report's signal order: the linear model or the nonlinear ``MultibodyPlant``.

:func:`AddPlant` adds either behind ports in the report's order (x = [q; qdot],
u = joint torques 1..3); :func:`operating_point` is the one place that says
what the controller acts about on each (zero on a linear plant, which runs in
deviation coordinates; the model's equilibrium on the nonlinear arm).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, LinearSystem

from ..config.constants import PLANTS
from ..errors import ModelError
from .drivetrain import AddDrivetrainArm

if TYPE_CHECKING:  # the annotations' types only (the module does not need them at run time)
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.framework import InputPort, OutputPort



def check_plant(plant: str) -> str:
    """``plant`` if it is one of :data:`PLANTS`; else a ModelError naming it."""
    if plant not in PLANTS:
        raise ModelError(f"plant: expected one of {', '.join(PLANTS)}, got {plant!r}")
    return plant


def operating_point(model, plant: str) -> tuple[np.ndarray, np.ndarray]:
    """(x0, u0) a controller acts about on ``plant``: zeros on the linear plant, the model's point on the arm.

    Raises
    ------
    ModelError
        For an unknown plant, or the nonlinear arm with a model away from an
        equilibrium (report erratum E3: a regulator there would hold a point
        the arm drifts from).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> x0, u0 = ad.operating_point(ad.linear_model(s, "drake", "equilibrium"), "nonlinear")
    >>> x0.round(4).tolist(), u0.round(3).tolist()
    ([-1.5708, 1.5708, 0.0, 0.0, 0.0, 0.0], [7.358, 7.358, 1.226])
    >>> ad.operating_point(ad.linear_model(s, "eq15", "report"), "linear")[1].tolist()
    [0.0, 0.0, 0.0]
    """
    check_plant(plant)
    if plant == "linear":
        return np.zeros(model.A.shape[0]), np.zeros(model.B.shape[1])
    if not model.is_equilibrium():
        raise ModelError(
            f"model: the nonlinear plant needs a controller designed at an equilibrium (|f0| = "
            f"{np.max(np.abs(model.f0)):.3g}); use the model at='equilibrium' (report erratum E3)"
        )
    return np.asarray(model.x0, dtype=float), np.asarray(model.u0, dtype=float)


@dataclass(kw_only=True)
class PlantPorts:
    """A plant added by :func:`AddPlant`, with report-order ports.

    Attributes
    ----------
    plant : LinearSystem or MultibodyPlant
    actuation : InputPort
        Joint torques the motors apply [N m], unclamped: ``arm.effort_limits``
        act before this port, as the loop's ``Saturation`` (the URDF has no
        ``<limit effort>``).
    external_torque : InputPort
        Joint torques from outside [N m]: on the nonlinear arm the plant's
        applied generalized force, which no motor limit touches; on a linear
        plant an adder in front of ``actuation`` (it has no limits).
    state : OutputPort
        x = [q; qdot], in rad and rad/s.
    selector : ndarray or None
        x_report = selector x_plant (nonlinear arm).
    sensed_state : OutputPort
        What the encoders measure, [rad, rad/s]: on an elastic drivetrain the motor side, the link's or the
        link's angle with the motor's velocity (``encoders``), else ``state``.
    applied_torque : OutputPort or None
        With motors modelled (``arm.drivetrain.motor``), the joint torque they give [N m].
    motor_current, motor_voltage : OutputPort or None
        With motors modelled, their currents [A] and terminal voltages [V].
    two_mass_state : OutputPort or None
        On elastic joints, (q, theta_m, qdot, w_m, in rad and rad/s) (the drivetrain model's state).
    init : callable or None
        ``init(root_context, x_report)`` puts the plant at the report-order state ``x_report``; with an
        elastic drivetrain that is what the encoders read: with motor encoders the motors' state, the links
        at rest where the gears hold them against gravity; with link encoders the links' state, the motors
        where they hold those links.
    """

    plant: MultibodyPlant | LinearSystem
    actuation: InputPort
    external_torque: InputPort
    state: OutputPort
    selector: np.ndarray | None = None
    scene_graph: SceneGraph | None = None
    sensed_state: OutputPort | None = None
    applied_torque: OutputPort | None = None
    motor_current: OutputPort | None = None
    motor_voltage: OutputPort | None = None
    init: Callable | None = None
    two_mass_state: OutputPort | None = None

    def __post_init__(self):
        if self.sensed_state is None:
            self.sensed_state = self.state


def AddPlant(builder: DiagramBuilder, plant: str, model, arm=None, *, with_scene_graph: bool = False,
             encoders: str = "motor") -> PlantPorts:
    """The plant with report-order ports (see :class:`PlantPorts`); the arm with a ``SceneGraph`` if asked
    (for a visualizer: the URDF's visual geometry), its encoders on the ``encoders`` side of the drivetrain
    (``motor``, ``link`` or ``both``; the same on rigid joints and on the linear plant).

    This is the one place the nonlinear arm is built, so the arm's ``drivetrain`` section
    (:mod:`arm_drake.systems.drivetrain`) applies wherever it runs.  The linear plant is the design
    model: rigid and ideal, whatever the drivetrain.

    Raises
    ------
    ModelError
        For an unknown plant, or the nonlinear arm without its parameters.
    """
    check_plant(plant)
    n, m = model.A.shape[0], model.B.shape[1]
    if plant == "linear":
        system = builder.AddNamedSystem("plant_linear", LinearSystem(model.A, model.B, np.eye(n), np.zeros((n, m))))
        total = builder.AddNamedSystem("torque_disturbance_sum", Adder(2, m))
        builder.Connect(total.get_output_port(), system.get_input_port())
        return PlantPorts(plant=system, actuation=total.get_input_port(0), external_torque=total.get_input_port(1),
                          state=system.get_output_port())
    if arm is None:
        raise ModelError("arm: the nonlinear plant needs the arm's parameters")
    parts = AddDrivetrainArm(builder, arm, with_scene_graph=with_scene_graph, encoders=encoders)
    motor_sys = parts.pop("motor_inertia")
    init_parts = parts.pop("init")
    system = parts["plant"]

    def init(root_context, x_report):
        init_parts(system.GetMyMutableContextFromRoot(root_context),
                   None if motor_sys is None else motor_sys.GetMyMutableContextFromRoot(root_context), x_report)

    return PlantPorts(**parts, init=init)


__all__ = ["PLANTS", "PlantPorts", "AddPlant", "check_plant", "operating_point"]
