"""Sources and inserts of a closed loop: torque limits, a torque disturbance, white noise, loggers.

Each is a small ``Add...(builder, ...) -> port`` (manipulation's ``station.py``
style): an insert takes the port it follows and returns its own output, a
source returns the port to connect.  Every system is named.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain

from ..boundary import array, positive
from ..config.disturbance import check_disturbance_horizon
from ..errors import ArgumentError


def AddTorqueSaturation(builder: DiagramBuilder, port, limits):
    """Drake's ``Saturation`` to +-``limits`` [N m] after ``port``, named ``torque_saturation``; returns its output.

    Examples
    --------
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from pydrake.systems.primitives import ConstantVectorSource
    >>> import arm_drake as ad
    >>> builder = DiagramBuilder()
    >>> u = builder.AddSystem(ConstantVectorSource([10.0, -10.0, 0.5])).get_output_port()
    >>> _ = builder.ExportOutput(ad.AddTorqueSaturation(builder, u, [8.0, 8.0, 1.3]), "applied_actuation")
    >>> d = builder.Build()
    >>> d.GetOutputPort("applied_actuation").Eval(d.CreateDefaultContext()).tolist()
    [8.0, -8.0, 0.5]
    """
    from pydrake.systems.primitives import Saturation

    limits = array(limits, (3,), "AddTorqueSaturation(limits)", "3 torque limits [N m] > 0")
    if np.any(limits <= 0):
        raise ArgumentError(f"AddTorqueSaturation(limits): expected 3 torque limits [N m] > 0, got {limits.tolist()}")
    sat = builder.AddNamedSystem("torque_saturation", Saturation(-limits, limits))
    builder.Connect(port, sat.get_input_port())
    return sat.get_output_port()


def AddLoggers(builder: DiagramBuilder, loop, period: float, names=("output", "actuation", "state")) -> dict:
    """``LogVectorOutput`` sinks on the loop's ports, named ``log_<port>`` (only when a caller asks).

    Each publish forces an integrator step boundary: the step responses of
    :mod:`arm_drake.experiments.simulate` use the integrator's dense output
    instead, and loggers are for users who want Drake's own logs.

    Returns
    -------
    dict
        Port name -> ``VectorLogSink``.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> model = ad.linear_model(ad.default_scenario(), "eq15", "report")
    >>> sf = ad.StateFeedbackDesign(K=np.zeros((3, 6)), G=np.eye(3), poles=np.zeros(6))
    >>> builder = DiagramBuilder()
    >>> loop = ad.AddClosedLoop(builder, ad.MakeStateFeedbackController(sf, np.zeros(6), np.zeros(3)),
    ...                         plant="linear", model=model)
    >>> sorted(ad.AddLoggers(builder, loop, 0.01, names=("output", "actuation")))
    ['actuation', 'output']
    """
    from pydrake.systems.primitives import LogVectorOutput

    period = positive(period, "AddLoggers(period)", "a publish period [s]")
    sinks = {}
    for name in names:
        port = getattr(loop, name)
        if port is None:
            continue
        sinks[name] = LogVectorOutput(port, builder, period)
        sinks[name].set_name(f"log_{name}")
    return sinks


def AddTorqueDisturbanceSource(builder: DiagramBuilder, disturbance, t_final: float):
    """A Drake ``TrajectorySource`` of the joint-torque disturbance [N m] (3 joints), named ``torque_disturbance``.

    Step and pulse are piecewise constant (zero-order hold, exact jumps); a sine
    starts at ``start_s`` and is piecewise linear through 256 samples a period
    (within 1e-4 of the sine, relative).

    Returns
    -------
    OutputPort
        Connect it to the loop's ``torque_disturbance`` input.

    Examples
    --------
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> import arm_drake as ad
    >>> builder = DiagramBuilder()
    >>> _ = builder.ExportOutput(ad.AddTorqueDisturbanceSource(builder, ad.Disturbance(joint=2, torque_Nm=0.5), 6.0), "d")
    >>> d = builder.Build()
    >>> ctx = d.CreateDefaultContext()
    >>> ctx.SetTime(1.0)
    >>> d.GetOutputPort("d").Eval(ctx).tolist()
    [0.0, 0.5, 0.0]
    """
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    d = disturbance
    check_disturbance_horizon(d, t_final)  # before any work: the run must see it start
    e = np.zeros((3, 1))
    e[d.joint - 1, 0] = d.torque_Nm
    t_end = max(t_final, d.start_s) + 1.0
    if d.shape in ("step", "pulse"):
        # knots where the value changes (a start at 0 has no zero segment before it)
        stop = d.start_s + d.duration_s if d.shape == "pulse" else None
        knots = ([0.0] if d.start_s > 0 else []) + [d.start_s] + ([stop] if stop is not None else [])
        values = ([0 * e] if d.start_s > 0 else []) + [e] + ([0 * e] if stop is not None else [])
        knots.append(max(t_end, knots[-1] + 1.0))
        values.append(values[-1])
        traj = PiecewisePolynomial.ZeroOrderHold(knots, np.hstack(values))
    else:
        # piecewise linear through 256 samples a period: within 1e-4 of the sine (relative)
        n = max(8, int(np.ceil((t_end - d.start_s) * d.frequency_hz * 256)))
        ts = np.linspace(d.start_s, t_end, n + 1)
        vals = e * np.sin(2 * np.pi * d.frequency_hz * (ts - d.start_s))[None, :]
        if d.start_s > 0:
            ts, vals = np.concatenate([[0.0], ts]), np.hstack([0 * e, vals])
        traj = PiecewisePolynomial.FirstOrderHold(ts, vals)
    source = builder.AddNamedSystem("torque_disturbance", TrajectorySource(traj))
    return source.get_output_port()


def AddWhiteNoiseSource(builder: DiagramBuilder, intensity, sample_period_s: float, name: str):
    """Gaussian white noise of ``intensity`` [unit^2 s] per channel, held for ``sample_period_s``.

    Drake's ``RandomSource`` (standard normal, one sample per period, named
    ``<name>_random_source``) scaled by sqrt(intensity / dt) (``<name>_scale``):
    a held sample of variance S / dt has the spectrum S of the white noise
    below ~1 / (2 dt).  Its samples come from the context's random state: set
    it with ``diagram.SetRandomContext(context, RandomGenerator(seed))``.

    Returns
    -------
    OutputPort
        The noise [unit].

    Examples
    --------
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> import arm_drake as ad
    >>> builder = DiagramBuilder()
    >>> _ = builder.ExportOutput(ad.AddWhiteNoiseSource(builder, [1e-4, 1e-4, 1e-4], 1e-3, "torque_noise"), "w")
    >>> d = builder.Build()
    >>> d.GetOutputPort("w").size(), d.HasSubsystemNamed("torque_noise_random_source")
    (3, True)
    """
    from pydrake.common import RandomDistribution
    from pydrake.systems.primitives import RandomSource

    intensity = array(intensity, (None,), f"AddWhiteNoiseSource({name}: intensity)", "intensities >= 0")
    if intensity.size == 0 or np.any(intensity < 0):
        raise ArgumentError(f"AddWhiteNoiseSource({name}: intensity): expected intensities >= 0, got "
                            f"{intensity.tolist()}")
    sample_period_s = positive(sample_period_s, f"AddWhiteNoiseSource({name}: sample_period_s)", "a period [s]")
    source = builder.AddNamedSystem(f"{name}_random_source",
                                    RandomSource(RandomDistribution.kGaussian, intensity.size, sample_period_s))
    scale = builder.AddNamedSystem(f"{name}_scale", MatrixGain(np.diag(np.sqrt(intensity / sample_period_s))))
    builder.Connect(source.get_output_port(), scale.get_input_port())
    return scale.get_output_port()


def MeasurementNoise(intensity, sample_period_s: float):
    """A measurement insert for :func:`AddClosedLoop`: y + white noise (``measurement_noise_sum``).

    Examples
    --------
    >>> import arm_drake as ad
    >>> noise = ad.Noise()
    >>> insert = ad.MeasurementNoise(noise.measurement_intensity, noise.sample_period_s)
    >>> callable(insert)  # pass it to AddClosedLoop(..., measurement_inserts=[insert])
    True
    """

    positive(sample_period_s, "MeasurementNoise(sample_period_s)", "a period [s]")

    def insert(builder: DiagramBuilder, port):
        noise = AddWhiteNoiseSource(builder, intensity, sample_period_s, "measurement_noise")
        add = builder.AddNamedSystem("measurement_noise_sum", Adder(2, len(intensity)))
        builder.Connect(port, add.get_input_port(0))
        builder.Connect(noise, add.get_input_port(1))
        return add.get_output_port()

    return insert
