"""The Monte Carlo robustness sweep: reproducible samples, any executor, the Context path, resuming."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from arm_drake.config import load_scenario
from arm_drake.errors import ConfigError
from arm_drake.experiments.parallel import InlineExecutor, default_executor
from arm_drake.experiments.robustness import evaluate_sample, make_job, run_sweep, sample_arm, summarize

SMALL = "robustness: {uncertainty: {link_masses: 0.3, motor_masses: 0.3, rotor_inertias: 0.5}, block: 4}"


def _json_text(payload) -> str:
    from arm_drake.report.tables import to_json

    return to_json(payload)


def _equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f") for k in a)


@pytest.fixture(scope="module")
def job():
    return make_job(load_scenario(text=SMALL))


@pytest.fixture(scope="module")
def inline(job):
    return run_sweep(job, 16, block=4, executor=InlineExecutor())


@pytest.mark.slow
def test_sixteen_samples_are_identical_inline_on_two_processes_and_on_a_dask_cluster(job, inline, capsys):
    from distributed import Client, LocalCluster

    from arm_drake.cli import main

    with default_executor(2) as ex:
        two = run_sweep(job, 16, block=4, executor=ex)
    assert _equal(inline.arrays, two.arrays)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        dask = run_sweep(job, 16, block=4, executor=client.get_executor())
        # the command line on the same cluster, by its address
        assert main(["robustness", "--samples", "16", "--set", SMALL, "--scheduler", cluster.scheduler_address,
                     "--json", "--no-progress"]) == 0
        by_address = json.loads(capsys.readouterr().out)
    assert _equal(inline.arrays, dask.arrays)
    assert by_address == json.loads(_json_text(summarize(inline)))
    # and a different block size changes nothing: sample k depends on (seed, k) alone
    assert _equal(inline.arrays, run_sweep(job, 16, block=5, executor=InlineExecutor()).arrays)
    assert inline.arrays["k"].tolist() == list(range(16))


def test_zero_spread_reproduces_the_nominal_metrics_exactly():
    from arm_drake.experiments.closed_loops import build_for
    from arm_drake.experiments.metrics import PAIRS
    from arm_drake.experiments.simulate import simulate_all

    zero = ", ".join(f"{p}: 0" for p in ("link_masses", "motor_masses", "com_distances", "link_inertias",
                                          "rotor_inertias"))
    s = load_scenario(text=f"robustness: {{uncertainty: {{{zero}}}}}")
    rec = evaluate_sample(make_job(s), 7)
    sim = s.robustness.simulation
    nominal = simulate_all(build_for(s, "sf", "nonlinear"), sim.nonlinear_step, sim.t_final,
                           simulator_config=sim.simulator, log_period=sim.log_period,
                           divergence_bound=sim.divergence_bound)
    assert np.all(rec["factors"] == 1.0)
    for p, pair in enumerate(PAIRS):
        assert rec["overshoot"][0, p] == nominal.metrics[pair].overshoot_pct
        assert rec["settling"][0, p] == nominal.metrics[pair].settling_time_s


def test_a_large_mass_error_makes_the_fraction_meeting_the_spec_drop(inline):
    small = summarize(inline)["designs"][0]
    big = make_job(load_scenario(text="robustness: {uncertainty: {link_masses: 0.9, motor_masses: 0.9}}"))
    large = summarize(run_sweep(big, 16, block=8, executor=InlineExecutor()))["designs"][0]
    assert small["fraction_meeting_spec"] == 1.0
    assert large["fraction_meeting_spec"] < 0.95
    assert large["most_influential_parameter"].startswith(("link_masses", "motor_masses"))
    w = large["worst_sample"]
    assert w["spec_ratio"] > 1 and set(w["parameters"]) >= {"link_masses[1]", "gear_ratios[3]"}


def test_context_parameters_give_the_response_of_a_plant_rebuilt_from_the_perturbed_urdf(job):
    from arm_drake.model.plant import SetArmParameters
    from arm_drake.systems.diagrams import MakeClosedLoopDiagram
    from arm_drake.experiments.simulate import run_step

    arm, _, _ = sample_arm(job.arm, job.uncertainty, job.seed, 3)
    sf = job.designs[0][1]
    shared = MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=job.arm)  # the nominal URDF
    rebuilt = MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm)  # a URDF of the perturbed arm
    plant = shared.loop.plant

    def setup(root):
        SetArmParameters(plant, plant.GetMyMutableContextFromRoot(root), arm)

    for i in (1, 2, 3):
        a = run_step(shared, i, 0.05, 3.0, setup=setup)
        b = run_step(rebuilt, i, 0.05, 3.0)
        assert np.max(np.abs(a.y - b.y)) < 1e-9
    # and sample 3 is not the nominal arm: the comparison above could fail
    nominal = run_step(shared, 1, 0.05, 3.0)
    assert np.max(np.abs(nominal.y - run_step(rebuilt, 1, 0.05, 3.0).y)) > 1e-5


def test_rerun_of_one_sample_equals_the_sweeps(job, inline):
    for k in (0, 9):
        rec = evaluate_sample(job, k)
        for key in ("factors", "overshoot", "settling", "sse", "peak_u", "traces"):
            assert np.array_equal(rec[key], inline.arrays[key][k], equal_nan=True), key


def test_a_perturbed_length_rebuilds_and_says_so():
    s = load_scenario(text="robustness: {uncertainty: {link_lengths: 0.1}}")
    payload = summarize(run_sweep(make_job(s), 2, block=2, executor=InlineExecutor()))
    assert payload["n_rebuilt"] == 2
    assert payload["parameter_paths"]["link_lengths"] == "rebuild"
    assert payload["parameter_paths"]["link_masses"] == "context"


def test_truncation_to_physical_values_is_counted():
    s = load_scenario(text="robustness: {uncertainty: {link_masses: 3.0, distribution: normal}}")
    payload = summarize(run_sweep(make_job(s), 8, block=8, executor=InlineExecutor()))
    assert sum(v for k, v in payload["truncated"].items() if k.startswith("link_masses")) > 0
    for k in range(8):
        arm, factors, truncated = sample_arm(s.arm, s.robustness.uncertainty, 0, k)
        assert min(arm.link_masses) >= 0.05 * 0.5 - 1e-15
        assert np.all(factors[0][truncated[0]] == 0.05)


@pytest.mark.parametrize("text, match", [
    ("robustness: {uncertainty: {link_masses: -0.1}}", r"robustness\.uncertainty\.link_masses: expected a relative spread >= 0"),
    ("robustness: {samples: 0}", r"robustness\.samples: expected a number of samples > 0, got 0"),
    ("robustness: {designs: [pid]}", r"robustness\.designs\[0\]: expected one of pole_placement"),
    ("robustness: {uncertainty: {distribution: cauchy}}", r"robustness\.uncertainty\.distribution: expected one of"),
])
def test_bad_robustness_input(text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(text=text)


def test_a_folder_of_another_run_is_refused(job, tmp_path):
    run_sweep(job, 4, block=4, executor=InlineExecutor(), out_dir=tmp_path)
    other = make_job(load_scenario(text="robustness: {seed: 5}"))
    with pytest.raises(ConfigError, match=r"--out: .* holds a robustness run of another configuration"):
        run_sweep(other, 4, block=4, executor=InlineExecutor(), out_dir=tmp_path)


def _cli(*args):
    return [sys.executable, "-m", "arm_drake.cli", "robustness", *args]


@pytest.mark.slow
@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_sweep_resumes_without_recomputing(tmp_path, sig, status):
    out = tmp_path / "run"
    argv = _cli("--samples", "48", "--set", "robustness: {block: 2}", "--workers", "1", "--out", str(out),
                "--no-progress", "--json")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list((out / "blocks").glob("*.npz"))) < 3:
            time.sleep(0.1)
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == status, err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("arm-drake: ")
    finished = sorted(p.name for p in (out / "blocks").iterdir())
    assert 3 <= len(finished) < 24 and all(name.endswith(".npz") for name in finished)  # no partial files
    assert not (out / "summary").exists()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    assert payload["reused_samples"] == 2 * len(finished) and payload["computed_samples"] == 48 - 2 * len(finished)
    assert json.loads((out / "summary" / "results.json").read_text()) == payload


@pytest.mark.slow
def test_cli_sample_rerun_and_bad_options(tmp_path, capsys):
    from arm_drake.cli import main

    assert main(["robustness", "--samples", "4", "--workers", "1", "--no-progress", "--json", "--out",
                 str(tmp_path / "r")]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert {"fraction_meeting_spec", "distributions", "worst_sample", "rank_correlation_with_spec_ratio"} <= set(
        payload["designs"][0])
    k = payload["designs"][0]["worst_sample"]["k"]
    assert main(["robustness", "--sample", str(k), "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert one["parameters"] == payload["designs"][0]["worst_sample"]["parameters"]
    for name in ("pole_placement_histograms.png", "pole_placement_envelope.svg", "pole_placement_scatter.png",
                 "report.md"):
        assert (tmp_path / "r" / "summary" / name).is_file(), name
    assert main(["robustness", "--samples", "0"]) == 2
    assert "--samples: expected a number of samples > 0, got 0" in capsys.readouterr().err
    assert main(["robustness", "--set", "robustness: {uncertainty: {motor_masses: -1}}"]) == 2
    assert "robustness.uncertainty.motor_masses: expected a relative spread >= 0" in capsys.readouterr().err
    t0 = time.monotonic()
    assert main(["robustness", "--samples", "2", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert time.monotonic() - t0 < 10
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler: cannot reach a Dask scheduler at 'tcp://127.0.0.1:9'" in err


def test_the_disturbance_runs_on_every_sample_when_asked():
    s = load_scenario(text="robustness: {disturbance: true, designs: [pole_placement, integral]}")
    payload = summarize(run_sweep(make_job(s), 2, block=2, executor=InlineExecutor()))
    by = {d["name"]: d for d in payload["designs"]}
    plain, integral = (by[k]["disturbance"]["final_deviation_rad"] for k in ("pole_placement", "integral"))
    # a 1 N m step on joint 1: plain state feedback keeps an offset, integral action removes it (to 1 % of it
    # 3.5 s after the step, the sweep's horizon: the integrator poles at -2 .. -3 1/s are still decaying)
    assert plain["worst"] > 1e-3 and integral["worst"] < 1e-2 * plain["worst"]
