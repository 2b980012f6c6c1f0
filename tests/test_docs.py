"""The documentation runs: every ```python block of README.md and docs/*.md, in order per file, from an
empty folder, and every docstring example of the package."""

import doctest
import importlib
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import arm_drake

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)

#: The names a script lives on: each has a numpydoc Examples section that runs.
WITH_EXAMPLES = (
    "load_scenario", "linear_model", "design_controller", "observer_gain", "controller_kind", "controller_kinds",
    "register_controller_kind", "spec_for", "MakeControllerFor", "MakeStateFeedbackController",
    "MakeObserverBasedController", "MakeIntegralController", "MakeStateEstimator", "AddClosedLoop",
    "ExportClosedLoopPorts", "operating_point", "AddTorqueSaturation", "AddTorqueDisturbanceSource",
    "AddWhiteNoiseSource", "MeasurementNoise", "AddLoggers", "MakeClosedLoopDiagram", "MakeReportDiagram",
    "build_for", "simulate_steps", "run_step", "run_noise", "run_experiment", "make_job", "run_sweep", "summarize",
    "write_steps_csv", "write_diagram_outputs", "export_graphviz", "script_parser",
)


def _blocks(path: Path) -> list[str]:
    return BLOCK.findall(path.read_text(encoding="utf-8"))


def test_the_python_api_tutorial_exists_and_has_code():
    assert len(_blocks(ROOT / "docs" / "python-api.md")) >= 6


@pytest.mark.slow
@pytest.mark.parametrize("doc", [d for d in DOCS if _blocks(d)], ids=lambda p: p.name)
def test_every_python_block_runs_in_order_from_an_empty_folder(doc, tmp_path):
    # one process per file, as a user pasting the blocks in order into one session
    script = "\n\n".join(_blocks(doc))
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                       env=env)
    assert r.returncode == 0, f"{doc.name}:\n{r.stderr[-3000:]}"


def _modules():
    for info in pkgutil.walk_packages(arm_drake.__path__, "arm_drake."):
        yield info.name


@pytest.mark.parametrize("module", sorted(_modules()))
def test_docstring_examples_run(module, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(module)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(mod, module):
        if test.examples:
            runner.run(test)
    assert runner.failures == 0, f"{runner.failures} failing example(s) in {module} (run pytest -s to see them)"


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_the_scripting_api_has_examples(name):
    obj = getattr(arm_drake, name)
    doc = obj.__doc__ or ""
    assert "Examples\n    --------" in doc or "Examples\n--------" in doc, name
    assert ">>> " in doc, name


def test_every_test_the_reliability_table_names_exists():
    # a row's promise is only as good as the test it names: each `path::name` (a later `::name` in the same
    # cell means the same file) is a test function of that file
    table = (ROOT / "docs" / "reliability.md").read_text(encoding="utf-8")
    rows = [line for line in table.splitlines() if line.startswith("| ") and "tests/" in line]
    assert len(rows) > 40
    missing = []
    for row in rows:
        cell = row.rstrip(" |").rsplit(" | ", 1)[-1]
        current = None
        for ref in re.findall(r"`([^`]*::[A-Za-z0-9_]+)`", cell):
            path, _, name = ref.partition("::")
            current = ROOT / path if path else current
            if current is None or not current.is_file() or f"def {name}(" not in current.read_text(encoding="utf-8"):
                missing.append(ref)
    assert missing == []
