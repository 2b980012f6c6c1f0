"""Output destinations: checked before any work; nothing the package did not create is moved, hidden,
replaced or deleted; a symlinked folder is written through; a full disk is one line and the previous
outputs stay."""

import os
import subprocess
import sys

import pytest

from arm_drake.cli import main
from arm_drake.errors import OutputError
from arm_drake.fileio import MARKER, atomic_folder, write_text_atomic
from arm_drake.report.reproduce import reproduce


def _one_line(capsys, pattern):
    import re

    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert re.search(pattern, err), err


@pytest.fixture
def no_work(monkeypatch):
    """Any experiment run is a failure: the refusal must come before the work."""
    import arm_drake.experiments.suite as S

    def boom(*a, **k):
        raise AssertionError("the experiment ran before its destination was checked")

    monkeypatch.setattr(S, "run_experiment", boom)


def test_a_file_where_the_experiment_folder_goes_is_left_alone(tmp_path, capsys, no_work):
    (tmp_path / "lqr").write_text("my notes\n")
    assert main(["experiment", "lqr", "--out", str(tmp_path)]) == 2
    _one_line(capsys, r"--out: .*lqr is a file; expected a folder")
    assert (tmp_path / "lqr").read_text() == "my notes\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lqr"]  # nothing hidden beside it


def test_a_folder_of_the_users_files_is_never_replaced(tmp_path, capsys, no_work):
    mine = tmp_path / "lqr"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work\n")
    assert main(["experiment", "lqr", "--out", str(tmp_path)]) == 2
    _one_line(capsys, rf"--out: .*lqr holds files arm-drake did not write \(no {MARKER} in it\)")
    with pytest.raises(Exception, match="did not write"):
        reproduce(None, mine, progress=False, sections=("model",))
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lqr"]


def test_a_symlinked_folder_is_written_through_and_stays_a_link(tmp_path):
    real = tmp_path / "real"
    link = tmp_path / "link"
    reproduce(None, real, progress=False, sections=("model",))
    link.symlink_to(real, target_is_directory=True)
    before = (real / "results.json").read_text()
    reproduce(None, link, progress=False, sections=("model",), overrides="arm: {gravity: 9.0}")
    assert link.is_symlink() and os.readlink(link) == str(real)
    after = (real / "results.json").read_text()
    assert after != before and (link / "results.json").read_text() == after
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]


@pytest.mark.parametrize("make, pattern", [
    (lambda d: (d / "out").symlink_to(d / "gone"), r"--out: .*out is a symbolic link to .*gone, which does not exist"),
    (lambda d: (d / ".out.lock").mkdir(), r"--out: .*\.out\.lock is in the way \(arm-drake did not make it\)"),
    (lambda d: (d / ".out.previous").mkdir(), r"--out: .*\.out\.previous is in the way"),
])
def test_dangling_links_and_folders_in_the_way_are_one_line(tmp_path, capsys, make, pattern):
    make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["reproduce", "--quiet", "--out", str(tmp_path / "out")]) == 2
    _one_line(capsys, pattern)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_current_folder_is_never_swapped(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for out in (".", str(tmp_path), ".."):
        assert main(["reproduce", "--quiet", "--out", out]) == 2
        _one_line(capsys, r"--out: .* is the current folder or one of its parents")
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_keeps_the_previous_outputs_and_says_one_line(tmp_path, monkeypatch):
    import errno

    import arm_drake.fileio as F

    out = tmp_path / "rep"
    with atomic_folder(out) as work:
        write_text_atomic(work / "report.md", "the old report\n")
    real = F.os.fdopen
    calls = {"n": 0}

    def full(fd, *a, **k):
        calls["n"] += 1
        if calls["n"] == 2:  # the second file of the new run
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, *a, **k)

    monkeypatch.setattr(F.os, "fdopen", full)
    with pytest.raises(OutputError, match=r"--out: cannot write .*rep \(No space left on device\); .* earlier "
                                          r"outputs are unchanged"):
        with atomic_folder(out) as work:
            write_text_atomic(work / "a.md", "new\n")
            write_text_atomic(work / "report.md", "new\n")
    assert (out / "report.md").read_text() == "the old report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs (root only: CI runs as root and must have it; elsewhere the test skips, saying why)."""
    mount = tmp_path / "small"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a 64 KiB tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True,
                          text=True)
    assert done.returncode == 0, f"root but cannot mount a tmpfs: {done.stderr}"
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_a_64_kib_tmpfs_as_out_is_one_line_and_left_empty(small_disk):
    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "experiment", "lqr", "--out", str(small_disk)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    err = done.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "--out: cannot write" in err and "No space left on device" in err, err
    assert list(small_disk.iterdir()) == []  # no temporary folder, no lock left


def test_stdout_on_a_full_device_is_one_line():
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "model", "--json"], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip() == ("arm-drake: error: stdout: cannot write the output (No space left on device); "
                                   "expected room for it on the disk it is redirected to")


def test_an_invalid_mplbackend_is_one_line_before_any_work_and_a_gui_one_is_not_needed(tmp_path):
    env = {**os.environ, "MPLBACKEND": "nonsense"}
    for argv in (["experiment", "lqr", "--out", str(tmp_path / "a")], ["simulate", "--out", str(tmp_path / "b")],
                 ["reproduce", "--quiet", "--out", str(tmp_path / "c")]):
        done = subprocess.run([sys.executable, "-m", "arm_drake.cli", *argv], capture_output=True, text=True,
                              env=env, timeout=120)
        assert done.returncode == 2 and done.stderr.strip() == (
            "arm-drake: error: MPLBACKEND: 'nonsense' is not a Matplotlib backend; expected a valid one such as "
            "Agg, or MPLBACKEND unset (figures are written to files)"), done.stderr
    assert list(tmp_path.iterdir()) == []  # refused before any work
    # an interactive backend this machine may not even have: the figures are files, no GUI is touched
    env["MPLBACKEND"] = "tkagg"
    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "simulate", "--out", str(tmp_path / "d")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0 and done.stderr == "", done.stderr  # and no warning of any kind on stderr
    assert (tmp_path / "d" / "state_feedback_linear_steps.png").stat().st_size > 1000
