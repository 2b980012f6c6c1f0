"""The controller that runs, linearized at the operating point: what margins and linear plants use.

A kind's controller is a Drake diagram (the report's affine law, gravity
compensation, computed torque, gain scheduling, integral action, an observer
in front of any of them). Its small-signal behaviour about the operating point
is what the loop's margins are made of, so it is taken from the controller
itself, with Drake's ``Linearize``, never from the design's matrices: for
gravity compensation the two differ by dg/dq.

``u - u(op) = C xc + D (m - m_op) + Dr r``, ``xc' = A xc + B (m - m_op)``, where
``m`` is what the controller measures (the state x, or the angles y for an
observer-based controller) and ``xc`` the controller's own state (an
integrator, an observer's estimate).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError


@dataclass(frozen=True, kw_only=True)
class LinearizedController:
    """A controller's linearization about its operating point.

    Attributes
    ----------
    A, B, C, D : ndarray
        The controller's own state xc (``A`` nc x nc) driven by the measured deviation (``B``), and the
        torque deviation ``u - u_op = C xc + D (m - m_op)`` [N m].
    Dr : ndarray (3, 3)
        The direct gain from the reference [N m/rad] (the prescaler G of an affine law).
    measured : {"estimated_state", "measured_output"}
        What the controller measures: x [rad, rad/s] (6) or y [rad] (3).
    u_op : ndarray (3,)
        The controller's torque at the operating point [N m].
    method : str
        ``Drake Linearize`` (AutoDiffXd), or ``central differences`` for a controller Drake cannot
        differentiate (a Python ``LeafSystem``: gain scheduling).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Dr: np.ndarray
    measured: str
    u_op: np.ndarray
    method: str

    @property
    def loop_K(self) -> np.ndarray:
        """The gain on the measured deviation, ``-D``: K of an affine state-feedback law, to rounding."""
        return -self.D

    def has_inert_state(self, tol: float = 1e-12) -> bool:
        """True when the controller's own state does not reach its torque (C = 0) or it has none."""
        return self.C.size == 0 or float(np.abs(self.C).max()) <= tol


#: Relative step of the central differences (the laws are smooth, or piecewise linear between poses).
_FD_STEP = 1e-6


def _central_differences(controller, context, port, u_port) -> tuple:
    """(A, B, C, D): the controller's state derivative and torque differentiated by central differences with
    respect to its continuous state and the input ``port``."""
    xc = context.get_mutable_continuous_state_vector()
    x_base = xc.CopyToVector()
    m_base = np.asarray(port.Eval(context), dtype=float).copy()
    derivatives = controller.AllocateTimeDerivatives()

    def evaluate():
        controller.CalcTimeDerivatives(context, derivatives)
        return derivatives.CopyToVector(), np.asarray(u_port.Eval(context), dtype=float).copy()

    def column(set_value, base, j):
        h = _FD_STEP * max(1.0, abs(base[j]))
        plus, minus = base.copy(), base.copy()
        plus[j] += h
        minus[j] -= h
        set_value(plus)
        fp, up = evaluate()
        set_value(minus)
        fm, um = evaluate()
        set_value(base)
        return (fp - fm) / (2 * h), (up - um) / (2 * h)

    nc, nm = x_base.size, m_base.size
    A, C = np.zeros((nc, nc)), np.zeros((3, nc))
    B, D = np.zeros((nc, nm)), np.zeros((3, nm))
    for j in range(nc):
        A[:, j], C[:, j] = column(lambda v: context.SetContinuousState(v), x_base, j)
    for j in range(nm):
        B[:, j], D[:, j] = column(lambda v: port.FixValue(context, v), m_base, j)
    return A, B, C, D


def LinearizeController(controller, *, measurement) -> LinearizedController:
    """Linearize ``controller`` about a zero reference (and reference derivatives) and ``measurement``.

    Parameters
    ----------
    controller : Diagram
        Inputs ``reference`` [rad] and ``estimated_state`` or ``measured_output`` (and optionally ``reference_derivatives``),
        output ``actuation`` [N m]; its own state, if any, at its default (zero: at rest).
    measurement : array_like
        The operating point's measured value: x0 for ``estimated_state``, y0 = C x0 for ``measured_output``.

    Returns
    -------
    LinearizedController

    Raises
    ------
    ModelError
        For a controller without a ``reference`` input and a ``estimated_state`` or ``measured_output`` input.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> ctrl, _ = ad.MakeControllerFor(sf, C=model.C, x0=model.x0, u0=model.u0)
    >>> lin = ad.LinearizeController(ctrl, measurement=model.x0)
    >>> bool(np.allclose(lin.loop_K, sf.K, atol=1e-9)), lin.method
    (True, 'Drake Linearize')
    """
    from pydrake.systems.primitives import Linearize

    measured = "estimated_state" if controller.HasInputPort("estimated_state") else "measured_output"
    if not (controller.HasInputPort("reference") and controller.HasInputPort(measured)):
        raise ModelError(f"controller: {controller.get_name()!r} needs inputs 'reference' and 'estimated_state' or 'measured_output' "
                         "to be linearized")
    context = controller.CreateDefaultContext()
    controller.GetInputPort("reference").FixValue(context, np.zeros(3))
    if controller.HasInputPort("reference_derivatives"):
        controller.GetInputPort("reference_derivatives").FixValue(context, np.zeros(6))
    m_port = controller.GetInputPort(measured)
    m_port.FixValue(context, np.asarray(measurement, dtype=float))
    u_port = controller.GetOutputPort("actuation")
    u_op = np.asarray(u_port.Eval(context), dtype=float).copy()
    try:
        controller.ToAutoDiffXd()
    except RuntimeError:
        # written here: Drake's Linearize needs AutoDiffXd, which a Python LeafSystem does not have
        A, B, C, D = _central_differences(controller, context, m_port, u_port)
        Dr = _central_differences(controller, context, controller.GetInputPort("reference"), u_port)[3]
        return LinearizedController(A=A, B=B, C=C, D=D, Dr=Dr, measured=measured, u_op=u_op,
                                    method="central differences")

    def linearize(port):
        # the controller alone need not be at rest there (an observer's estimate moves when the arm is
        # held away from its equilibrium): a first-order expansion, no equilibrium check
        return Linearize(controller, context, input_port_index=port.get_index(),
                         output_port_index=u_port.get_index(), equilibrium_check_tolerance=np.inf)

    lin = linearize(m_port)
    ref = linearize(controller.GetInputPort("reference"))
    return LinearizedController(A=np.asarray(lin.A()), B=np.asarray(lin.B()), C=np.asarray(lin.C()),
                                D=np.asarray(lin.D()), Dr=np.asarray(ref.D()), measured=measured, u_op=u_op,
                                method="Drake Linearize")


def closed_loop_matrices(model, lin: LinearizedController):
    """``(A_cl, B_d, C_y)`` of the linear model closed by the state-feedback controller ``lin``: the plant's
    state and the controller's, a joint torque d entering as ``B_d d``, the output deviation ``C_y``. A
    controller state the torque never sees (computed torque's unused integrator) is left out: it has no
    steady state and no effect."""
    if lin.measured != "estimated_state":
        raise ModelError("controller: the closed loop of an observer-based controller is not formed here; "
                         "expected a state-feedback controller")
    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    if lin.has_inert_state():
        lin = dataclasses.replace(lin, A=np.zeros((0, 0)), B=np.zeros((0, lin.D.shape[1])), C=np.zeros((3, 0)))
    nc = lin.A.shape[0]
    Acl = np.block([[A + B @ lin.D, B @ lin.C], [lin.B, lin.A]])
    return Acl, np.vstack([B, np.zeros((nc, B.shape[1]))]), np.hstack([C, np.zeros((C.shape[0], nc))])


def linear_equivalent(design, controller, *, x0):
    """``design`` with K and G of ``controller`` linearized at the absolute state ``x0``: the affine law
    ``u = G r - K x`` a model-based kind is on a linear plant.

    Raises
    ------
    ModelError
        When the controller's own state reaches its torque (no static law is equivalent to it).
    """
    lin = LinearizeController(controller, measurement=x0)
    if not lin.has_inert_state():
        raise ModelError(f"controller: {controller.get_name()!r} has a state that reaches its torque; no static "
                         "linear law is equivalent to it")
    return dataclasses.replace(design, K=lin.loop_K, G=lin.Dr)


__all__ = ["LinearizeController", "LinearizedController", "closed_loop_matrices", "linear_equivalent"]
