"""Noise and the Kalman filter on the loop: seeded, reproducible, and better than the report's observer."""

import numpy as np
import pytest

from arm_drake.config import load_scenario
from arm_drake.experiments.noise import MakeNoisyLoop, run_noise
from arm_drake.experiments.suite import state_feedback_case, with_observer
from arm_drake.model.linearize import linear_model


@pytest.fixture(scope="module")
def setup():
    s = load_scenario(text="simulation: {t_final: 3.0}")
    model = linear_model(s, "drake", "equilibrium")
    pp = state_feedback_case(model, s, "pole_placement")
    return s, model, pp


def _run(s, model, case, noise=None):
    noise = noise or s.noise
    cd = MakeNoisyLoop(model, case.sf, case.L, plant="nonlinear", arm=s.arm, noise=noise)
    return run_noise(cd, noise, s.simulation.t_final)


def test_kalman_estimates_better_than_the_report_observer_under_the_same_noise(setup):
    s, model, pp = setup
    luen = _run(s, model, with_observer(model, pp, "luenberger", s)).metrics()
    kal = _run(s, model, with_observer(model, pp, "kalman", s)).metrics()
    assert luen["seed"] == kal["seed"] == s.noise.seed
    assert kal["rms_estimation_error_total"] < 0.9 * luen["rms_estimation_error_total"], (kal, luen)
    # the noise reaches the loop: the estimate is not exact and the torque moves
    assert kal["rms_estimation_error_total"] > 1e-4 and min(kal["rms_torque_Nm"]) > 1e-3


def test_the_same_seed_gives_bit_identical_logs_and_another_seed_does_not(setup):
    import dataclasses

    s, model, pp = setup
    case = with_observer(model, pp, "kalman", s)
    a, b = _run(s, model, case), _run(s, model, case)
    for name in ("t", "dx", "x_hat", "du"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = _run(s, model, case, dataclasses.replace(s.noise, seed=s.noise.seed + 1))
    assert not np.array_equal(a.dx, c.dx)


def test_noise_samples_have_the_stated_intensity():
    """The held RandomSource samples have variance intensity / dt (the sqrt(S / dt) scaling)."""
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from arm_drake.systems.sources import AddWhiteNoiseSource

    dt, S = 1e-3, np.array([1e-9, 4e-9, 1e-8])
    builder = DiagramBuilder()
    port = AddWhiteNoiseSource(builder, S, dt, "test_noise")
    log = LogVectorOutput(port, builder, dt)
    diagram = builder.Build()
    sim = Simulator(diagram)
    diagram.SetRandomContext(sim.get_mutable_context(), RandomGenerator(7))
    sim.AdvanceTo(20.0)
    v = log.FindLog(sim.get_context()).data()
    assert np.allclose(v.var(axis=1), S / dt, rtol=0.05)
    assert np.all(np.abs(v.mean(axis=1)) < 4 * np.sqrt(S / dt / v.shape[1]))
