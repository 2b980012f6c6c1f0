"""Output destinations: checked before any work; nothing the package did not create is moved, hidden,
replaced or deleted; a symlinked folder is written through; a full disk is one line and the previous
outputs stay."""

import os
import shutil
import subprocess
import sys

import pytest

from arm_drake.cli import main
from arm_drake.errors import OutputError
from arm_drake.fileio import MARKER, atomic_folder, write_text_atomic
from arm_drake.report.reproduce import reproduce


#: What a run that exports a diagram says on a machine without graphviz (a note, not the error under test).
NO_DOT = "arm-drake: graphviz 'dot' not on PATH: wrote .dot only (apt-get install graphviz for .svg)"


def _one_line(capsys, pattern):
    import re

    err = "\n".join(line for line in capsys.readouterr().err.strip().splitlines() if line != NO_DOT)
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


@pytest.mark.slow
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


@pytest.mark.slow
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
    # and no warning of any kind on stderr (but graphviz's note, where dot is missing: the .dot alone is written)
    expected = "" if shutil.which("dot") else NO_DOT + "\n"
    assert done.returncode == 0 and done.stderr == expected, done.stderr
    assert (tmp_path / "d" / "state_feedback_linear" / "state_feedback_linear_steps.png").stat().st_size > 1000


# simulate --out and animate --out: the protection experiment --out has

@pytest.fixture
def no_simulation(monkeypatch):
    """A simulate or animate run that reaches its simulation is a failure: the refusal must come before."""
    import arm_drake.experiments.animation as A
    import arm_drake.experiments.simulate as S

    def boom(*a, **k):
        raise AssertionError("the run started before its destination was checked")

    monkeypatch.setattr(S, "simulate_steps", boom)
    monkeypatch.setattr(A, "record_animation", boom)


@pytest.mark.slow  # about 10 s: the commands end to end
def test_simulate_writes_one_folder_whole_and_replaces_only_its_own(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", "--out", str(out)]) == 0
    folder = out / "state_feedback_linear"
    names = sorted(p.name for p in folder.iterdir())
    assert MARKER in names and "state_feedback_linear_steps.csv" in names and "state_feedback_linear_steps.png" in names
    first = (folder / "state_feedback_linear_steps.csv").read_text()
    (out / "my_notes.txt").write_text("mine\n")  # beside the run's folder: never touched
    assert main(["simulate", "--out", str(out), "--set", "simulation: {nonlinear_step: 0.05, t_final: 4.0}"]) == 0
    assert (folder / "state_feedback_linear_steps.csv").read_text() != first  # the new run, whole
    assert (out / "my_notes.txt").read_text() == "mine\n"
    assert sorted(p.name for p in out.iterdir()) == ["my_notes.txt", "state_feedback_linear"]  # no .tmp, no lock


def test_simulate_never_replaces_a_users_folder_of_the_same_name(tmp_path, capsys, no_simulation):
    folder = tmp_path / "state_feedback_linear"
    folder.mkdir()
    (folder / "state_feedback_linear_steps.csv").write_text("my own data\n")
    assert main(["simulate", "--out", str(tmp_path)]) == 2
    _one_line(capsys, r"--out: .*state_feedback_linear holds files arm-drake did not write")
    assert (folder / "state_feedback_linear_steps.csv").read_text() == "my own data\n"


@pytest.mark.parametrize("command", [["simulate"], ["animate"]])
def test_an_out_that_names_a_file_is_refused_not_made_a_folder(tmp_path, capsys, no_simulation, command):
    assert main([*command, "--out", str(tmp_path / "x.csv")]) == 2
    _one_line(capsys, r"--out: .*x\.csv names a file \(\.csv\); expected a folder, which gets ")
    assert list(tmp_path.iterdir()) == []


def test_simulate_writes_through_a_symlinked_folder(tmp_path):
    real, link = tmp_path / "real", tmp_path / "link"
    real.mkdir()
    link.symlink_to(real, target_is_directory=True)
    assert main(["simulate", "--out", str(link)]) == 0
    assert link.is_symlink() and (real / "state_feedback_linear" / "state_feedback_linear_steps.csv").is_file()


def test_a_second_simulate_into_the_same_folder_is_refused_while_the_first_writes(tmp_path, capsys):
    from arm_drake.fileio import writer_lock

    out = tmp_path / "out"
    out.mkdir()
    # a live writer (this process, as another run would be) holds the destination's lock
    (out / ".state_feedback_linear.lock").write_text(f"{os.getppid()}\n")
    assert main(["simulate", "--out", str(out)]) == 2
    _one_line(capsys, r"--out: another run \(pid \d+\) is writing .*state_feedback_linear; expected one writer")
    assert sorted(p.name for p in out.iterdir()) == [".state_feedback_linear.lock"]
    (out / ".state_feedback_linear.lock").unlink()
    with writer_lock(out / "animation_step.html"):
        pass  # the same lock guards a page


@pytest.mark.slow
def test_a_full_disk_leaves_nothing_new_from_simulate(tmp_path, monkeypatch, capsys):
    import errno

    import arm_drake.fileio as F

    out = tmp_path / "out"
    assert main(["simulate", "--out", str(out)]) == 0
    before = (out / "state_feedback_linear" / "state_feedback_linear_steps.csv").read_text()
    real = F.os.fdopen
    calls = {"n": 0}

    def full(fd, *a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, *a, **k)

    monkeypatch.setattr(F.os, "fdopen", full)
    assert main(["simulate", "--out", str(out), "--set", "simulation: {t_final: 4.0}"]) == 2
    _one_line(capsys, r"--out: cannot write .*state_feedback_linear \(No space left on device\); .*earlier outputs "
                      r"are unchanged")
    assert (out / "state_feedback_linear" / "state_feedback_linear_steps.csv").read_text() == before
    assert sorted(p.name for p in out.iterdir()) == ["state_feedback_linear"]


@pytest.mark.slow
def test_sigterm_during_simulate_leaves_the_old_folder_and_a_rerun_leaves_no_tmp(tmp_path, capsys, monkeypatch):
    import arm_drake.report.tables as T
    from arm_drake.cli import Terminated

    out = tmp_path / "out"
    assert main(["simulate", "--out", str(out)]) == 0
    before = (out / "state_feedback_linear" / "state_feedback_linear_steps.csv").read_text()
    written = T.write_steps_csv

    def terminated(res, path):  # SIGTERM (the CLI's handler raises Terminated) after the figures, mid-CSV
        written(res, path)
        raise Terminated()

    monkeypatch.setattr(T, "write_steps_csv", terminated)
    assert main(["simulate", "--out", str(out), "--set", "simulation: {t_final: 4.0}"]) == 143
    _one_line(capsys, r"^arm-drake: terminated \(SIGTERM\); earlier outputs are unchanged$")
    assert (out / "state_feedback_linear" / "state_feedback_linear_steps.csv").read_text() == before
    assert sorted(p.name for p in out.iterdir()) == ["state_feedback_linear"]  # no .tmp, no lock
    monkeypatch.undo()
    # SIGKILL while writing leaves a hidden temporary folder: the next clean run removes it
    stale = out / ".state_feedback_linear.abc.tmp"
    stale.mkdir()
    (stale / MARKER).write_text("x")
    assert main(["simulate", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["state_feedback_linear"]


def _fake_animation(monkeypatch):
    import arm_drake.experiments.animation as A

    def record(*a, **k):
        return A.Animation(A.signed("<html><head></head><body>frames</body></html>"), "http://127.0.0.1", 3)

    monkeypatch.setattr(A, "record_animation", record)


def test_animate_replaces_only_its_own_page_and_writes_an_html_out_exactly(tmp_path, capsys, monkeypatch):
    _fake_animation(monkeypatch)
    mine = tmp_path / "animation_step.html"
    mine.write_text("<html>my own page</html>")
    assert main(["animate", "--out", str(tmp_path)]) == 2
    _one_line(capsys, r"--out: .*animation_step\.html is a file arm-drake did not write; expected a new name")
    assert mine.read_text() == "<html>my own page</html>"
    mine.unlink()
    assert main(["animate", "--out", str(tmp_path)]) == 0
    assert main(["animate", "--out", str(tmp_path)]) == 0  # its own page: replaced
    page = tmp_path / "page.html"
    assert main(["animate", "--out", str(page)]) == 0  # exactly that file
    assert 'name="generator" content="arm-drake"' in page.read_text()
    target = tmp_path / "real.html"
    target.write_text(page.read_text())
    link = tmp_path / "link.html"
    link.symlink_to(target)
    (tmp_path / ".real.html.x1.tmp").write_text("left by a killed run")
    assert main(["animate", "--out", str(link)]) == 0  # written through the link, the link kept
    assert link.is_symlink() and "frames" in target.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["animation_step.html", "link.html", "page.html",
                                                          "real.html"]


def test_animate_on_a_full_disk_leaves_the_old_page(tmp_path, capsys, monkeypatch):
    import errno

    import arm_drake.fileio as F

    _fake_animation(monkeypatch)
    assert main(["animate", "--out", str(tmp_path)]) == 0
    before = (tmp_path / "animation_step.html").read_text()

    real = F.os.fdopen

    def full(fd, mode="r", *a, **k):
        if mode != "wb":  # the lock's pid is written; the page is not
            return real(fd, mode, *a, **k)
        os.close(fd)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(F.os, "fdopen", full)
    assert main(["animate", "--out", str(tmp_path)]) == 2
    _one_line(capsys, r"animation_step\.html: cannot write \(No space left on device\); .*earlier outputs are "
                      r"unchanged")
    assert (tmp_path / "animation_step.html").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["animation_step.html"]
