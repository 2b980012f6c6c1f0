import os
import shutil
import signal
import subprocess

os.environ.setdefault("MPLBACKEND", "Agg")
# one OpenBLAS thread per test process, as in a pool's workers (arm_drake/experiments/parallel.py): pytest-xdist
# already runs a process on every core, and OpenBLAS's own threads would compete with them (the experiments'
# fast tests took 80 s against 63-67 s, measured side by side)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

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


def once_per_run(tmp_path_factory, name, make):
    """``make(folder)`` run once per test run into ``folder``, which is returned; the folder is read-only
    to the tests.

    Under pytest-xdist (``-n auto`` in pyproject.toml's addopts) every worker has its own session, so a
    session fixture would run once per worker: the first worker to take the lock makes the folder in the
    run's shared temporary root, the others wait for it and read it. Without xdist, or without POSIX file
    locks, each process makes its own, as a plain session fixture.
    """
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock to share the folder by
        fcntl = None
    if os.environ.get("PYTEST_XDIST_WORKER") is None or fcntl is None:
        folder = tmp_path_factory.mktemp(name)
        make(folder)
        return folder

    shared = tmp_path_factory.getbasetemp().parent  # the run's root, common to its workers
    folder, done = shared / name, shared / f"{name}.done"
    with open(shared / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, also if make() raises
        if not done.exists():
            if folder.exists():  # a worker that failed before: start clean
                shutil.rmtree(folder)
            folder.mkdir()
            make(folder)
            done.touch()
    return folder


@pytest.hookimpl(tryfirst=True)  # before -m "not slow" deselects by the markers
def pytest_collection_modifyitems(items):
    """A test that reads :func:`reproduced` (the whole reproduce) is ``slow``, whether or not it says so."""
    for item in items:
        if "reproduced" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory):
    """``arm-drake reproduce`` of the small configuration, run once per test run: its output folder."""
    from arm_drake.cli import main

    def make(root):
        cfg_file = root / "small.yaml"
        cfg_file.write_text(SMALL_SEARCH)
        assert main(["reproduce", "--config", str(cfg_file), "--out", str(root / "rep"), "--quiet"]) == 0

    return once_per_run(tmp_path_factory, "reproduce", make) / "rep"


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


DOT = shutil.which("dot")
REQUIRE_GRAPHVIZ = os.environ.get("ARM_DRAKE_REQUIRE_GRAPHVIZ") == "1"


@pytest.fixture
def graphviz():
    """Graphviz's ``dot`` (its path), or a skip with the reason (a failure where ARM_DRAKE_REQUIRE_GRAPHVIZ=1,
    as ``.ci/run`` sets)."""
    if DOT is None:
        reason = "no graphviz 'dot' on the PATH (apt-get install graphviz): the diagrams' SVG is not rendered"
        if REQUIRE_GRAPHVIZ:
            pytest.fail(f"ARM_DRAKE_REQUIRE_GRAPHVIZ=1 but {reason}")
        pytest.skip(reason)
    return DOT


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
REQUIRE_BROWSER = os.environ.get("ARM_DRAKE_REQUIRE_BROWSER") == "1"


class Chromium:
    """Headless Chromium at ``path``: :meth:`run` one invocation, :meth:`render` a page to a screenshot."""

    def __init__(self, path: str):
        self.path = path

    def run(self, profile, *args, window: str = "800,600", webgl: bool = False):
        """One headless Chromium run with its own profile folder (two runs never wait on one profile's lock).

        A page that draws with WebGL (``webgl``, the Meshcat animation) runs on ANGLE's SwiftShader, a software
        GPU: with ``--disable-gpu --use-gl=swiftshader`` instead, Chromium 156 hung before the screenshot of
        the Meshcat page in 5 of 12 runs (it had rendered; its virtual time never ran out), and with these
        flags it finished 10 of 10 in 4 s each. A page without WebGL (the report) runs without a GPU process:
        its 1200 x 9000 screenshot took 3 s that way and 22 s through SwiftShader. Should a run hang all the same,
        it is killed after 30 s and tried once more, in a fresh profile, so the browser's own hang is not read
        as the page's failure.
        """
        gpu = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"] if webgl else ["--disable-gpu"]
        argv = [self.path, "--headless=new", "--no-sandbox", *gpu, f"--window-size={window}",
                "--virtual-time-budget=4000", "--no-first-run", *args]
        for attempt in range(2):
            # its own process group: on a timeout the whole browser goes (a child left holding the pipes open
            # would keep the wait for its output going for ever)
            proc = subprocess.Popen(argv[:1] + [f"--user-data-dir={profile}.{attempt}"] + argv[1:],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                out, err = proc.communicate(timeout=30)
                return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                if attempt == 1:
                    raise

    def render(self, html_path, png_path, *, window: str = "800,600", webgl: bool = False):
        """Render the page to ``png_path`` (``webgl``: see :meth:`run`); returns its console lines."""
        done = self.run(png_path.with_suffix(".profile"), "--enable-logging=stderr", "--v=0",
                        f"--screenshot={png_path}", f"file://{html_path}", window=window, webgl=webgl)
        assert png_path.is_file(), done.stderr[-2000:]
        return [ln for ln in done.stderr.splitlines() if ":CONSOLE" in ln]


@pytest.fixture
def chromium():
    """Headless Chromium (:class:`Chromium`), or a skip with the reason (a failure where
    ARM_DRAKE_REQUIRE_BROWSER=1, as ``.ci/run`` sets)."""
    if CHROMIUM is None:
        reason = "no chromium, chromium-browser or google-chrome on the PATH (apt-get install chromium)"
        if REQUIRE_BROWSER:
            pytest.fail(f"ARM_DRAKE_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    return Chromium(CHROMIUM)
