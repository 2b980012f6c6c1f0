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


@pytest.mark.slow
def test_the_tutorial_runs_as_a_notebook(tmp_path):
    # jupytext reads the Markdown as a notebook (one code cell per block), nbclient runs it in a Jupyter kernel
    jupytext = pytest.importorskip("jupytext", reason="the notebook needs jupytext (the test extra installs it)")
    nbclient = pytest.importorskip("nbclient", reason="the notebook needs nbclient (the test extra installs it)")
    nb = jupytext.read(ROOT / "docs" / "python-api.md")
    assert sum(c.cell_type == "code" for c in nb.cells) == len(_blocks(ROOT / "docs" / "python-api.md"))
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                      if o.get("output_type") == "stream")
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert errors == []
    # the inverse kinematics' check prints the error itself, a number
    fk = re.search(r"FK\(IK\) error \[m\]: (\S+)", printed)
    assert fk and float(fk.group(1)) < 1e-9, printed[:2000]
    assert (tmp_path / "out" / "steps.csv").is_file()


def test_the_readme_is_one_page():
    # what the project answers, the quick start, the bottom line and a tour; the guide is the docs site
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 300


def test_the_docs_site_builds_strictly_with_the_api_reference(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs site needs mkdocs (the test extra installs it)")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text(encoding="utf-8")
    # the reference is generated from the docstrings: a parameter's description is there
    assert 'id="arm_drake.experiments.suite.run_experiment"' in api and "Keep only the designs of these names" in api


def test_every_docs_page_is_in_the_site_and_the_api_reference_names_every_export():
    import yaml

    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))["nav"]

    def pages(entries):
        for entry in entries:
            for value in entry.values():
                yield from (pages(value) if isinstance(value, list) else [value])

    assert sorted(pages(nav)) == sorted(p.name for p in (ROOT / "docs").glob("*.md"))
    api = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"^        - (\w+)$", api, re.M))
    assert listed == set(arm_drake.__all__)
    import inspect

    for name in arm_drake.__all__:  # each under the module that defines it
        value = inspect.unwrap(getattr(arm_drake, name))
        # ad.search is the search package itself once one of its modules is imported (it calls the function)
        module = value.__name__ if inspect.ismodule(value) else value.__module__
        section = api.split(f"::: {module}\n", 1)[1].split(":::", 1)[0]
        assert f"        - {name}\n" in section, (name, module)


def _paste_errors(block: str) -> list[str]:
    """What the plain Python REPL (``code.InteractiveConsole``, as ``python`` reads a paste line by line) refuses
    in ``block``: a dedent with no blank line after an indented block, a blank line inside one. Compiled only,
    nothing runs."""
    import code

    errors = []

    class Console(code.InteractiveConsole):
        def runcode(self, compiled):
            pass

        def showsyntaxerror(self, filename=None, **kwargs):
            errors.append(f"line {n}: {sys.exc_info()[1]!r}")

    console = Console()
    for n, line in enumerate(block.splitlines(), 1):
        console.push(line)
    console.push("")
    return errors


@pytest.mark.parametrize("doc", [d for d in DOCS if _blocks(d)], ids=lambda p: p.name)
def test_every_python_block_pastes_into_the_plain_python_repl(doc):
    # the tutorial says its blocks can be pasted one after the other: the classic REPL must accept each
    bad = {i + 1: e for i, b in enumerate(_blocks(doc)) if (e := _paste_errors(b))}
    assert bad == {}


def test_the_paste_check_would_see_a_dedent_without_a_blank_line():
    assert _paste_errors("for j in range(3):\n    x = j\ny = 1\n")
    assert _paste_errors("class A:\n    a = 1\n\n    b = 2\n")
    assert _paste_errors("for j in range(3):\n    x = j\n\ny = 1\n") == []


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
