"""The state-feedback law as it runs on a processor: sampled, delayed, with encoders.

::

    state --> [q | v] --q--> [encoder_quantizer] --q_measured--+--------------------------+
                      |                                        |                          |
                      +--v (ideal) ------------+   [previous_angles, velocity_difference] (difference)
                                               |               |                          |
                                      [measured_state: q_measured, v] <-------------------+
                                               |            or [discrete_observer] (observer: x_hat from q_measured, u)
                                               v
              reference --> [the kind's controller, unchanged] --u_cmd--> [torque_hold] or [computation_delay] --> u

Every discrete part updates at the same instants t_k = k T: the encoder is
read, the velocity formed, the law evaluated and its torque held until
t_{k+1} (Drake ``ZeroOrderHold``), or, with a computation delay of d samples,
until d samples later (Drake ``DiscreteTimeDelay``). The observer is Drake's
discrete ``AffineSystem`` (a predictor on the angles and the applied torque).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    AffineSystem,
    Demultiplexer,
    DiscreteTimeDelay,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)

from ..config.implementation import Implementation, validate_implementation
from ..design.discrete import discrete_observer_gain, zoh_model
from ..boundary import array, instance, positive
from ..errors import ModelError


class EncoderQuantizer(LeafSystem):
    """Joint angles as incremental encoders on the motor shafts report them.

    Input port ``q`` [rad] (3); output port ``q_measured`` [rad] (3): each
    angle rounded to its joint's resolution ``2 pi / (counts x gear ratio)``.
    Stateless (direct feedthrough); drawn only when a sampled part reads it.
    """

    def __init__(self, resolution_rad):
        super().__init__()
        self.resolution = array(resolution_rad, (3,), "EncoderQuantizer(resolution_rad)", "3 resolutions [rad] > 0")
        if np.any(self.resolution <= 0):
            raise ModelError(f"EncoderQuantizer(resolution_rad): expected 3 resolutions [rad] > 0, got "
                             f"{self.resolution.tolist()}")
        self.q = self.DeclareVectorInputPort("q", 3)
        self.q_measured = self.DeclareVectorOutputPort("q_measured", 3, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        q = self.q.Eval(context)
        output.SetFromVector(np.round(q / self.resolution) * self.resolution)


def AddBackwardDifference(builder: DiagramBuilder, q_port, period: float, filter_hz: float | None = None):
    """Velocity from sampled angles, ``d[k] = (q[k] - q[k-1]) / T``, optionally low-passed; returns its port.

    Drake systems only: a ``ZeroOrderHold`` keeps q[k-1] (its output before the
    update at t_k), a ``MatrixGain`` forms the difference with direct
    feedthrough of q[k] (Drake's ``DiscreteDerivative`` has none: in a loop
    closed through a hold its difference would arrive one sample late), and a
    discrete ``LinearSystem`` is the first-order low-pass
    ``v[k] = a v[k-1] + (1 - a) d[k]``, ``a = exp(-2 pi f T)``.
    Ports: ``q`` [rad] in, ``v`` [rad/s] out (3 each).
    """
    T = positive(period, "AddBackwardDifference(period)", "a sample period [s]")
    if filter_hz is not None:
        positive(filter_hz, "AddBackwardDifference(filter_hz)", "a cut-off frequency [Hz]")
    previous = builder.AddNamedSystem("previous_angles", ZeroOrderHold(T, 3))
    builder.Connect(q_port, previous.get_input_port())
    both = builder.AddNamedSystem("angle_pair", Multiplexer([3, 3]))
    builder.Connect(q_port, both.get_input_port(0))
    builder.Connect(previous.get_output_port(), both.get_input_port(1))
    eye = np.eye(3)
    difference = builder.AddNamedSystem("velocity_difference", MatrixGain(np.hstack([eye, -eye]) / T))
    builder.Connect(both.get_output_port(), difference.get_input_port())
    if filter_hz is None:
        return difference.get_output_port(), (previous,)
    a = math.exp(-2.0 * math.pi * filter_hz * T)
    low_pass = builder.AddNamedSystem("velocity_filter", LinearSystem(A=a * eye, B=(1 - a) * eye, C=a * eye,
                                                                      D=(1 - a) * eye, time_period=T))
    builder.Connect(difference.get_output_port(), low_pass.get_input_port())
    return low_pass.get_output_port(), (previous,)


def encoder_resolution(counts_per_rev: int | None, gear_ratios) -> np.ndarray | None:
    """Joint-angle resolution [rad] of encoders with ``counts_per_rev`` on motors geared by ``gear_ratios``."""
    if counts_per_rev is None:
        return None
    return 2.0 * math.pi / (counts_per_rev * np.asarray(gear_ratios, dtype=float))


def MakeSampledController(controller, *, model, implementation, x0, u0, gear_ratios, observer_poles=None,
                          inert_continuous_state: bool = False):
    """Any controller without a continuous state of its own, run as a sampled controller (module docstring).

    The wrapper reads the encoders, forms the velocities and holds (or delays)
    the torque; the law itself is ``controller``, unchanged: the report's affine
    law, gravity compensation, gain scheduling, computed torque alike.

    Parameters
    ----------
    controller : Diagram
        Inputs ``reference`` [rad] and ``estimated_state`` [rad, rad/s] (and optionally
        ``reference_derivatives``), output ``actuation`` [N m]; no continuous state (a
        kind's controller: :func:`~arm_drake.systems.kinds.MakeControllerFor`).
    model : LinearModel
        For the observer's zero-order-hold model.
    implementation : Implementation
        ``sample_period_s`` (required), ``delay_samples``, ``encoder_counts_per_rev``,
        ``velocity_source``, ``velocity_filter_hz``.
    x0, u0 : array_like
        The operating point (absolute on the nonlinear arm, zero on the linear plant).
    gear_ratios : array_like (3,)
        The encoders sit on the motor shafts.
    observer_poles : array_like (6,), optional
        Continuous poles of the observer (``velocity_source: observer``), mapped by z = exp(s T).
    inert_continuous_state : bool
        The controller's continuous states do not reach its output (Drake's
        ``InverseDynamicsController`` keeps an integrator of the position
        error, inert with ``ki = 0``: computed torque), so it may be sampled.

    Returns
    -------
    sampled : Diagram
        Inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s] (and ``reference_derivatives`` where
        ``controller`` has it); output ``actuation`` [N m], the held (or delayed) torque.
    initialize : callable
        ``initialize(root_context, x_initial)``: the hold (or the delay line) at u0, the difference
        at the first angles, the observer at the initial state.

    Raises
    ------
    ModelError
        Without a sample period, an unknown velocity source, or a controller with a continuous state
        (integral action) or without a ``estimated_state`` input.
    """
    im = instance(implementation, Implementation, "MakeSampledController(implementation)", "an Implementation section")
    if im.sample_period_s is None:
        raise ModelError("implementation.sample_period_s: a sampled controller needs a period")
    validate_implementation(im, "implementation", None)  # a period > 0, a known velocity source, a delay >= 0
    if controller.num_continuous_states() > 0 and not inert_continuous_state:
        raise ModelError(f"implementation: the controller {controller.get_name()!r} has a continuous state of its own "
                         "(integral action); expected a controller without one to sample")
    if not controller.HasInputPort("estimated_state"):
        raise ModelError(f"implementation: the controller {controller.get_name()!r} has no 'estimated_state' input; expected a "
                         "state-feedback controller (a sampled controller estimates its velocities itself)")
    T = float(im.sample_period_s)
    x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
    builder = DiagramBuilder()
    split = builder.AddNamedSystem("state_split", Demultiplexer([3, 3]))
    q_port, v_port = split.get_output_port(0), split.get_output_port(1)
    resolution = encoder_resolution(im.encoder_counts_per_rev, gear_ratios)
    if resolution is not None:
        quantizer = builder.AddNamedSystem("encoder_quantizer", EncoderQuantizer(resolution))
        builder.Connect(q_port, quantizer.q)
        q_port = quantizer.q_measured
    law = builder.AddSystem(controller)
    if im.delay_samples == 0:
        hold = builder.AddNamedSystem("torque_hold", ZeroOrderHold(T, 3))
    else:
        hold = builder.AddNamedSystem("computation_delay", DiscreteTimeDelay(T, im.delay_samples, 3))
    builder.Connect(law.GetOutputPort("actuation"), hold.get_input_port())
    difference = observer = None
    if im.velocity_source == "observer":
        if observer_poles is None:
            raise ModelError("implementation.velocity_source: observer needs the observer's poles")
        Ad, Bd = zoh_model(model.A, model.B, T)
        C = np.asarray(model.C, dtype=float)
        Ld = discrete_observer_gain(model, observer_poles, T)
        y0 = C @ x0
        # x_hat[k+1] = (Ad - Ld C) x_hat + Bd (u - u0) + Ld (y - y0); the output x0 + x_hat
        observer = builder.AddNamedSystem("discrete_observer", AffineSystem(
            A=Ad - Ld @ C, B=np.hstack([Bd, Ld]), f0=-(Bd @ u0 + Ld @ y0), C=np.eye(6), D=np.zeros((6, 6)),
            y0=x0, time_period=T))
        inputs = builder.AddNamedSystem("observer_inputs", Multiplexer([3, 3]))
        # the torque applied from t_k on: the law's own with no delay, the delay line's output with one
        applied = law.GetOutputPort("actuation") if im.delay_samples == 0 else hold.get_output_port()
        builder.Connect(applied, inputs.get_input_port(0))
        builder.Connect(q_port, inputs.get_input_port(1))
        builder.Connect(inputs.get_output_port(), observer.get_input_port())
        builder.Connect(observer.get_output_port(), law.GetInputPort("estimated_state"))
    else:
        if im.velocity_source == "difference":
            v_port, difference = AddBackwardDifference(builder, q_port, T, im.velocity_filter_hz)
        measured = builder.AddNamedSystem("measured_state", Multiplexer([3, 3]))
        builder.Connect(q_port, measured.get_input_port(0))
        builder.Connect(v_port, measured.get_input_port(1))
        builder.Connect(measured.get_output_port(), law.GetInputPort("estimated_state"))
    builder.ExportInput(split.get_input_port(), "estimated_state")
    builder.ExportInput(law.GetInputPort("reference"), "reference")
    if law.HasInputPort("reference_derivatives"):
        builder.ExportInput(law.GetInputPort("reference_derivatives"), "reference_derivatives")
    builder.ExportOutput(hold.get_output_port(), "actuation")
    sampled = builder.Build()
    sampled.set_name(f"sampled_{controller.get_name()}")
    for keep in ("arm_plant",):  # a model-based law's own plant, which Drake holds by pointer only
        if hasattr(controller, keep):
            setattr(sampled, keep, getattr(controller, keep))

    def initialize(root_context, x_initial) -> None:
        x_initial = np.asarray(x_initial, dtype=float)
        ctx = hold.GetMyMutableContextFromRoot(root_context)
        n = ctx.get_discrete_state_vector().size()
        ctx.SetDiscreteState(np.tile(u0, n // 3))
        q_first = x_initial[:3] if resolution is None else np.round(x_initial[:3] / resolution) * resolution
        if difference is not None:  # at rest at the first angles: no jump at t = 0
            difference[0].GetMyMutableContextFromRoot(root_context).SetDiscreteState(q_first)
        if observer is not None:
            observer.GetMyMutableContextFromRoot(root_context).SetDiscreteState(x_initial - x0)

    return sampled, initialize


__all__ = ["AddBackwardDifference", "EncoderQuantizer", "MakeSampledController", "encoder_resolution"]
