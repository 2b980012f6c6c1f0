"""Conventions of the code base that a reviewer would otherwise check by hand (docs/architecture.md)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "arm_drake"

#: Positional beyond four because an executor maps them: ``evaluate_block(A, B, C, imag, alphas)``.
MAPPED = {("search/batched.py", "evaluate_block")}
#: Function-local imports of the package's own modules that keep a heavy library lazy.
LAZY = {("model/linearize.py", ".plant"), ("model/linearize.py", ".symbolic"), ("report/experiments.py", "."),
        ("report/reproduce.py", "..search"), ("report/reproduce.py", "."), ("report/robustness.py", ".plotting"),
        ("search/__init__.py", ".reference"), ("search/__init__.py", ".batched"),
        # each part's figures import Matplotlib (through plotting) when drawn
        *((f"report/parts/{m}.py", "..") for m in ("digital", "disturbance", "drivetrain", "limits", "margins", "noise",
                                                    "steps", "tracking", "workspace"))}


def _trees():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path.relative_to(PACKAGE).as_posix(), ast.parse(path.read_text(encoding="utf-8"))


def test_public_functions_take_parameters_beyond_the_fourth_by_keyword():
    offenders = []
    for rel, tree in _trees():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                names = [a.arg for a in node.args.posonlyargs + node.args.args if a.arg not in ("self", "cls")]
                if len(names) > 4 and (rel, node.name) not in MAPPED:
                    offenders.append(f"{rel}:{node.lineno} {node.name}")
    assert offenders == []


def test_dataclasses_of_more_than_four_fields_are_keyword_only():
    offenders = []
    for rel, tree in _trees():
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                fields = sum(isinstance(b, ast.AnnAssign) for b in node.body)
                for d in node.decorator_list:
                    text = ast.unparse(d)
                    if text.startswith("dataclass") and fields > 4 and "kw_only=True" not in text:
                        offenders.append(f"{rel}:{node.lineno} {node.name}")
    assert offenders == []


def test_the_package_imports_its_own_modules_at_the_top_unless_kept_lazy():
    offenders = []
    for rel, tree in _trees():
        if rel.startswith("cli/"):  # each command imports what it needs, so --help stays fast
            continue
        for fn in ast.walk(tree):
            if isinstance(fn, ast.FunctionDef):
                for node in ast.walk(fn):
                    if isinstance(node, ast.ImportFrom) and node.level > 0:
                        mod = "." * node.level + (node.module or "")
                        if (rel, mod) not in LAZY:
                            offenders.append(f"{rel}:{node.lineno} from {mod} import ...")
    assert offenders == []


def test_every_package_folder_is_installed():
    # setuptools installs only the packages pyproject.toml lists: a folder missing there works in an editable
    # install (the tests') and is absent from a plain `pip install .` (the README's reproduce command)
    import pytest

    tomllib = pytest.importorskip("tomllib", reason="tomllib is in the standard library from Python 3.11")
    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text(encoding="utf-8"))
                 ["tool"]["setuptools"]["packages"])
    folders = {".".join(("arm_drake", *p.parent.relative_to(PACKAGE).parts)) for p in PACKAGE.rglob("__init__.py")}
    assert folders <= listed, sorted(folders - listed)


def test_without_graphviz_and_chromium_their_tests_skip_with_the_reason_and_ci_makes_them_fail(tmp_path):
    # a machine without dot or a browser: the README's test command passes, those tests saying why they skip;
    # under CI's ARM_DRAKE_REQUIRE_* they fail instead (an empty PATH stands for the machine without them)
    import os
    import subprocess
    import sys

    tests = ["tests/systems/test_closed_loop.py::test_graphviz_export_renders_the_svg",
             "tests/report/test_html.py::test_the_browser_check_would_see_a_broken_figure"]
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARM_DRAKE_REQUIRE_")}
    env["PATH"] = str(tmp_path)
    root = PACKAGE.parent
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-rs", "-p", "no:cacheprovider", *tests], cwd=root,
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:]
    assert "2 skipped" in done.stdout
    assert "no graphviz 'dot' on the PATH (apt-get install graphviz)" in done.stdout
    assert "no chromium, chromium-browser or google-chrome on the PATH (apt-get install chromium)" in done.stdout
    env.update(ARM_DRAKE_REQUIRE_GRAPHVIZ="1", ARM_DRAKE_REQUIRE_BROWSER="1")
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider", *tests], cwd=root,
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 1 and "2 errors" in done.stdout, done.stdout[-2000:]  # the fixtures fail
    assert "ARM_DRAKE_REQUIRE_GRAPHVIZ=1 but no graphviz" in done.stdout


def test_the_command_line_is_one_small_module_a_command():
    # a command is its own module plus one line of arm_drake.cli.BUILTIN; none grows past 300 lines
    from arm_drake.cli import BUILTIN as COMMANDS

    sizes = {p.name: len(p.read_text(encoding="utf-8").splitlines()) for p in (PACKAGE / "cli").glob("*.py")}
    assert max(sizes.values()) <= 300, sizes
    assert len({c.name for c in COMMANDS}) == len(COMMANDS)
    assert {c.run.__module__ for c in COMMANDS} <= {f"arm_drake.cli.{p[:-3]}" for p in sizes}
