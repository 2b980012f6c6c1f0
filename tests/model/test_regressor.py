"""The regressor from Drake's DecomposeLumpedParameters against Drake's inverse dynamics and the independent
symbolic derivation, and its base columns."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

import arm_drake as ad
from arm_drake.experiments.identification import base_of, true_base_parameters
from arm_drake.experiments.robustness import sample_arm
from arm_drake.model.plant import MakeArmPlant, arm_indexing
from arm_drake.model.regressor import arm_regressor
from arm_drake.model.symbolic import derive, param_vector


def _arms():
    s = ad.default_scenario()
    return [s.arm, sample_arm(s.arm, s.robustness.uncertainty, 7, 3)[0], s.arm.with_rotor_model("reflected")]


@pytest.mark.parametrize("k", range(3))
def test_the_regressor_times_the_parameters_is_drakes_inverse_dynamics_and_the_symbolic_models(k):
    arm = _arms()[k]
    reg = arm_regressor(arm)
    alpha = reg.parameters(arm)
    plant = MakeArmPlant(arm)
    ctx = plant.CreateDefaultContext()
    idx = arm_indexing(plant)
    V = idx.velocity_matrix()
    sym = derive("corrected", arm.rotor_model)
    p = param_vector(arm)
    rng = np.random.default_rng(k)
    X = rng.uniform(-3.0, 3.0, (3, 50, 3))
    W = reg.matrix(*X)  # (50, 3, P): all states at once
    for n in range(50):
        q, qd, qdd = X[:, n]
        plant.SetPositionsAndVelocities(ctx, idx.to_plant_state(np.concatenate([q, qd])))
        drake = V @ plant.CalcInverseDynamics(ctx, V.T @ qdd, MultibodyForces(plant)) \
            - V @ plant.CalcGravityGeneralizedForces(ctx)
        symbolic = sym.B(q, p) @ qdd + sym.C(q, qd, p) @ qd + sym.g(q, p)
        np.testing.assert_allclose(W[n] @ alpha, drake, atol=1e-9)
        np.testing.assert_allclose(W[n] @ alpha, symbolic, atol=1e-9)
        np.testing.assert_allclose(reg.matrix(q, qd, qdd), W[n], atol=1e-12)


def test_the_base_parameters_carry_the_dependent_ones_at_every_state():
    arm = _arms()[1]
    reg = arm_regressor(arm)
    base, K = base_of(arm)
    assert base.size == 11 and len(reg.names) == 13  # a planar 3R arm cannot tell two mass sums apart
    X = np.random.default_rng(99).uniform(-3.0, 3.0, (3, 40, 3))  # states the base was not chosen at
    W = reg.stacked(*X)
    dep = np.setdiff1d(np.arange(W.shape[1]), base)
    np.testing.assert_allclose(W[:, dep], W[:, base] @ K, atol=1e-9)
    np.testing.assert_allclose(W[:, base] @ true_base_parameters(arm), W @ reg.parameters(arm), atol=1e-9)
    # the geometry is the regressor's: another link length is another regressor
    longer = dataclasses.replace(arm, link_lengths=[0.6, 0.5, 0.5])
    assert arm_regressor(longer) is not reg
