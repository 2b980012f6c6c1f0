"""Every command's ``--out`` help says what it writes and where: each command is run, and the files it wrote
are exactly the paths its help names (``<name>`` stands for one name, ``*`` for any)."""

import fnmatch
import os
import re
import shutil
from pathlib import Path

import pytest

from arm_drake.cli import BUILTIN as COMMANDS, build_parser, main

SMALL = ["--set", "simulation: {t_final: 3.0}"]
#: A command, the arguments it runs with (DIR stands for the folder), what its --out help must name.
RUNS = {
    "simulate": ["simulate", "--out", "DIR"],
    "experiment": ["experiment", "lqr", "--out", "DIR", *SMALL],
    "robustness": ["robustness", "--out", "DIR", "--samples", "2", "--workers", "1", "--no-progress",
                   "--set", "robustness: {block: 1, designs: [pole_placement]}"],
    "animate": ["animate", "--out", "DIR", "--duration", "0.2"],
    "excite": ["excite", "--out", "DIR", "--set", "identification: {duration_s: 2.0, candidates: 2}"],
}


def _writes(name):
    command = next(c for c in COMMANDS if c.name == name)
    return command.writes


def test_the_help_of_out_is_the_declared_paths():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")  # noqa: SLF001 - argparse keeps subparsers here
    for command in COMMANDS:
        out = next((a for a in sub.choices[command.name]._actions if a.dest == "out"), None)  # noqa: SLF001
        assert (out is None) == (not command.writes), command.name
        for path in command.writes:
            assert path in " ".join(out.help.split()), (command.name, path, out.help)


def _written(folder: Path) -> list[str]:
    # not the hidden marker (.arm_drake_output) that makes a folder the command's own, to replace on a rerun
    return sorted("DIR/" + p.relative_to(folder).as_posix() for p in folder.rglob("*")
                  if p.is_file() and not p.name.startswith("."))


def _pattern(path: str):
    """``DIR/<diagram>/<diagram>.svg (with graphviz)`` as a regular expression of the path alone."""
    return re.compile(fnmatch.translate(re.sub(r"<[^>]+>", "*", path.split(" (")[0])))


def _check(name, folder):
    files, declared = _written(folder), _writes(name)
    patterns = [_pattern(p) for p in declared]
    unnamed = [f for f in files if not any(p.match(f) for p in patterns)]
    assert unnamed == [], f"{name} wrote files its help does not name: {unnamed}"
    # graphviz's own files where dot is installed (CI installs it)
    optional = {p for p in declared if "graphviz" in p} if shutil.which("dot") is None else set()
    unwritten = [d for d, p in zip(declared, patterns) if d not in optional and not any(p.match(f) for f in files)]
    assert unwritten == [], f"{name}'s help names paths it did not write: {unwritten}"


@pytest.mark.parametrize("name", sorted(RUNS))
def test_each_command_writes_what_its_help_says(tmp_path, capsys, name):
    folder = tmp_path / "out"
    args = [str(folder) if a == "DIR" else a for a in RUNS[name]]
    os.environ.setdefault("MPLBACKEND", "Agg")
    assert main(args) == 0, capsys.readouterr().err
    _check(name, folder)


def test_reproduce_writes_what_its_help_says(reproduced):
    _check("reproduce", Path(reproduced))
