import json
import signal
import subprocess
import sys

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.cli import main
from conftest import SMALL_SEARCH
from arm_drake.model import report_data

KEYS = {"A", "B", "C", "D", "q0", "v0", "u0", "f0", "eigenvalues", "controllability_rank",
        "observability_rank", "stability", "source", "at"}


@pytest.mark.parametrize("source", ["eq15", "symbolic-as-printed", "symbolic", "drake"])
def test_model_json(capsys, source):
    assert main(["model", "--source", source, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == KEYS
    assert out["source"] == source and out["at"] == "report"
    assert np.array(out["A"]).shape == (6, 6) and np.array(out["B"]).shape == (6, 3)
    assert len(out["eigenvalues"]) == 6 and all(len(e) == 2 for e in out["eigenvalues"])
    assert out["controllability_rank"] == 6 and out["observability_rank"] == 6
    assert out["stability"] == "marginally stable"
    if source == "eq15":
        assert np.array_equal(np.array(out["A"]), report_data.EQ15_A)


def test_model_equilibrium_json(capsys):
    assert main(["model", "--at", "equilibrium", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stability"] == "unstable" and max(abs(v) for v in out["f0"]) == 0.0


def test_model_text(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    for word in ("A (6x6)", "B (6x3)", "C (3x6)", "D (3x3)", "f0", "controllability rank", "marginally stable"):
        assert word in out


def test_model_versus(capsys):
    assert main(["model", "--source", "eq15", "--versus", "drake", "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "| A[5,1] | 1.04786 | 4.09604 |" in out


def test_bad_config_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "c.yaml"
    f.write_text("arm:\n  link_masses: [0.5, -1, 0.5]\n")
    assert main(["model", "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert "arm.link_masses[1]: expected a mass > 0 kg" in err
    assert "Traceback" not in err


def test_console_script_runs_outside_checkout(tmp_path):
    r = subprocess.run([sys.executable, "-m", "arm_drake.cli", "model", "--json"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["source"] == "drake"


@pytest.mark.slow
def test_reproduce_writes_report(reproduced):
    out = reproduced
    res = json.loads((out / "results.json").read_text())
    assert res["models"]["eq15"]["stability"] == "marginally stable"
    assert res["models"]["drake@equilibrium"]["stability"] == "unstable"
    text = (out / "report.md").read_text()
    assert "reproduces Eq15" in text


@pytest.fixture
def small_cfg(tmp_path):
    f = tmp_path / "small.yaml"
    f.write_text(SMALL_SEARCH)
    return str(f)


def test_search_json(small_cfg, tmp_path, capsys):
    assert main(["search", "--config", small_cfg, "--json", "--no-progress", "--csv", str(tmp_path / "t.csv")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"best_alpha", "poles", "K", "G", "count_meeting", "score", "on_boundary", "placement", "pairs"} <= set(out)
    assert len(out["poles"]) == 6 and np.array(out["K"]).shape == (3, 6) and np.array(out["G"]).shape == (3, 3)
    assert [(p["input"], p["output"]) for p in out["pairs"]] == [(i, j) for i in (1, 2, 3) for j in (1, 2, 3)]
    assert (tmp_path / "t.csv").is_file()


@pytest.mark.parametrize("diagram, plant", [("sf", "linear"), ("obc", "nonlinear")])
def test_simulate_json(small_cfg, tmp_path, capsys, diagram, plant):
    assert main(["simulate", "--config", small_cfg, "--diagram", diagram, "--plant", plant, "--json",
                 "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["pairs"]) == 9
    assert {"overshoot_pct", "settling_time_s", "rise_time_s", "peak", "steady_state_error", "peak_command_Nm_per_rad", "peak_applied_Nm_per_rad"} <= set(out["pairs"][0])
    name = out["diagram"]
    folder = tmp_path / name  # the run's own folder, written whole
    assert (folder / f"{name}.dot").is_file()
    assert out["at"] == ("equilibrium" if plant == "nonlinear" else "report")
    assert {f"{name}_steps.png", f"{name}_steps.svg", f"{name}_steps.csv"} <= {p.name for p in folder.iterdir()}
    assert {str(folder / f"{name}_steps.csv"), str(folder / f"{name}.dot")} <= set(out["files"])
    # the CSV holds the series the metrics were computed from: the settling times recomputed from it agree
    import csv

    from arm_drake.experiments.metrics import step_metrics

    rows = list(csv.DictReader((folder / f"{name}_steps.csv").open()))
    # the header names each column's unit and convention: y a deviation from q0, u absolute torques
    assert list(rows[0]) == ["step", "t_s", "y1_dev_rad", "y2_dev_rad", "y3_dev_rad", "u1_abs_Nm", "u2_abs_Nm",
                             "u3_abs_Nm", "u_applied1_abs_Nm", "u_applied2_abs_Nm", "u_applied3_abs_Nm"]
    assert [r["step"] for r in rows[:1]] == ["input1"] and {r["step"] for r in rows} == {"input1", "input2", "input3"}
    # at t = 0 the output is at q0: a deviation of 0
    assert [float(rows[0][f"y{j}_dev_rad"]) for j in (1, 2, 3)] == pytest.approx([0, 0, 0], abs=1e-12)
    amp = out["step_rad"]
    for p in out["pairs"]:
        mine = [r for r in rows if r["step"] == f"input{p['input']}"]
        t = np.array([float(r["t_s"]) for r in mine])
        y = np.array([float(r[f"y{p['output']}_dev_rad"]) for r in mine]) / amp
        m = step_metrics(t, y, target=1.0 if p["input"] == p["output"] else 0.0)
        assert m.settling_time_s == pytest.approx(p["settling_time_s"], abs=1e-9)


def test_compare_json(small_cfg, capsys):
    assert main(["compare", "--config", small_cfg, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["pairs"]) == 9 and "obc_report_code_settling_time_s" in out["pairs"][0]


def test_bad_search_section_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("search:\n  alpha1: [5, 3, 0.1]\n")
    assert main(["search", "--config", str(f), "--no-progress"]) == 2
    assert "search.alpha1: empty search range" in capsys.readouterr().err


def test_positive_pole_refused_from_cli(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("design:\n  alpha: [-1, 7.5, 7.3]\n")
    assert main(["simulate", "--config", str(f)]) == 2
    assert "design.alpha[0]: expected alpha > 0" in capsys.readouterr().err


@pytest.mark.slow
def test_reproduce_full_report(reproduced):
    out = reproduced
    res = json.loads((out / "results.json").read_text())
    assert {"models", "search_eq15", "search_drake", "fig2", "compare", "state_feedback_nonlinear",
            "observer_compensator_nonlinear", "search_eq15_decoupling", "compare_designs"} <= set(res)
    text = (out / "report.md").read_text()
    for heading in ("## 2. The alpha search", "## 3. Fig2", "## 4. Fig5", "## 5. Beyond the report",
                    "## 6. Beyond the report: decoupling", "## 7. Beyond the report: the designs compared",
                    "## 8. Figures"):
        assert heading in text
    # the decoupled search's best is the box's largest alphas (the criteria only say 'faster is better')
    assert tuple(res["search_eq15_decoupling"]["best_alpha"]) == (5.0, 7.5, 7.3)  # SMALL_SEARCH.s largest alphas
    assert [d["kind"] for d in res["compare_designs"]["designs"]] == list(ad.controller_kinds())
    for f in ("fig2_step_grid.png", "fig5_sf_vs_obc.svg", "search_landscape.png", "pole_map.png",
              "search_eq15.csv", "diagrams/state_feedback_nonlinear.dot", "designs_steps.png",
              "designs_limited_torques.png", "designs_estimation_error.png", "designs_disturbance.png"):
        assert (out / f).is_file(), f


def test_search_slow_and_fast_agree(small_cfg, capsys):
    assert main(["search", "--config", small_cfg, "--json", "--no-progress", "--slow"]) == 0
    slow = json.loads(capsys.readouterr().out)
    assert main(["search", "--config", small_cfg, "--json", "--no-progress", "--workers", "1"]) == 0
    fast = json.loads(capsys.readouterr().out)
    assert slow["best_alpha"] == fast["best_alpha"] and slow["count_meeting"] == fast["count_meeting"]
    for a, b in zip(slow["pairs"], fast["pairs"]):
        assert abs(a["settling_time_s"] - b["settling_time_s"]) < 1e-4
        assert abs(a["overshoot_pct"] - b["overshoot_pct"]) < 1e-4


def test_scenario_and_set_options(capsys):
    assert main(["model", "--source", "symbolic", "--scenario", "Moon", "--json"]) == 0
    moon = json.loads(capsys.readouterr().out)
    assert main(["model", "--source", "symbolic", "--set", "arm: {gravity: 1.62}", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == moon
    assert main(["model", "--scenario", "Mars"]) == 2
    assert "scenario: no scenario 'Mars'" in capsys.readouterr().err
    assert main(["model", "--set", "arm: {gravity: [1]}"]) == 2
    assert "arm.gravity: expected a number, got list" in capsys.readouterr().err
    assert main(["search", "--workers", "0"]) == 2
    assert "--workers: expected a number of worker processes >= 1" in capsys.readouterr().err


def _start_search(tmp_path, **popen):
    # a grid large enough to be still running when the signal comes
    csv = tmp_path / "table.csv"
    csv.write_text("previous result\n")
    cmd = [sys.executable, "-m", "arm_drake.cli", "search", "--no-progress", "--csv", str(csv),
           "--set", "search: {alpha1: [3, 5, 0.02], alpha2: [6, 8, 0.025], alpha3: [6, 8, 0.025]}"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)
    return proc, csv


@pytest.mark.parametrize("sig, status, group", [(signal.SIGTERM, 143, True), (signal.SIGINT, 130, True),
                                               (signal.SIGTERM, 143, False)],
                         ids=["SIGTERM to the group", "Ctrl-C", "SIGTERM to the process (timeout)"])
@pytest.mark.slow
def test_interrupted_search_keeps_the_previous_file_and_says_one_line(tmp_path, sig, status, group):
    import os
    import time

    # a terminal's default SIGINT, whatever the test runner inherited (a background
    # job of a non-interactive shell ignores SIGINT, and its children with it)
    proc, csv = _start_search(tmp_path, start_new_session=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(4.0)
    assert proc.poll() is None, proc.communicate()
    # to the whole process group, as a terminal's Ctrl-C does, or to the process alone, as `timeout` does
    (os.killpg if group else os.kill)(proc.pid, sig)
    try:
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:  # never leave a stray search behind a failing test
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == status, err
    lines = err.strip().splitlines()
    assert all(line.startswith("arm-drake: ") for line in lines), err  # notes and the one-line ending only
    assert "earlier outputs are unchanged" in lines[-1], err
    assert "Traceback" not in err
    assert csv.read_text() == "previous result\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]  # no hidden partial files


@pytest.mark.parametrize("argv, match", [
    (["search", "--csv", "{tmp}"], r"--csv: .* is a folder; expected a file name"),
    (["search", "--csv", "{tmp}/blocker/t.csv"], r"--csv: cannot create .*blocker is a file"),
    (["reproduce", "--out", "{tmp}/blocker"], r"--out: .*blocker is a file; expected a folder"),
    (["simulate", "--out", "{tmp}/blocker/x"], r"--out: cannot create .*blocker is a file"),
    (["model", "--markdown"], r"--markdown: formats the --versus table"),
    (["model", "--source", "drake", "--set",
      "arm: {com_distances: [0.25, 0.25, 0], link_inertias: [0.01, 0.01, 0], rotor_inertias: [5e-5, 5e-5, 0]}"],
     r"arm: the drake model cannot be linearized .*not positive-definite"),
    (["model", "--source", "symbolic", "--set", "arm: {link_lengths: [1e200, 0.5, 0.5], com_distances: [1, 0.25, 0.25]}"],
     r"arm: the symbolic model cannot be linearized at the report point \(overflow"),
    (["model", "--source", "drake", "--set", "arm: {gravity: 1e308}"], r"arm: the drake linear model .* is not finite"),
    (["compare", "--set", "design: {observer: {factor: -1}}"], r"design\.observer\.factor: expected a factor > 0"),
    (["compare", "--set", "design: {controller: {alpha: [-1, 7.5, 7.3], allow_unstable: true}}"],
     r"closed loop is unstable on its design model"),
    (["simulate", "--set", "simulation: {t_final: 1, log_period: 2}"], r"simulation\.log_period: expected a period <="),
    # numbers that would only look like results
    (["simulate", "--set", "simulation: {nonlinear_step: 1e-300}"],
     r"simulation\.nonlinear_step: expected a step >= 1e-06 rad .*got 1e-300"),
    (["simulate", "--plant", "nonlinear", "--set", "arm: {effort_limits: [9, 9, 1.2]}"],
     r"arm\.effort_limits\[2\]: 1\.2 N m is below the torque that holds the arm at its operating point, "
     r"\|g\(q0\)\| = 1\.22625 N m"),
    (["experiment", "torque-limits", "--set", "arm: {gravity: 0}"],
     r"arm\.gravity: the sizing rule sizes the motors for holding the arm against gravity, which is 0 m/s\^2"),
    # options that would do nothing where they are
    (["animate", "--experiment", "disturbance", "--amplitude", "5", "--out", "{tmp}/a"],
     r"--amplitude: sets the reference step; the disturbance animation holds the arm at rest"),
    (["animate", "--experiment", "disturbance", "--input", "3", "--out", "{tmp}/a"], r"--input: sets the reference step"),
    (["animate", "--experiment", "disturbance", "--duration", "0.2", "--out", "{tmp}/a"],
     r"--duration: ends before the disturbance starts \(disturbance\.start_s = 0\.5 s\)"),
    (["animate", "--amplitude", "nan", "--out", "{tmp}/a"], r"--amplitude: expected a finite number, got nan"),
    (["robustness", "--sample", "0", "--samples", "5"], r"--samples: a sweep's option; --sample K reruns one sample"),
    (["robustness", "--sample", "0", "--out", "{tmp}/r"], r"--out: a sweep's option"),
    (["robustness", "--scheduler", ""], r"--scheduler: expected a Dask scheduler address .*got an empty one"),
    (["model", "--set", "arm:{gravity:1.62}"], r"expected a mapping at the top level, got str \(YAML needs a space "
                                                r"after each colon"),
    (["model", "--set", "arm: {gravity:1.62}"], r"arm\.gravity:1\.62: unknown key; .*YAML needs a space"),
])
def test_bad_input_is_one_line_and_status_2_before_any_work(tmp_path, capsys, argv, match):
    import re

    (tmp_path / "blocker").write_text("a file where a folder should be\n")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(match, err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker"]


def test_public_api_resolves_lazily():
    # importing the package costs nothing; every advertised name loads on first use
    r = subprocess.run([sys.executable, "-c", "import sys, arm_drake; print(sorted(m for m in ('pydrake', 'control', "
                        "'sympy', 'scipy') if m in sys.modules))"], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"
    import arm_drake
    import arm_drake.config as config

    for module in (arm_drake, config):
        for name in module.__all__:
            assert getattr(module, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        arm_drake.nope


def test_experiment_disturbance_cli(tmp_path, capsys):
    assert main(["experiment", "disturbance", "--set", "disturbance: {shape: pulse}", "--json",
                 "--out", str(tmp_path / "exp")]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["experiment"] == "disturbance"
    folder = tmp_path / "exp" / "disturbance"
    assert json.loads((folder / "results.json").read_text()) == payload
    report = (folder / "report.md").read_text()
    assert "| pole_placement |" in report and "![disturbance_disturbance](disturbance_disturbance.png)" in report
    assert (folder / "disturbance_disturbance.png").stat().st_size > 1000
    assert main(["experiment", "disturbance", "--set", "disturbance: {joint: 0}"]) == 2
    assert "disturbance.joint: expected 1, 2 or 3" in capsys.readouterr().err
    assert main(["experiment", "disturbance", "--set", "disturbance: {joint: 4}"]) == 2
    assert "disturbance.joint: expected 1, 2 or 3 (a joint of the arm), got 4" in capsys.readouterr().err


@pytest.mark.slow
def test_experiment_compare_designs_cli(tmp_path, capsys):
    assert main(["experiment", "compare-designs", "--set", "simulation: {t_final: 3.0}", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in ad.controller_kinds():
        assert name in out
    # the terminal says what the report says it ran with (its lines wrapped to the width)
    assert "Torque limits: [36.7875, 14.715, 2.4525] N m, sizing rule" in " ".join(out.split())
    # the table and the lines above it fit 100 characters (COLUMNS unset; the tests run without it)
    assert max(len(line) for line in out.splitlines()) <= 100
    files = {p.name for p in (tmp_path / "compare-designs").iterdir()}
    # the report says what it ran with, from its own JSON
    report = (tmp_path / "compare-designs" / "report.md").read_text()
    for said in ("* Spec: overshoot <= 5 %", "* Disturbance: step of 1 N m on joint 1 from t = 0.5 s",
                 "* Noise: measurement intensity [1e-09, 1e-09, 1e-09] rad^2 s, torque intensity [0.0001, 0.0001, "
                 "0.0001] N^2 m^2 s, held 0.001 s, seed 1", "* Torque limits: [36.7875, 14.715, 2.4525] N m, sizing rule"):
        assert said in report, said
    for stem in ("steps", "limited_steps", "limited_torques", "disturbance", "estimation_error"):
        assert {f"compare-designs_{stem}.png", f"compare-designs_{stem}.svg"} <= files, stem


@pytest.mark.parametrize("text, match", [
    ("design: {observer: !Kalman {}}\nnoise: {measurement_intensity: [1e-9, 0, 1e-9]}",
     r"noise\.measurement_intensity\[1\]: expected an intensity > 0"),
    ("noise: {process_intensity: [-1, 0, 0]}", r"noise\.process_intensity\[0\]: expected an intensity >= 0, got -1"),
    ("arm: {effort_limits: [0, 5, 5]}", r"arm\.effort_limits\[0\]: expected a torque limit > 0 N m, got 0"),
    ("arm: {effort_limits: [5, -1, 5]}", r"arm\.effort_limits\[1\]: expected a torque limit > 0 N m, got -1"),
    ("design: {controller: !Lqr {Q: [1, 1, 1, -1, 1, 1]}}", r"design\.controller\.Q\[3\]: expected a weight >= 0"),
    ("design: {controller: !Lqr {R: [0.1, 0, 0.1]}}", r"design\.controller\.R\[1\]: expected a weight > 0"),
    ("design: {controller: !Integral {tracking_time_s: 0}}", r"design\.controller\.tracking_time_s: expected a time"),
])
def test_experiment_bad_input_one_line_status_2(text, match, capsys):
    import re

    assert main(["experiment", "lqr", "--set", text]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(match, err), err


def test_version_is_the_installed_distributions(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"arm-drake {version('arm_drake')}"


def _help_lines_without_text(text: str) -> list[str]:
    lines = text.splitlines()
    bare = []
    for k, line in enumerate(lines):
        if line.startswith("  -") and "  " not in line.strip():  # an option alone on its line ...
            following = lines[k + 1] if k + 1 < len(lines) else ""
            if not following.startswith(" " * 8) or following.lstrip().startswith("-"):  # ... and no help under it
                bare.append(line.strip())
    return bare


def test_every_option_of_every_command_has_help(capsys):
    commands = ["model", "search", "simulate", "compare", "reproduce", "experiment", "robustness", "animate",
                "scenarios"]
    for command in commands:
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert _help_lines_without_text(capsys.readouterr().out) == [], command
    # the check itself sees an option without help
    assert _help_lines_without_text("options:\n  --json\n  --out DIR  where\n") == ["--json"]


def test_scenarios_lists_each_with_its_description(capsys):
    from arm_drake.config import scenario_names

    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines] == scenario_names()
    assert all(len(ln.split(None, 1)) == 2 for ln in lines)  # a description on every line
    assert any(ln.startswith("Moon") and ln.endswith("The same arm on the Moon.") for ln in lines)


@pytest.mark.parametrize(("argv", "expected"), [
    (["experiment", "tracking", "--samples", "abc"], "invalid int value: 'abc'; expected a whole number"),
    (["experiment", "tracking", "--samples", "1.5"], "invalid int value: '1.5'; expected a whole number"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    ([], "the following arguments are required: command"),
])
def test_argparse_refusals_are_one_line_with_a_hint(argv, expected):
    r = subprocess.run([sys.executable, "-m", "arm_drake.cli", *argv], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert expected in r.stderr and r.stderr.rstrip().endswith("--help)")


@pytest.mark.slow
def test_a_killed_search_worker_is_one_line_and_keeps_the_previous_csv(tmp_path):
    import os
    import time

    csv = tmp_path / "search.csv"
    csv.write_text("the previous table\n")
    argv = [sys.executable, "-m", "arm_drake.cli", "search", "--workers", "2", "--allow-large", "--no-progress",
            "--csv", str(csv), "--set", "search: {alpha1: [1, 10, 0.02]}"]  # 198 891 combinations: some seconds
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline, workers = time.monotonic() + 120, []
        while time.monotonic() < deadline and len(workers) < 2:
            time.sleep(0.2)
            workers = [int(p) for p in subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                                      text=True).stdout.split()]
        time.sleep(1.0)
        os.kill(workers[0], signal.SIGKILL)  # what the out-of-memory killer does
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 2, err
    errors = [line for line in err.splitlines() if "error" in line or "Traceback" in line]
    assert errors == ["arm-drake: error: search: a worker process died (killed, e.g. by the out-of-memory killer) "
                      "before its block was done; nothing of the search is kept (--csv is unchanged); run it again"]
    assert all(line.startswith("arm-drake: ") for line in err.splitlines()), err  # no multiprocessing noise
    assert csv.read_text() == "the previous table\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["search.csv"]


@pytest.mark.slow
def test_sigint_ends_experiment_digital_in_one_line():
    import time

    argv = [sys.executable, "-m", "arm_drake.cli", "experiment", "digital", "--json"]
    # a terminal's default SIGINT, whatever the test runner inherited
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        time.sleep(12.0)  # inside the sampled runs
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)  # a bound on a hang, not a measure
    finally:
        if proc.poll() is None:
            proc.kill()
    # the mechanism: the stop is raised inside the sampled runs (the monitor checks it at every step) and
    # says so in one line; how many seconds it takes on this machine is not the test's to say
    assert proc.returncode == 130 and err.strip() == "arm-drake: interrupted; earlier outputs are unchanged", err


def _stderr_on_a_terminal(argv) -> str:
    """What ``arm-drake argv`` writes to stderr when stderr is a terminal (a pseudo-terminal of 100 columns)."""
    import os
    import pty

    import fcntl
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal's size: 100 columns
    try:
        done = subprocess.run([sys.executable, "-m", "arm_drake.cli", *argv], stdout=subprocess.PIPE, stderr=slave,
                              timeout=300)
        os.close(slave)
        err = b""
        while True:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the terminal's other end is closed: all read
                break
            if not chunk:
                break
            err += chunk
    finally:
        os.close(master)
    assert done.returncode == 0
    return err.decode(errors="replace")


@pytest.mark.parametrize("extra, shown", [([], True), (["--json"], False)], ids=["terminal", "json"])
def test_an_experiment_shows_its_progress_on_a_terminal_and_not_with_json(extra, shown):
    # stderr a terminal: a bar counting the designs; --json keeps stderr quiet too
    text = _stderr_on_a_terminal(["experiment", "decoupling", *extra])
    # tqdm draws "decoupling:   0%| | 0/2 [...design/s]" at once; later counts only after its refresh interval
    import re

    assert bool(re.search(r"decoupling: .*\d/2 .*design", text)) == shown, text
    if not shown:
        assert text.strip() == ""


@pytest.mark.parametrize("argv", [["robustness", "--samples", "2", "--workers", "1", "--json"],
                                  ["search", "--set", "search: {alpha1: [5, 5, 1], alpha2: [7, 7.5, 0.5], "
                                   "alpha3: [7, 7.5, 0.5]}", "--json"]], ids=["robustness", "search"])
def test_json_keeps_a_terminal_quiet(argv):
    # --json alone (without --no-progress) keeps stderr free of progress bars, as for the experiments
    assert _stderr_on_a_terminal(argv).strip() == ""


@pytest.mark.parametrize("command, source, at, plant", [
    (["model"], "drake", "report", None), (["search"], "eq15", "report", "linear"),
    (["compare"], "eq15", "report", "linear"), (["simulate"], "drake", "report", "linear"),
    (["simulate", "--plant", "nonlinear"], "drake", "equilibrium", "nonlinear")])
def test_every_command_records_its_model_source_point_and_plant(small_cfg, capsys, command, source, at, plant):
    # the defaults differ between commands (the help says why): each run says what it used
    assert main([*command, "--config", small_cfg, "--json"] + (["--no-progress"] if command == ["search"] else [])) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["source"], out["at"], out.get("plant")) == (source, at, plant)
    assert main([*command, "--config", small_cfg] + (["--no-progress"] if command == ["search"] else [])) == 0
    text = capsys.readouterr().out
    if plant is not None:
        assert text.splitlines()[0].startswith(f"model {source} at ") and text.splitlines()[0].endswith(f"; {plant} plant")


def test_robustness_records_the_model_its_designs_were_made_on(capsys):
    assert main(["robustness", "--samples", "2", "--workers", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"] == "nonlinear" and out["model"] == {"source": "drake", "at": "equilibrium"}


def test_tracking_counts_its_designs_on_a_terminal():
    import re

    text = _stderr_on_a_terminal(["experiment", "tracking", "--set",
                                  "trajectory: {designs: [pole_placement, computed_torque]}"])
    assert re.search(r"tracking: .*\d/2 .*design", text), text


def test_reproduce_refuses_a_worker_count_below_one_before_any_work(tmp_path, capsys):
    assert main(["reproduce", "--workers", "0", "--out", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "arm-drake: error: --workers: expected a number of worker processes >= 1, got 0"
    assert not (tmp_path / "rep").exists()


def test_the_printed_model_search_imports_no_drake():
    # its refusal of a loop section is light (experiments/sections.py), so the report's own search costs the
    # search alone (benchmarks/cli.py times the process against `import control`)
    code = ("import sys, io, contextlib\nfrom arm_drake.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['search', '--source', 'eq15', '--json', '--no-progress', '--workers', '1',\n"
            "                 '--set', 'search: {alpha1: [4.8, 5.0, 0.2], alpha2: [7.3, 7.5, 0.2], "
            "alpha3: [7.1, 7.3, 0.2]}']) == 0\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'pydrake', 'control', 'matplotlib', 'sympy'}))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]", r.stderr
