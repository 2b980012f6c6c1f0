"""The controller on a processor: sampled, delayed, with encoders (the digital experiment)."""

import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

import arm_drake as ad
from arm_drake.config.schema import Implementation
from arm_drake.experiments.digital import sampled_loop_matrix
from arm_drake.experiments.simulate import run_step
from arm_drake.experiments.suite import run_experiment

FAST = 2000.0


@pytest.fixture(scope="module")
def digital():
    s = ad.load_scenario(text=f"digital: {{sample_rates_hz: [5, 100, {FAST}], velocity_sources: [ideal, difference], "
                              "designs: [pole_placement], coarse_encoder_counts_per_rev: 1}")
    from arm_drake.experiments.parallel import default_executor

    with default_executor(2) as ex:  # its runs on two processes (the inline JSON: tested below)
        return json.loads(ad.to_json(run_experiment("digital", s, executor=ex).payload))


@pytest.fixture(scope="module")
def model():
    return ad.linear_model(ad.default_scenario(), "drake", "equilibrium")


def _zoh(A, B, T):
    # independent of scipy.signal.cont2discrete: the exponential of the block matrix [[A, B], [0, 0]] T
    n, m = B.shape
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * T)
    return E[:n, :n], E[:n, n:]


def test_the_json_keys(digital):
    assert {"sample_rates_hz", "model", "continuous", "runs", "slowest_rate_meeting_spec_hz", "update_cost"} <= set(
        digital)
    assert digital["sample_rates_hz"] == [5.0, 100.0, FAST] and {"A", "B", "C"} <= set(digital["model"])
    for r in digital["runs"]:
        assert {"design", "velocity_source", "sample_rate_hz", "delay_samples", "encoder_counts_per_rev", "K",
                "closed_loop_eigenvalues_z", "n_meeting_spec", "max_overshoot_pct", "max_settling_time_s"} <= set(r)
    assert set(digital["slowest_rate_meeting_spec_hz"]["pole_placement"]) == {"ideal", "difference"}
    assert digital["update_cost"]["observer"]["multiply_adds"] > digital["update_cost"]["ideal"]["multiply_adds"]


def test_ideal_sampling_has_the_eigenvalues_of_the_zoh_loop(digital, model):
    for r in digital["runs"]:
        if r["velocity_source"] != "ideal" or r["delay_samples"]:
            continue
        Ad, Bd = _zoh(model.A, model.B, 1.0 / r["sample_rate_hz"])
        want = np.linalg.eigvals(Ad - Bd @ np.asarray(r["K"]))
        got = np.array([complex(*z) for z in r["closed_loop_eigenvalues_z"]])
        np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(want), atol=1e-8)


def test_a_run_diverges_exactly_where_its_linear_sampled_loop_is_unstable(digital):
    linear = [r for r in digital["runs"] if r["closed_loop_eigenvalues_z"] is not None]
    assert any(r["diverged"] for r in linear) and not all(r["diverged"] for r in linear)
    for r in linear:
        assert r["diverged"] == (r["spectral_radius"] > 1.0), r
        if r["diverged"]:  # reported as such: no metric that would look like a result
            assert r["n_meeting_spec"] == 0 and r["max_overshoot_pct"] is None and r["max_settling_time_s"] is None
    assert digital["slowest_rate_meeting_spec_hz"]["pole_placement"] == {"ideal": 100.0, "difference": 100.0}


def test_at_the_fastest_rate_the_metrics_are_within_two_percent_of_the_continuous_loop(digital):
    cont = digital["continuous"]["pole_placement"]
    fast = next(r for r in digital["runs"] if r["velocity_source"] == "ideal" and r["sample_rate_hz"] == FAST)
    for key in ("max_overshoot_pct", "max_settling_time_s"):
        assert fast[key] == pytest.approx(cont[key], rel=0.02), key
    assert fast["n_meeting_spec"] == cont["n_meeting_spec"] == 9


def test_one_count_per_revolution_is_reported_as_not_meeting_the_spec(digital):
    coarse = next(r for r in digital["runs"] if r["encoder_counts_per_rev"] == 1)
    assert coarse["delay_samples"] == 1 and coarse["closed_loop_eigenvalues_z"] is None  # not a linear loop
    assert coarse["n_meeting_spec"] < 9  # 2 pi / 100 rad per count: coarser than the 0.05 rad step


@pytest.mark.parametrize("source, delay", [("ideal", 0), ("difference", 0), ("observer", 0), ("difference", 2),
                                           ("ideal", 1)])
def test_the_drake_loop_follows_the_linear_sampled_recursion(model, source, delay):
    """On the linear plant the sampled Drake diagram and the matrix of the sampled loop agree sample by
    sample: the wiring adds no hidden delay (Drake's DiscreteDerivative would) and the holds start at u0."""
    T = 0.01
    s = ad.default_scenario()
    sf = ad.design_controller(model, s.design).sf
    im = Implementation(sample_period_s=T, velocity_source=source, delay_samples=delay)
    poles = 5.0 * np.asarray(sf.estimate_poles(model.A, model.B))
    cd = ad.MakeClosedLoopDiagram(model, sf, plant="linear", implementation=im, observer_poles=poles)
    dx0 = np.array([0.02, -0.01, 0.015, 0.0, 0.0, 0.0])
    run = run_step(cd, 1, 0.0, 1.0, x_initial_offset=dx0, log_period=T)
    M = sampled_loop_matrix(model, sf.K, T=T, velocity_source=source, delay_samples=delay, observer_poles=poles)
    z = np.zeros(M.shape[0])
    z[:6] = dx0
    if source == "difference":
        z[6:9] = dx0[:3]  # at rest: the previous angles are the first ones
    elif source == "observer":
        z[6:12] = dx0  # the observer starts at the true state
    ys = []
    for _ in range(60):
        ys.append(z[:3].copy())
        z = M @ z
    k = np.round(run.t / T).astype(int)
    keep = (np.abs(run.t / T - k) < 1e-9) & (k < 60)
    np.testing.assert_allclose(run.y[:, keep].T, np.array(ys)[k[keep]], atol=1e-9)


@pytest.mark.parametrize("text, message", [
    ("implementation: {sample_period_s: -0.001}", "implementation.sample_period_s: expected a sample period [s] > 0"),
    ("implementation: {sample_period_s: 0}", "implementation.sample_period_s: expected a sample period [s] > 0"),
    ("implementation: {sample_period_s: 0.001, delay_samples: 7000}",
     "implementation.delay_samples: 7000 samples of 0.001 s are longer than the horizon"),
    ("implementation: {encoder_counts_per_rev: 0}", "implementation.encoder_counts_per_rev: expected a whole number "
                                                    "of counts >= 1, got 0"),
    ("digital: {sample_rates_hz: [-5]}", r"digital.sample_rates_hz\[0\]: expected a rate \[Hz\] > 0"),
    ("digital: {coarse_encoder_counts_per_rev: 0}", "digital.coarse_encoder_counts_per_rev: expected a whole number"),
    ("digital: {designs: [integral]}", r"digital.designs\[0\]: 'integral' has no sampled form"),
])
def test_bad_input_is_one_line_and_status_2(text, message):
    import re

    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "experiment", "digital", "--set", text],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert re.search(message.replace("[s]", r"\[s\]") if "[s]" in message else message, done.stderr), done.stderr


@pytest.mark.slow  # about 10 s: the commands end to end
def test_the_cli_writes_the_rate_figure(tmp_path):
    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "experiment", "digital", "--set",
                           "digital: {sample_rates_hz: [50, 200], velocity_sources: [difference], "
                           "designs: [pole_placement], coarse_rate_hz: 200}", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    files = {p.name for p in (tmp_path / "digital").iterdir()}
    assert {"results.json", "report.md", "digital_rates.png", "digital_rates.svg"} <= files


def test_discrete_gains_place_the_mapped_poles_and_match_scipys_discrete_lqr(model):
    from arm_drake.systems.kinds import sampled_design
    from arm_drake.experiments.suite import state_feedback_case

    s = ad.default_scenario()
    T = 0.02
    Ad, Bd = _zoh(model.A, model.B, T)
    pp = state_feedback_case(model, s, "pole_placement")
    d = sampled_design(model, pp.sf, T=T, gain="discrete", spec=pp.spec)
    want = np.exp(np.asarray(pp.sf.poles) * T)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Ad - Bd @ d.K)), np.sort_complex(want), atol=1e-8)
    C = np.asarray(model.C)
    np.testing.assert_allclose(C @ np.linalg.solve(np.eye(6) - Ad + Bd @ d.K, Bd @ d.G), np.eye(3), atol=1e-9)
    lq = state_feedback_case(model, s, "lqr")
    d = sampled_design(model, lq.sf, T=T, gain="discrete", spec=lq.spec)
    Q, R = np.diag(lq.spec.Q), np.diag(lq.spec.R)
    P = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    np.testing.assert_allclose(d.K, K, rtol=1e-7, atol=1e-9)
    assert sampled_design(model, pp.sf, T=T, gain="emulation") is pp.sf


@pytest.mark.slow
def test_two_processes_give_the_inline_sweep_exactly(digital):
    # the sampled runs go over the executor one run per unit: the module's fixture (two processes) is the
    # inline run's JSON, bit for bit (a diverged run's reason too)
    s = ad.load_scenario(text=f"digital: {{sample_rates_hz: [5, 100, {FAST}], velocity_sources: [ideal, difference], "
                              "designs: [pole_placement], coarse_encoder_counts_per_rev: 1}")
    inline = json.loads(ad.to_json(run_experiment("digital", s).payload))
    assert digital == inline
    assert any(r["diverged"] for r in inline["runs"]) and any(not r["diverged"] for r in inline["runs"])
