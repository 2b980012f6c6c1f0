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
    assert main(["robustness", "--samples", "2", "--scheduler", "tcp://127.0.0.1:9"]) == 2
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


# --- the resume store: sound blocks reused, damaged ones recomputed and named, one writer -------------------
def _store(job, folder):
    run_sweep(job, 8, block=4, executor=InlineExecutor(), out_dir=folder)
    return sorted((folder / "blocks").glob("*.npz"))


def _tamper(path):
    import io

    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["overshoot"] = arrays["overshoot"] * 0.5  # values that would look like a better design
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


@pytest.mark.parametrize("damage, why", [
    (lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "not a readable block"),
    (lambda p: p.write_bytes(b""), "not a readable block"),
    (lambda p: p.write_bytes(b"garbage" * 100), "not a readable block"),
    (lambda p: np.savez(p.open("wb"), k=np.arange(3)), "no checksum"),
    (_tamper, "its checksum does not match its contents"),
])
def test_a_damaged_block_is_recomputed_and_named(job, inline, tmp_path, caplog, damage, why):
    first, second = _store(job, tmp_path)
    damage(first)
    with caplog.at_level("WARNING", logger="arm_drake"):
        again = run_sweep(job, 8, block=4, executor=InlineExecutor(), out_dir=tmp_path)
    assert (again.computed, again.reused) == (4, 4)  # only the damaged block
    import re

    assert [bool(re.fullmatch(re.escape(f"{first}: {why}") + r"( \(.+\))?; computing its samples again",
                              r.getMessage())) for r in caplog.records] == [True]
    expected = {k: v[:8] for k, v in inline.arrays.items()}
    assert _equal(again.arrays, expected)  # the tampered values are not reused
    assert run_sweep(job, 8, block=4, executor=InlineExecutor(), out_dir=tmp_path).computed == 0  # repaired


def test_a_block_of_another_configuration_is_not_reused(job, tmp_path, caplog):
    import shutil

    other = make_job(load_scenario(text=SMALL.replace("block: 4", "block: 4, seed: 3")))
    _store(job, tmp_path / "a")
    _store(other, tmp_path / "b")
    a, b = sorted((tmp_path / "a" / "blocks").glob("*.npz"))[0], tmp_path / "b" / "blocks"
    shutil.copy(a, b / a.name)  # a block moved between folders: its checksum is sound, its configuration is not
    with caplog.at_level("WARNING", logger="arm_drake"):
        assert run_sweep(other, 8, block=4, executor=InlineExecutor(), out_dir=tmp_path / "b").computed == 4
    assert "computed for another configuration" in caplog.text


@pytest.mark.parametrize("make, match", [
    (lambda d: (d / "blocks").write_text("x"), r"--out: .*blocks is a file; expected a folder"),
    (lambda d: (d / "run.json").mkdir(), r"--out: .*run\.json is not a file"),
    (lambda d: (d / "run.json").write_text("{not json"), r"--out: .*run\.json is damaged"),
])
def test_a_store_in_the_wrong_shape_is_one_line(job, tmp_path, make, match):
    make(tmp_path)
    with pytest.raises(ConfigError, match=match):
        run_sweep(job, 8, block=4, executor=InlineExecutor(), out_dir=tmp_path)


@pytest.mark.slow
def test_a_second_run_on_the_folder_is_refused_at_the_start_and_stale_temporaries_are_cleaned(job, tmp_path):
    from arm_drake.fileio import writer_lock

    _store(job, tmp_path)
    stale = [tmp_path / "blocks" / ".block_0000000_0000004.npzab12.tmp", tmp_path / ".summary.x1y2.tmp"]
    stale[0].write_bytes(b"half a block")
    stale[1].mkdir()
    (stale[1] / ".arm_drake_output").write_text("a summary killed half way\n")
    (tmp_path / ".blocks.lock").write_text(f"{os.getppid()}\n")  # a live writer (the test runner's parent)
    with pytest.raises(ConfigError, match=r"--out: another run \(pid \d+\) is writing .*blocks; expected one"):
        run_sweep(job, 8, block=4, executor=InlineExecutor(), out_dir=tmp_path)
    (tmp_path / ".blocks.lock").unlink()
    with writer_lock(tmp_path / "blocks"):  # re-entrant in its process: the CLI holds it around the sweep
        sweep = run_sweep(job, 12, block=4, executor=InlineExecutor(), out_dir=tmp_path)
    assert (sweep.computed, sweep.reused) == (4, 8)
    from arm_drake.report.robustness import write_robustness

    write_robustness(sweep, summarize(sweep), tmp_path)
    assert not any(p.exists() for p in stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocks", "run.json", "summary"]


# --- workers that die, and stopping in time ------------------------------------------------------------------
def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


@pytest.mark.slow
def test_a_killed_pool_worker_ends_the_run_in_bounded_time_keeping_the_finished_blocks(tmp_path):
    out = tmp_path / "run"
    argv = _cli("--samples", "200", "--set", "robustness: {block: 2}", "--workers", "2", "--out", str(out),
                "--no-progress", "--json")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(list((out / "blocks").glob("*.npz"))) < 2:
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) == 2, workers
        os.kill(workers[0], signal.SIGKILL)  # what the out-of-memory killer does
        _, err = proc.communicate(timeout=30)  # it spun forever before
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 2
    assert err.strip() == (f"arm-drake: error: executor: a worker process died (killed, e.g. by the out-of-memory "
                           f"killer); the finished blocks are kept in {out / 'blocks'} and a rerun computes only "
                           "the rest")
    kept = sorted((out / "blocks").iterdir())
    assert len(kept) >= 2 and all(p.suffix == ".npz" and not p.name.startswith(".") for p in kept)
    assert not (out / "summary").exists() and not (out / ".blocks.lock").exists()


@pytest.mark.slow
def test_sigterm_stops_a_two_worker_sweep_and_its_workers(tmp_path):
    argv = _cli("--samples", "400", "--workers", "2", "--out", str(tmp_path / "run"), "--no-progress", "--json")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list((tmp_path / "run" / "blocks").glob("*.npz")):
            time.sleep(0.05)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGTERM)  # the parent alone, as `kill PID` or a supervisor sends it
        _, err = proc.communicate(timeout=300)  # a bound on a hang, not a measure
    finally:
        if proc.poll() is None:
            proc.kill()
    # the mechanism: the parent stops its pool at once and says so in one line (400 samples would take
    # minutes more: the run did not finish them); seconds are the benchmarks', never a test's
    assert proc.returncode == 143 and err.strip().endswith("terminated (SIGTERM); earlier outputs are unchanged")
    block = load_scenario().robustness.block
    assert len(list((tmp_path / "run" / "blocks").glob("*.npz"))) < -(-400 // block)  # not every block
    assert not any(os.path.exists(f"/proc/{pid}") for pid in workers)  # no worker left behind


@pytest.mark.slow
def test_a_silent_scheduler_and_a_malformed_address_fail_fast(tmp_path):
    import socket

    with socket.socket() as silent:  # accepts connections on loopback, never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen(8)
        port = silent.getsockname()[1]
        for address, pattern in ((f"tcp://127.0.0.1:{port}", "cannot reach a Dask scheduler at .* within 20 s"),
                                 ("nonsense://", ".nonsense://. is not a network address a Dask scheduler listens on")):
            done = subprocess.run(_cli("--scheduler", address, "--samples", "4"), capture_output=True, text=True,
                                  timeout=300)  # a bound on a hang, not a measure
            import re

            # the mechanism: the silent one is refused at its timeout by the standard library (the message
            # names it), the malformed one before any connection; not the seconds either takes here
            assert done.returncode == 2 and re.search("arm-drake: error: --scheduler: " + pattern, done.stderr)
            assert len(done.stderr.strip().splitlines()) == 1, done.stderr


@pytest.mark.slow
def test_a_scheduler_lost_mid_run_is_one_line_keeping_the_finished_blocks(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], **quiet)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                               "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"], **quiet)
    out = tmp_path / "run"
    # on a slow machine the scheduler takes longer to listen than the client's 5 s to connect: wait for it
    # (the lost-scheduler path is what is tested here, not the start-up race)
    ready = time.monotonic() + 120
    while time.monotonic() < ready:
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.2)
    try:
        proc = subprocess.Popen(_cli("--scheduler", address, "--samples", "400", "--set", "robustness: {block: 2}",
                                     "--out", str(out), "--no-progress", "--json"),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(list((out / "blocks").glob("*.npz"))) < 2 and proc.poll() is None:
            time.sleep(0.1)
        scheduler.kill()
        _, err = proc.communicate(timeout=60)
    finally:
        for p in (scheduler, worker):
            p.kill()
            p.wait()
    assert proc.returncode == 2
    import re

    # which of the two distributed raises first depends on where the client was when the scheduler died
    assert re.fullmatch(re.escape("arm-drake: error: executor: the Dask scheduler or the connection to it was lost ")
                        + r"\((FutureCancelledError|CommClosedError)\)"
                        + re.escape(f"; the finished blocks are kept in {out / 'blocks'} and a rerun computes only "
                                    "the rest"), err.strip()), err
    assert len(list((out / "blocks").glob("*.npz"))) >= 2


def test_a_correlation_with_a_constant_is_none_without_a_warning():
    import warnings

    # a horizon too short for any sample to settle: every spec ratio is the same (inf)
    job = make_job(load_scenario(text="robustness: {uncertainty: {link_masses: 0.3}, simulation: {t_final: 0.2}}"))
    sweep = run_sweep(job, 4, block=4, executor=InlineExecutor())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # scipy's ConstantInputWarning reached stderr before
        payload = summarize(sweep)
    entry = payload["designs"][0]
    assert entry["fraction_meeting_spec"] == 0.0
    assert set(entry["rank_correlation_with_spec_ratio"].values()) == {None}
    assert entry["most_influential_parameter"] is None


def test_one_sample_that_does_not_settle_is_not_settled_and_a_late_disturbance_is_one_line(capsys):
    """--sample K of a 1 s run wrote `inf` and its --json raised on it; a disturbance after the sweep's
    horizon raised on empty arrays."""
    from arm_drake.cli import main

    short = ["--set", "robustness: {simulation: {t_final: 1.0}}"]
    assert main(["robustness", "--sample", "0", "--json", *short]) == 0
    pairs = json.loads(capsys.readouterr().out)["designs"][0]["pairs"]
    unsettled = [p for p in pairs if not p["settled"]]
    assert unsettled and all(p["settling_time_s"] is None for p in unsettled)
    assert all(p["settled"] and p["settling_time_s"] > 0 for p in pairs if p not in unsettled)
    assert main(["robustness", "--sample", "0", *short]) == 0
    assert "not settled" in capsys.readouterr().out
    assert main(["robustness", "--samples", "2", "--set",
                 "robustness: {disturbance: true, simulation: {t_final: 0.4}}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "disturbance.start_s: expected a start before robustness.simulation.t_final" in err
