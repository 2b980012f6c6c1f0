import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest

from arm_drake.config import default_scenario as default_config


@pytest.fixture(scope="session")
def cfg():
    return default_config()


def rel_err(x, y):
    """Largest elementwise difference relative to the largest magnitude of y."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return float(np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-300))


def sig_round(x, digits):
    """Round to ``digits`` significant figures (as MATLAB's vpa(x, digits) prints)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    nz = x != 0
    mag = np.floor(np.log10(np.abs(x[nz])))
    out[nz] = np.round(x[nz] / 10**mag, digits - 1) * 10**mag
    return out


#: A small search box (8 combinations) and a shorter horizon: the whole reproduce in seconds.
SMALL_SEARCH = """
search:
  alpha1: [4.8, 5.0, 0.2]
  alpha2: [7.3, 7.5, 0.2]
  alpha3: [7.1, 7.3, 0.2]
simulation:
  t_final: 5.0
"""


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory):
    """``arm-drake reproduce`` of the small configuration, run once per test run: its output folder."""
    from arm_drake.cli import main

    root = tmp_path_factory.mktemp("reproduce")
    cfg_file = root / "small.yaml"
    cfg_file.write_text(SMALL_SEARCH)
    out = root / "rep"
    assert main(["reproduce", "--config", str(cfg_file), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="session")
def eq15_model():
    """The report's printed Eq15 as a LinearModel (shared by the design, search and systems tests)."""
    from arm_drake.model.linearize import eq15_model as make

    return make()


@pytest.fixture(scope="session")
def eq15_design(eq15_model):
    """The report's controller and observer at the printed best alpha, on Eq15."""
    from arm_drake.design.controller import design_report_controller
    from arm_drake.model import report_data

    return design_report_controller(eq15_model, report_data.EQ19_ALPHA)
