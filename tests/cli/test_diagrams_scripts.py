"""The scripts in diagrams/ run as a user runs them and write into --out."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[2] / "diagrams").glob("*.py"))


def test_four_scripts():
    assert {p.stem for p in SCRIPTS} == {"state_feedback_linear", "state_feedback_nonlinear",
                                         "observer_compensator_linear", "observer_compensator_nonlinear"}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_writes_outputs(script, tmp_path):
    r = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / f"{script.stem}.dot").is_file()
    assert (tmp_path / f"{script.stem}_steps.png").is_file()
