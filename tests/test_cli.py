import json
import subprocess
import sys

import numpy as np
import pytest

from arm_drake import report_data
from arm_drake.cli import main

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


def test_reproduce_writes_report(tmp_path):
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--quiet"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["models"]["eq15"]["stability"] == "marginally stable"
    assert res["models"]["drake@equilibrium"]["stability"] == "unstable"
    text = (out / "report.md").read_text()
    assert "reproduces Eq15" in text
