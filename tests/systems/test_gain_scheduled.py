"""Gain scheduling: the report's design at every grid pose, interpolated at the measured pose."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.config import GainScheduled, PolePlacement
from arm_drake.model.linearize import EquilibriumLinearizer, linearize_drake, linearize_symbolic
from arm_drake.systems.kinds.gain_scheduled import MakeGainScheduledController, table_for, wrap


@pytest.fixture(scope="module")
def arm():
    return ad.default_scenario().arm


@pytest.fixture(scope="module")
def table(arm):
    return table_for(arm, GainScheduled(poses_per_joint=[9, 9, 9]))


def test_the_batch_linearizer_is_the_symbolic_derivation_at_random_poses(arm):
    lin = EquilibriumLinearizer(arm)
    rng = np.random.default_rng(4)
    for q in rng.uniform(-np.pi, np.pi, size=(4, 3)):
        u0, A, B = lin(q)
        ref = linearize_symbolic(arm, q, at="equilibrium")
        np.testing.assert_allclose(u0, ref.u0, atol=1e-9)
        np.testing.assert_allclose(A, ref.A, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(B, ref.B, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("node", [(2, 6, 4), (4, 4, 4), (7, 1, 3)])
def test_the_gains_at_a_scheduling_pose_are_the_design_at_that_pose(arm, table, node):
    p = table.pose(node)
    model = linearize_drake(arm, p, at="equilibrium")  # a plant of its own, the kind's own design
    sf = ad.controller_kind("pole_placement").design(model, PolePlacement())
    u0, K, G = table.at(p)
    np.testing.assert_allclose(u0, model.u0, atol=1e-9)
    np.testing.assert_allclose(K, sf.K, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(G, sf.G, rtol=1e-9, atol=1e-9)
    for turned, here in zip(table.at(p + 2 * np.pi), (u0, K, G)):  # one turn on: the same pose
        np.testing.assert_allclose(turned, here, atol=1e-9)


def test_between_poses_the_table_is_interpolated_linearly_along_each_joint(table):
    a, b = table.node((3, 5, 4)), table.node((3, 6, 4))
    mid = table.at(0.5 * (table.pose((3, 5, 4)) + table.pose((3, 6, 4))))
    for got, lo, hi in zip(mid, a, b):
        np.testing.assert_allclose(got, 0.5 * (lo + hi), atol=1e-12)


def test_the_controller_applies_the_report_law_of_the_pose_it_is_at(arm, table):
    q0 = np.array([-np.pi / 2, np.pi / 2, 0.0])
    spec = GainScheduled(poses_per_joint=[9, 9, 9])
    ctrl = MakeGainScheduledController(None, x0=np.concatenate([q0, np.zeros(3)]), arm=arm, spec=spec)
    ctx = ctrl.CreateDefaultContext()
    p = table.pose((5, 2, 6))
    x = np.concatenate([p, [0.3, -0.2, 0.1]])
    r = np.array([0.2, -0.1, 0.05]) + p - q0  # a reference near p, as the deviation from q0
    ctrl.GetInputPort("estimated_state").FixValue(ctx, x)
    ctrl.GetInputPort("reference").FixValue(ctx, r)
    u0, K, G = table.at(p)
    want = u0 + G @ (q0 + r - p) - K @ (x - np.concatenate([p, np.zeros(3)]))  # the report's law about p
    np.testing.assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want, atol=1e-9)


def test_the_torque_at_many_states_at_once_is_the_law_sample_by_sample(arm, table):
    # poses across several cells, on grid lines and one turn on (the wrap), each against the per-step law
    rng = np.random.default_rng(7)
    p = table.pose((5, 2, 6))
    q = np.vstack([p + rng.uniform(-0.5, 0.5, size=(60, 3)),
                   [table.pose((5, 2, 6)), table.pose((5, 3, 6)) + [0.0, 0.0, 0.1],  # on nodes and grid lines
                    p + 2 * np.pi, [np.pi, -np.pi, 0.0]]])
    error, qdot = rng.normal(size=(len(q), 3)) * 0.1, rng.normal(size=(len(q), 3))
    batch = table.torques(q, error, qdot)
    each = np.array([table.torque(*row) for row in zip(q, error, qdot)])
    assert batch.shape == (len(q), 3)
    np.testing.assert_allclose(batch, each, rtol=1e-13, atol=1e-12)
    assert np.abs(each).max() > 1.0  # torques of the size a run has, not zeros


def test_the_batched_cell_lookup_is_the_per_step_one_to_the_bit(table):
    # the batch and the integrator's per-step lookup take the same cells and fractions: the same doubles at
    # grid lines, at +-pi, a turn or many turns away, and at random angles
    from arm_drake.systems.kinds.gain_scheduled import _axis_cell, _axis_cells

    spacing, top = 2 * np.pi / (table.counts - 1), table.counts - 2
    grid = np.array([-np.pi + k * spacing[0] for k in range(9)])
    angles = np.concatenate([grid, grid + 2 * np.pi, grid - 6 * np.pi, [np.pi, -np.pi, 0.0, -0.0, 1e-300, 1e3],
                             np.random.default_rng(3).uniform(-20, 20, 300), np.nextafter(grid, np.inf)])
    q = np.repeat(angles[:, None], 3, axis=1)
    lower, frac = _axis_cells(q, spacing, top)
    for row, angle in enumerate(angles):
        for k in range(3):
            lk, fk = _axis_cell(float(angle), float(spacing[k]), int(top[k]))
            assert (int(lower[row, k]), float(frac[row, k])) == (lk, fk), (angle, k)


def test_a_scheduled_run_logs_the_torque_the_diagram_gives_at_every_sample():
    # the run's logged torque comes from the law at all logged states at once; the same run with the diagram
    # evaluated at each sample gives it to rounding, and the run itself is the same
    import dataclasses

    from arm_drake.experiments.closed_loops import build_for
    from arm_drake.experiments.simulate import run_step

    s = ad.load_scenario(text="design: {controller: !GainScheduled {poses_per_joint: [9, 9, 9]}}")
    cd = build_for(s, "sf", "nonlinear")
    assert cd.state_torque is not None and not cd.affine_u
    fast = run_step(cd, 2, amplitude=0.1, t_final=1.0)
    general = run_step(dataclasses.replace(cd, state_torque=None), 2, amplitude=0.1, t_final=1.0)
    assert np.array_equal(fast.x, general.x)
    np.testing.assert_allclose(fast.u, general.u, rtol=1e-13, atol=1e-12)
    assert np.ptp(general.u[1]) > 1.0  # the step moves the torque
    # on elastic joints the law reads the motors' side, not the links' state the run logs: evaluated per sample
    elastic = ad.load_scenario(text="design: {controller: !GainScheduled {poses_per_joint: [9, 9, 9]}}\n"
                                    "arm: {drivetrain: {joint_stiffness_Nm_per_rad: [2000, 2000, 2000]}}")
    cd = build_for(elastic, "sf", "nonlinear")
    run = run_step(cd, 2, amplitude=0.1, t_final=0.3)
    np.testing.assert_array_equal(run.u, run_step(dataclasses.replace(cd, state_torque=None), 2, amplitude=0.1,
                                                  t_final=0.3).u)
    assert not np.allclose(cd.state_torque(run.x, [0.0, 0.1, 0.0]), run.u, rtol=1e-6, atol=1e-6)
    # an observer in front (the law on an estimate) or a sampled controller: the diagram is evaluated
    assert build_for(s, "obc", "nonlinear").state_torque is None
    sampled = ad.load_scenario(text="design: {controller: !GainScheduled {poses_per_joint: [9, 9, 9]}}\n"
                                    "implementation: {sample_period_s: 0.001}")
    assert build_for(sampled, "sf", "nonlinear").state_torque is None


def test_only_the_poses_a_run_comes_near_are_designed(arm):
    t = table_for(arm, GainScheduled(poses_per_joint=[41, 41, 41]))
    t.at([0.1, 0.2, 0.3])
    assert t.designed == 8
    np.testing.assert_allclose(wrap([np.pi, -np.pi, 3 * np.pi + 0.5]), [-np.pi, -np.pi, -np.pi + 0.5])


@pytest.mark.parametrize(("text", "message"), [
    ("[2, 9, 9]", r"design\.controller\.poses_per_joint\[0\]: expected an integer >= 3 \(breakpoints over \[-pi, pi\]\), got 2"),
    ("[9, 9.5, 9]", r"design\.controller\.poses_per_joint\[1\]: expected a whole number, got float 9\.5"),
    ("[9, 9]", r"design\.controller\.poses_per_joint: expected a list of 3 integers \(one per joint\), got 2"),
    ("[100, 100, 100]", r"design\.controller\.poses_per_joint: expected at most 20000 poses in all, got 100 x 100 x 100"),
])
def test_bad_grids_are_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"design: {{controller: !GainScheduled {{poses_per_joint: {text}}}}}")


def test_on_the_default_large_motion_scheduling_removes_most_of_the_fixed_design_final_offset():
    s = ad.load_scenario(text="trajectory: {designs: [pole_placement, gain_scheduled]}")
    by = {d["kind"]: d["tracking"] for d in ad.run_experiment("tracking", s).payload["designs"]}
    assert max(by["gain_scheduled"]["final_error_rad"]) < 0.1 * max(by["pole_placement"]["final_error_rad"])
