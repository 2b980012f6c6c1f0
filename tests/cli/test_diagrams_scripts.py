"""The scripts in diagrams/ run as a user runs them and write into --out."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[2] / "diagrams").glob("*.py"))


def test_the_scripts():
    assert {p.stem for p in SCRIPTS} == {"state_feedback_linear", "state_feedback_nonlinear",
                                         "observer_compensator_linear", "observer_compensator_nonlinear",
                                         "kalman_noisy_nonlinear"}


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_writes_outputs(script, tmp_path):
    r = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / f"{script.stem}.dot").is_file()
    figure = "estimation_error" if script.stem.startswith("kalman") else "steps"
    assert (tmp_path / f"{script.stem}_{figure}.png").is_file()


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_scripts_import_only_the_top_level_package(script):
    import ast

    modules = set()
    for node in ast.walk(ast.parse(script.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            modules |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            modules.add(node.module)
    assert "arm_drake" in modules
    assert all(m == "arm_drake" or m.split(".")[0] in {"pydrake", "matplotlib", "pathlib", "numpy"}
               for m in modules), modules


def test_scripts_do_not_repeat_each_other():
    # the argument parsing and error handling live in the API: no line of substance appears in every script
    common = None
    for script in SCRIPTS:
        lines = {ln.strip() for ln in script.read_text(encoding="utf-8").splitlines() if len(ln.strip()) > 30}
        common = lines if common is None else common & lines
    assert common <= {'print("wrote " + ", ".join(map(str, paths)))', "scenario = ad.scenario_of(args)"}, common
