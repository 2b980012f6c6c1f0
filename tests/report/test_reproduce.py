import pytest

from arm_drake.errors import ConfigError
from arm_drake.fileio import MARKER
from arm_drake.report.reproduce import reproduce


def test_bad_section_rejected_before_any_work(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("design:\n  observer_factor: -5\n")
    out = tmp_path / "rep"
    with pytest.raises(ConfigError, match=r"design\.observer_factor: expected a factor > 0"):
        reproduce(f, out, progress=False)
    assert not out.exists()


def test_model_section_alone(tmp_path):
    res = reproduce(None, tmp_path / "rep", progress=False, sections=("model",))
    assert set(res["models"]) == {"eq15", "symbolic-as-printed", "symbolic", "drake", "drake@equilibrium"}
    assert (tmp_path / "rep" / "report.md").read_text().startswith("# arm_drake: the report reproduced")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no lock, no temporary folder left


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_interrupted_run_leaves_the_previous_report_whole(tmp_path, monkeypatch):
    import arm_drake.report.reproduce as R

    out = tmp_path / "rep"
    reproduce(None, out, progress=False, sections=("model",))
    before = _snapshot(out)
    real = R.write_text_atomic

    def interrupted(path, text):
        if path.name == "report.md":  # results.json of the new run is already written
            raise KeyboardInterrupt
        return real(path, text)

    monkeypatch.setattr(R, "write_text_atomic", interrupted)
    with pytest.raises(KeyboardInterrupt):  # another configuration: its results.json differs
        reproduce(None, out, progress=False, sections=("model",), overrides="arm: {gravity: 9.0}")
    assert _snapshot(out) == before  # not the new results.json beside the old report.md
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_second_writer_refused_and_stale_lock_taken_over(tmp_path):
    import os
    import subprocess
    import sys

    out = tmp_path / "rep"
    lock = tmp_path / ".rep.lock"
    lock.write_text(f"{os.getpid()}\n")  # a live writer
    with pytest.raises(ConfigError, match=r"--out: another run \(pid \d+\) is writing .*rep; expected one writer"):
        reproduce(None, out, progress=False, sections=("model",))
    assert not out.exists()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    lock.write_text(f"{dead}\n")  # its writer is gone
    reproduce(None, out, progress=False, sections=("model",))
    assert (out / "report.md").is_file() and not lock.exists()


def test_swap_cut_short_is_repaired(tmp_path):
    out = tmp_path / "rep"
    aside = tmp_path / ".rep.previous"
    aside.mkdir()
    (aside / "report.md").write_text("the old report\n")
    (aside / MARKER).write_text("written by an earlier run\n")
    # killed between "old aside" and "new in place": the next run restores, then replaces
    reproduce(None, out, progress=False, sections=("model",))
    assert (out / "report.md").read_text().startswith("# arm_drake") and not aside.exists()


def test_large_grid_refused_before_any_work(tmp_path):
    out = tmp_path / "rep"
    with pytest.raises(ConfigError, match=r"search: 32321001 combinations .* or --allow-large"):
        reproduce(None, out, progress=False,
                  overrides="search: {alpha1: [3, 5, 0.01], alpha2: [6, 8, 0.005], alpha3: [6, 8, 0.005]}")
    assert not out.exists()


@pytest.mark.slow
def test_a_report_stopped_while_its_sections_run_ahead_ends_at_once_with_nothing_left_running(tmp_path):
    # SIGTERM to the command while the workers run sections 7, 9 and 10 ahead and this process the searches:
    # one line, status 143, the previous report whole, and no worker or thread left behind
    import os
    import signal
    import subprocess
    import sys
    import time

    from conftest import SMALL_SEARCH

    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core: nothing runs ahead")
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL_SEARCH)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.md").write_text("previous report\n")
    (out / MARKER).write_text("written by an earlier run\n")
    proc = subprocess.Popen([sys.executable, "-m", "arm_drake.cli", "reproduce", "--config", str(cfg), "--out",
                             str(out)], cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        seen = []
        # past the searches (their progress bars end without a newline when cut short), with the work ahead
        # still running on the workers
        while not any("Fig5:" in line for line in seen):
            line = proc.stderr.readline()
            assert line, "".join(seen)  # the command ended before it got there
            seen.append(line)
        assert any("ahead of their sections" in line for line in seen), "".join(seen)
        time.sleep(0.5)
        assert proc.poll() is None
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=300)  # a bound on a hang, not a measure
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "arm-drake: terminated (SIGTERM); earlier outputs are unchanged"
    assert "Traceback" not in err, err  # the stop's mechanism; its seconds are benchmarks' (never timed here)
    assert (out / "report.md").read_text() == "previous report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep", "small.yaml"]  # no half-built folder beside it
    deadline = time.monotonic() + 60.0  # the pool's workers end with it: a bound on a hang, not a measure
    while True:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "a process of the command's group outlived it"
        time.sleep(0.1)
