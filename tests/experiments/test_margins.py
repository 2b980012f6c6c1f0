"""The margins experiment: loop-at-a-time and multivariable disk margins, classical margins, S and T."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.margins import OMEGA, loop_controller, mu_upper_bound, plant_for
from arm_drake.experiments.suite import run_experiment, state_feedback_case, with_observer


@pytest.fixture(scope="module")
def margins():
    return run_experiment("margins", ad.default_scenario()).payload


@pytest.fixture(scope="module")
def model():
    return ad.linear_model(ad.default_scenario(), "drake", "equilibrium")


def _case(model, name):
    s = ad.default_scenario()
    kind, _, observer = name.partition("+")
    case = state_feedback_case(model, s, kind)
    return with_observer(model, case, observer, s) if observer else case


def _sensitivity(model, case, point):
    """S(jw) on OMEGA from the matrices alone (numpy), for the state-feedback and observer-based loops."""
    A, B, C, K = model.A, model.B, model.C, case.sf.K
    n = A.shape[0]
    out = []
    for w in OMEGA:
        s = 1j * w
        if case.L is None and case.sf.Ki is None:  # u = -K x
            P = np.linalg.solve(s * np.eye(n) - A, B)
            Kn = K
        else:
            Kn_sys, measured = loop_controller(model, case.sf, case.L)
            Kn = Kn_sys(s)
            P = np.linalg.solve(s * np.eye(n) - A, B) if measured == "state" else C @ np.linalg.solve(
                s * np.eye(n) - A, B)
        L = Kn @ P if point == "input" else P @ Kn
        out.append(np.linalg.inv(np.eye(L.shape[0]) + L))
    return np.array(out)


def test_the_json_has_every_design_and_loop_with_its_keys(margins):
    names = [d["name"] for d in margins["designs"]]
    for kind in ("pole_placement", "lqr", "decoupling", "integral"):
        assert {kind, f"{kind}+luenberger", f"{kind}+kalman"} <= set(names)
    for d in margins["designs"]:
        assert d["loop"] == ("observer_based" if "+" in d["name"] else "state_feedback")
        assert ("L" in d) == ("+" in d["name"]) and "K" in d
        for point in ("input", "output"):
            m = d["margins"][point]
            assert set(m) == {"loop_at_a_time", "multivariable", "peak_sensitivity", "peak_complementary_sensitivity"}
            assert set(m["multivariable"]) == {"disk_margin", "disk_gain_margin_db", "disk_phase_margin_deg"}
            for c in m["loop_at_a_time"]:
                assert set(c) == {"channel", "disk_margin", "disk_gain_margin_db", "disk_phase_margin_deg",
                                  "gain_margin_db", "phase_margin_deg"}
    assert {"A", "B", "C"} <= set(margins["model"])
    assert [c["kind"] for c in margins["observer_cost_at_input"]] == ["pole_placement", "lqr", "decoupling",
                                                                     "integral", "computed_torque",
                                                                     "gravity_compensated", "gain_scheduled",
                                                                     "time_varying_lqr"]


@pytest.mark.parametrize("name", ["pole_placement", "lqr+kalman", "integral", "decoupling+luenberger"])
def test_loop_at_a_time_disk_margins_equal_a_direct_sweep_of_S(margins, model, name):
    case = _case(model, name)
    d = next(x for x in margins["designs"] if x["name"] == name)
    for point in ("input", "output"):
        S = _sensitivity(model, case, point)
        direct = [1.0 / np.max(np.abs(S[:, j, j] - 0.5)) for j in range(S.shape[1])]
        got = [c["disk_margin"] for c in d["margins"][point]["loop_at_a_time"]]
        np.testing.assert_allclose(got, direct, rtol=1e-9)
        unstructured = 1.0 / max(np.linalg.norm(Sw - 0.5 * np.eye(Sw.shape[0]), 2) for Sw in S)
        mv = d["margins"][point]["multivariable"]["disk_margin"]
        # between the unstructured bound (any full perturbation) and the weakest single channel; the
        # multivariable value is minimised over a refined grid, so it may sit a hair below the grid's bound
        assert unstructured * (1 - 1e-2) <= mv <= min(got) * (1 + 1e-9), (point, unstructured, mv, min(got))
        assert d["margins"][point]["peak_sensitivity"] == pytest.approx(max(np.linalg.norm(Sw, 2) for Sw in S))


def test_the_multivariable_value_lies_between_its_bounds_for_every_design(margins):
    for d in margins["designs"]:
        for point in ("input", "output"):
            m = d["margins"][point]
            lat = min(c["disk_margin"] for c in m["loop_at_a_time"])
            # sigma_max(S - I/2) <= sigma_max(S) + 1/2: the unstructured bound is at least 1 / (peak |S| + 1/2)
            assert 1.0 / (m["peak_sensitivity"] + 0.5) * (1 - 1e-2) <= m["multivariable"]["disk_margin"] <= lat * (
                1 + 1e-9)


def test_lqr_keeps_its_guaranteed_margins_at_the_plant_input(margins, model):
    d = next(x for x in margins["designs"] if x["name"] == "lqr")
    from arm_drake.systems.kinds import spec_for

    R = spec_for("lqr", ad.default_scenario()).R
    assert len(set(R)) == 1  # R = rho I: the premise of the guarantee
    S = _sensitivity(model, _case(model, "lqr"), "input")
    # Kalman's return-difference inequality for R = rho I: sigma_max(S) <= 1 at every frequency
    assert max(np.linalg.norm(Sw, 2) for Sw in S) <= 1 + 1e-6
    assert d["margins"]["input"]["peak_sensitivity"] <= 1 + 1e-6
    for c in d["margins"]["input"]["loop_at_a_time"]:
        assert c["gain_margin_db"] is None or c["gain_margin_db"] <= -6.02  # gain in [1/2, inf) keeps it stable
        assert c["phase_margin_deg"] >= 60.0


def test_the_observer_based_controller_closes_the_loop_on_the_designed_poles(model):
    import control as ct

    from arm_drake.design.controller import closed_loop_poles

    for name in ("pole_placement+luenberger", "integral+kalman", "lqr"):
        case = _case(model, name)
        Kn, measured = loop_controller(model, case.sf, case.L)
        loop = ct.feedback(plant_for(model, measured) * Kn, np.eye(Kn.ninputs) if measured == "output" else
                           np.eye(6))
        got = np.sort_complex(loop.poles())
        want = np.sort_complex(closed_loop_poles(model, case.sf, case.L))
        np.testing.assert_allclose(got, want, atol=1e-6 * max(1.0, np.abs(want).max()))


def test_the_d_scaling_bound_agrees_with_slycot():
    import slycot

    rng = np.random.default_rng(3)
    for _ in range(10):
        M = rng.normal(size=(3, 3)) + 1j * rng.normal(size=(3, 3))
        want = slycot.ab13md(M, np.ones(3, dtype=np.int64), 2 * np.ones(3, dtype=np.int64))[0]
        assert mu_upper_bound(M) == pytest.approx(want, rel=1e-6)
    D = np.diag([1.0, 2.0, 3.0])
    assert mu_upper_bound(D) == pytest.approx(3.0)  # diagonal: the largest entry, whatever the scaling
