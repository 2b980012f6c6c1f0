"""The margins experiment: loop-at-a-time and multivariable disk margins, classical margins, S and T."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.margins import OMEGA, loop_controller, mu_upper_bound, plant_for
from arm_drake.experiments.suite import run_experiment, state_feedback_case, with_observer


@pytest.fixture(scope="module")
def margins():
    from arm_drake.experiments.parallel import default_executor

    with default_executor(2) as ex:  # its designs on two processes (the inline JSON: tested below)
        return run_experiment("margins", ad.default_scenario(), executor=ex).payload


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
    for kind in ad.controller_kinds():
        observed = ({f"{kind}+luenberger", f"{kind}+kalman", f"{kind}+disturbance_observer"}
                    if ad.controller_kind(kind).accepts_estimate else set())
        assert {n for n in names if n.partition("+")[0] == kind} == {kind} | observed
    disk = {"disk_margin", "disk_gain_margin_db", "disk_phase_margin_deg"}
    for d in margins["designs"]:
        loop = d["name"].partition("+")[2]
        assert d["loop"] == {"": "state_feedback", "disturbance_observer": "disturbance_observer"}.get(
            loop, "observer_based")
        assert ("L" in d) == (loop in ("luenberger", "kalman")) and "K" in d
        assert np.asarray(d["margins"]["loop_K"]).shape == (3, 6)
        for point in ("input", "output"):
            m = d["margins"][point]
            assert set(m) == {"loop_at_a_time", "multivariable", "peak_sensitivity", "peak_complementary_sensitivity"}
            assert disk <= set(m["multivariable"]) <= disk | {"disk_gain_margin_note"}
            for c in m["loop_at_a_time"]:
                keys = disk | {"channel", "gain_margin_db", "phase_margin_deg"}
                notes = {"disk_gain_margin_note", "gain_margin_note", "phase_margin_note"}
                assert keys <= set(c) <= keys | notes
                # a null margin says why; a number is a crossing, never rounding
                assert (c["gain_margin_db"] is None) == ("gain_margin_note" in c)
                assert c["gain_margin_db"] is None or abs(c["gain_margin_db"]) <= 100.0
                assert all(g is None or abs(g) <= 100.0 for g in c["disk_gain_margin_db"])
    assert {"A", "B", "C"} <= set(margins["model"])
    assert [c["kind"] for c in margins["observer_cost_at_input"]] == list(ad.controller_kinds())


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


def test_the_d_scaling_bound_on_badly_scaled_matrices_agrees_with_slycot_and_its_bounds():
    # rows and columns scaled over decades, as the loops' channels are (torques against angles): slycot's
    # value for three channels; for six, between the spectral radius (a lower bound of mu) and Osborne's bound
    import slycot

    from arm_drake.experiments.margins import osborne_scalings

    rng = np.random.default_rng(7)
    stack = []
    for trial in range(40):
        k = 3 if trial % 2 else 6
        M = rng.normal(size=(k, k)) + 1j * rng.normal(size=(k, k))
        M *= np.exp(2 * rng.normal(size=(k, 1))) / np.exp(2 * rng.normal(size=(1, k)))
        got = mu_upper_bound(M)
        osborne = mu_upper_bound(M, optimize=False)
        assert np.max(np.abs(np.linalg.eigvals(M))) <= got * (1 + 1e-9) and got <= osborne * (1 + 1e-12)
        if k == 3:
            want = slycot.ab13md(M, np.ones(3, dtype=np.int64), 2 * np.ones(3, dtype=np.int64))[0]
            assert got == pytest.approx(want, rel=1e-6)
        else:
            stack.append(M)
    # the stack's balancing is each matrix's own
    np.testing.assert_allclose(osborne_scalings(np.array(stack)), [osborne_scalings(M) for M in stack])


def _walk_numbers(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk_numbers(v, f"{path}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _walk_numbers(v, f"{path}[{i}]")
    elif isinstance(obj, float):
        yield path, obj


def test_no_finite_margin_above_100_db_is_reported(margins):
    seen = 0
    for path, value in _walk_numbers(margins["designs"]):
        if path.endswith("_db") or "_db[" in path:
            seen += 1
            assert abs(value) <= 100.0, path
    assert seen > 100
    # the channels that never cross are null, with the reason
    notes = [c for d in margins["designs"] for p in ("input", "output") for c in d["margins"][p]["loop_at_a_time"]
             if c["gain_margin_db"] is None]
    assert notes and all("gain may grow without bound" in c["gain_margin_note"] for c in notes)


AFFINE = [k for k in ad.controller_kinds() if ad.controller_kind(k).affine]


@pytest.mark.parametrize("kind", AFFINE)
def test_the_linearized_controller_of_an_affine_kind_is_its_design(margins, model, kind):
    d = next(x for x in margins["designs"] if x["name"] == kind)
    np.testing.assert_allclose(d["margins"]["loop_K"], d["K"], atol=1e-9)
    s = ad.default_scenario()
    case = _case(model, f"{kind}+kalman")
    Kn, measured, lin = ad.running_controller(model, case, arm=s.arm)
    hand, _ = loop_controller(model, case.sf, case.L)
    for w in (0.1, 3.0, 40.0):  # the same transfer function, whatever the state coordinates
        np.testing.assert_allclose(Kn(1j * w), hand(1j * w), atol=1e-9 * max(1.0, np.abs(hand(1j * w)).max()))


def test_gravity_compensations_margins_are_those_of_its_own_law(margins, model):
    """u = g(q) + G r - K (x - x0): linearized by hand, -K + [dg/dq, 0], dg/dq from the symbolic model."""
    from arm_drake.model import symbolic as S

    s = ad.default_scenario()
    case = _case(model, "gravity_compensated")
    dg = S.derive("corrected", "reflected").dg(model.q0, S.param_vector(s.arm))
    hand = case.sf.K - np.hstack([dg, np.zeros((3, 3))])
    d = next(x for x in margins["designs"] if x["name"] == "gravity_compensated")
    np.testing.assert_allclose(d["margins"]["loop_K"], hand, atol=1e-8 * np.abs(hand).max())
    assert np.abs(np.asarray(d["margins"]["loop_K"]) - case.sf.K).max() > 5.0  # not pole placement's K
    # its input margins: the loop -hand (sI - A)^-1 B, swept by numpy
    S_in = []
    for w in OMEGA:
        L = hand @ np.linalg.solve(1j * w * np.eye(6) - model.A, model.B)
        S_in.append(np.linalg.inv(np.eye(3) + L))
    S_in = np.array(S_in)
    direct = [1.0 / np.max(np.abs(S_in[:, j, j] - 0.5)) for j in range(3)]
    got = [c["disk_margin"] for c in d["margins"]["input"]["loop_at_a_time"]]
    np.testing.assert_allclose(got, direct, rtol=1e-6)
    # the loop it makes is the one it was designed for: eig(A0 - B K), gravity stiffness cancelled
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(model.A - model.B @ hand)),
                               np.sort_complex(case.sf.loop_poles(model.A, model.B)), atol=1e-6)


def test_on_the_linear_model_gravity_compensation_runs_its_linear_equivalent(model):
    s = ad.default_scenario()
    case = _case(model, "gravity_compensated")
    cd = ad.MakeClosedLoopDiagram(model, case.sf, plant="linear", arm=s.arm)
    run = ad.run_step(cd, 1, 1.0, 2.0, log_period=0.01)
    # a linear plant in closed loop with u = G r - K_eq x: its poles are the design's, A0 - B K
    from pydrake.systems.primitives import Linearize

    ctx = cd.diagram.CreateDefaultContext()
    cd.diagram.GetInputPort("reference").FixValue(ctx, np.zeros(3))
    cd.diagram.GetInputPort("torque_disturbance").FixValue(ctx, np.zeros(3))
    A = Linearize(cd.diagram, ctx, input_port_index=cd.diagram.GetInputPort("reference").get_index(),
                  output_port_index=cd.diagram.GetOutputPort("output").get_index()).A()
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(case.sf.loop_poles(model.A, model.B)), atol=1e-6)
    assert abs(run.y[0, -1] - 1.0) < 1e-3  # and G is the one of that loop: no offset


def test_the_margins_of_an_unstable_loop_are_refused(model):
    """They once came out as numbers (0.943): a disk margin of a loop that is already unstable measures
    nothing."""
    sf = _case(model, "pole_placement").sf
    Kn, measured = loop_controller(model, ad.StateFeedbackDesign(K=-sf.K, G=sf.G, poles=sf.poles))
    L = Kn * plant_for(model, measured)
    with pytest.raises(ad.DesignError, match=r"^margins: the closed loop is unstable \(pole .*Re >= 0\)"):
        ad.loop_margins(L, ["u1", "u2", "u3"])
    with pytest.raises(ad.DesignError, match=r"^margins: the closed loop is unstable"):
        ad.multivariable_disk_margin(L)


def test_each_loop_crossing_agrees_with_python_controls_on_its_spline(model):
    # the margins' crossings are found on the exact response; python-control finds the same ones on a spline
    # of the grid's response, to the spline's accuracy. The batched response is python-control's too.
    import control as ct

    from arm_drake.experiments.margins import channel_crossings, response

    K = ad.design_report_controller(model, [5.0, 7.5, 7.3]).sf.K
    Lsys = ct.ss(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((3, 0)), K) * plant_for(model, "state")  # at u
    k = Lsys.ninputs
    S = ct.feedback(ct.ss(np.zeros((0, 0)), np.zeros((0, k)), np.zeros((k, 0)), np.eye(k)), Lsys)
    Sw = response(S, OMEGA)
    np.testing.assert_allclose(Sw, np.asarray(ct.frequency_response(S, OMEGA).complex).reshape(k, k, -1),
                               rtol=1e-10, atol=1e-12)
    found = 0
    for j in range(k):
        gm, pm = channel_crossings(S, j, OMEGA)
        given = channel_crossings(S, j, OMEGA, Sw[j, j])  # the response the caller has: the same crossings
        assert np.array_equal(given[0], gm) and np.array_equal(given[1], pm)
        want_gm, want_pm, *_ = ct.stability_margins(ct.frd(1.0 / Sw[j, j] - 1.0, OMEGA), returnall=True)
        np.testing.assert_allclose(np.sort(gm), np.sort(np.atleast_1d(want_gm)), rtol=1e-3)
        np.testing.assert_allclose(np.sort(pm), np.sort(np.atleast_1d(want_pm)), atol=1e-3)
        found += gm.size + pm.size
    assert found > 0


@pytest.mark.slow
def test_two_processes_give_the_inline_margins_exactly(margins):
    import json

    inline = run_experiment("margins", ad.default_scenario()).payload
    assert json.loads(ad.to_json(margins)) == json.loads(ad.to_json(inline))


def test_a_six_channel_margin_is_the_d_scaled_value_not_osbornes_looser_bound(margins):
    # the coarse grid of a six-channel loop is Osborne's bound (it only locates the minima); the margin reported
    # is the D-scaled bound's own minimum: no deeper on a dense grid around it, and above Osborne's coarse value
    import control as ct

    from arm_drake.experiments import margins as M
    from arm_drake.experiments.suite import ExperimentContext

    s = ad.default_scenario()
    ctx = ExperimentContext(name="margins", scenario=s, plant_kind="nonlinear")
    Kn, measured, _ = M.running_controller(ctx.model, ctx.sf("decoupling"), plant="nonlinear", arm=s.arm)
    L = M.plant_for(ctx.model, measured) * Kn
    assert L.ninputs == 6
    reported = next(d for d in margins["designs"] if d["name"] == "decoupling")["margins"]["output"]
    reported = reported["multivariable"]["disk_margin"]
    coarse = np.logspace(-2, 4, M.COARSE_POINTS)
    osborne = M._structured_disk_margins(L, coarse, coarse=True)
    w0 = coarse[np.argmin(osborne)]
    dense = np.logspace(np.log10(w0) - 0.2, np.log10(w0) + 0.2, 200)
    k = 6
    S = ct.feedback(ct.ss(np.zeros((0, 0)), np.zeros((0, k)), np.zeros((k, 0)), np.eye(k)), L)
    Ms = np.moveaxis(M.response(S, dense), -1, 0) - 0.5 * np.eye(k)
    deepest = min(1.0 / mu_upper_bound(m) for m in Ms)
    assert osborne.min() < reported  # Osborne's coarse bound is looser there (it was reported before)
    assert reported <= deepest + 1e-6 and reported >= deepest - 1e-3


def test_the_batched_bound_agrees_with_slycot_and_python_controls_disk_margins(model):
    # every matrix of a stack at once: slycot's AB13MD to 1e-6 (or lower: a tighter valid bound) on random
    # badly scaled matrices, never above Osborne's; and python-control's disk_margins (slycot) on a whole
    # three-channel loop, frequency by frequency
    import control as ct
    import slycot

    from arm_drake.experiments import margins as M

    rng = np.random.default_rng(11)
    Ms = rng.normal(size=(200, 3, 3)) + 1j * rng.normal(size=(200, 3, 3))
    Ms *= np.exp(2 * rng.normal(size=(200, 3, 1))) / np.exp(2 * rng.normal(size=(200, 1, 3)))
    got = M.mu_upper_bounds(Ms)
    want = np.array([slycot.ab13md(m, np.ones(3, dtype=np.int64), 2 * np.ones(3, dtype=np.int64))[0] for m in Ms])
    assert np.all(got <= want * (1 + 1e-6)) and np.all(got >= want * (1 - 1e-6))
    osborne = np.array([mu_upper_bound(m, optimize=False) for m in Ms])
    assert np.all(got <= osborne * (1 + 1e-12))
    K = ad.design_report_controller(model, [5.0, 7.5, 7.3]).sf.K
    L = ct.ss(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((3, 0)), K) * plant_for(model, "state")
    w = np.logspace(-1, 2, 60)
    np.testing.assert_allclose(M._structured_disk_margins(L, w),
                               np.asarray(ct.disk_margins(L, w, skew=0.0, returnall=True)[0], dtype=float),
                               rtol=1e-6)


def test_the_disk_gain_and_phase_a_margin_guarantees_equal_python_controls():
    # python-control's disk_margins (skew 0) returns the disk margin with the gain [dB] and phase [deg] it
    # guarantees; a SISO loop's loop-at-a-time entry must give the same three numbers
    import control as ct

    from arm_drake.experiments.margins import loop_margins

    w = np.logspace(-2, 3, 2000)
    for L in (ct.tf([1.0], [1.0, 2.0, 1.0, 0.0]), ct.tf([25.0], [1.0, 3.0, 25.0]) * ct.tf([1.0, 1.0], [1.0, 0.0])):
        dm, dgm, dpm = ct.disk_margins(L, w, skew=0.0)
        entry = loop_margins(ct.ss(L), ["u"], w)["loop_at_a_time"][0]
        assert entry["disk_margin"] == pytest.approx(dm, rel=1e-9)
        assert entry["disk_gain_margin_db"][1] == pytest.approx(dgm, rel=1e-9)
        assert entry["disk_gain_margin_db"][0] == pytest.approx(-dgm, rel=1e-9)
        assert entry["disk_phase_margin_deg"] == pytest.approx(dpm, rel=1e-9)


@pytest.mark.parametrize("loop_point", ["input", "output"])
def test_the_pruned_minimum_is_the_minimum_over_every_frequency(loop_point):
    # only frequencies whose Osborne start can exceed the best bound so far are computed: the minimum over a
    # grid must be the full computation's, exactly (three channels at the input, six at the output)
    from arm_drake.experiments import margins as M
    from arm_drake.experiments.suite import ExperimentContext

    s = ad.default_scenario()
    ctx = ExperimentContext(name="margins", scenario=s, plant_kind="nonlinear")
    Kn, measured, _ = M.running_controller(ctx.model, ctx.sf("decoupling"), plant="nonlinear", arm=s.arm)
    P = M.plant_for(ctx.model, measured)
    L = Kn * P if loop_point == "input" else P * Kn
    for w in (np.logspace(-2, 4, 120), np.logspace(0.0, 1.5, 60)):
        full = M._structured_disk_margins(L, w)
        assert M._structured_disk_margin(L, w) == float(full.min())


def _random_system(rng, n, outputs, inputs):
    return (rng.standard_normal((n, n)) - 3.0 * np.eye(n), rng.standard_normal((n, inputs)),
            rng.standard_normal((outputs, n)), 0.3 * rng.standard_normal((outputs, inputs)))


@pytest.mark.parametrize("n1, n2", [(4, 3), (0, 5), (3, 0)])
def test_the_series_and_the_closed_loops_equal_python_controls(n1, n2):
    # the margins connect their loops without python-control (its import is a second per worker): the series
    # Kn * P and S = feedback(I, L), T = feedback(L, I) must be python-control's systems, compared by their
    # frequency responses and poles (a state-space form is only unique up to a change of coordinates)
    import control as ct

    from arm_drake.experiments import margins as M

    rng = np.random.default_rng(7 + n1 + n2)
    P, K = _random_system(rng, n1, 3, 2), _random_system(rng, n2, 2, 3)
    L = M._system(*K) * M._system(*P)
    want = ct.ss(*K) * ct.ss(*P)
    w = np.logspace(-2, 3, 40)
    np.testing.assert_allclose(M.response(L, w), M.response(want, w), rtol=1e-12, atol=1e-12)
    S, T = M._closed(L)
    eye = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.eye(2))
    for got, ref in ((S, ct.feedback(eye, want)), (T, ct.feedback(want, eye))):
        np.testing.assert_allclose(M.response(got, w), np.asarray(ref.frequency_response(w).complex).reshape(2, 2, -1),
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(np.sort_complex(got.poles()), np.sort_complex(ref.poles()), rtol=1e-9, atol=1e-9)


def test_a_loop_whose_feedthrough_makes_i_plus_d_singular_is_refused():
    from arm_drake.experiments import margins as M

    L = M._system(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), -np.eye(2))
    with pytest.raises(ad.DesignError, match=r"margins: I \+ D of the loop is singular"):
        M._closed(L)


@pytest.mark.slow
def test_the_margins_command_imports_neither_python_control_nor_matplotlib(tmp_path):
    # python-control imports matplotlib.pyplot at import time: a second of every worker's start, which the
    # margins no longer pay (the public functions still return python-control systems when called)
    import subprocess
    import sys

    code = ("import sys, arm_drake as ad\n"
            "from arm_drake.experiments.suite import run_experiment\n"
            "s = ad.default_scenario()\n"
            "run_experiment('margins', s, only=('pole_placement', 'pole_placement+kalman'))\n"
            "print(sorted(m for m in ('control', 'matplotlib') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_the_disturbance_observers_loop_equals_a_direct_sweep_of_S(margins, model):
    """Its compensator written from the matrices (u = -[K I] z, z' = (A_a - L C_a - B_a [K I]) z + L y) against
    the plant's angles: the loop-at-a-time disk margins at the plant input, from S by numpy."""
    s = ad.default_scenario()
    sf = state_feedback_case(model, s, "pole_placement").sf
    dob = ad.DisturbanceObserver()
    L = ad.disturbance_observer_gain(model.A, model.B, model.C, state_poles=5.0 * sf.loop_poles(model.A, model.B),
                                     disturbance_poles=dob.disturbance_poles())
    A_a = np.block([[model.A, model.B], [np.zeros((3, 9))]])
    B_a = np.vstack([model.B, np.zeros((3, 3))])
    C_a = np.hstack([model.C, np.zeros((3, 3))])
    F = np.hstack([sf.K, np.eye(3)])
    Ac = A_a - L @ C_a - B_a @ F
    S = []
    for w in OMEGA:
        z = 1j * w
        Kn = F @ np.linalg.solve(z * np.eye(9) - Ac, L)
        P = model.C @ np.linalg.solve(z * np.eye(6) - model.A, model.B)
        S.append(np.linalg.inv(np.eye(3) + Kn @ P))
    S = np.array(S)
    direct = [1.0 / np.max(np.abs(S[:, j, j] - 0.5)) for j in range(3)]
    d = next(x for x in margins["designs"] if x["name"] == "pole_placement+disturbance_observer")
    assert d["loop"] == "disturbance_observer"
    np.testing.assert_allclose([c["disk_margin"] for c in d["margins"]["input"]["loop_at_a_time"]], direct,
                               rtol=1e-9)
