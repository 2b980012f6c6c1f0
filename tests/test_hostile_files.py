"""Files that are not files: a device, a FIFO with no writer, a folder, one that grows without end. Every
reader is bounded and refuses at once, in one line naming the option, with exit status 2 from the command
line (they used to read /dev/zero at hundreds of MB/s, ignoring SIGTERM, and to block on a FIFO for ever)."""

import os
import subprocess
import sys

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.identification import read_log
from arm_drake.fileio import read_regular_file

TIMEOUT = 120  # a generous bound on a hang, never a measure: the refusals take no reading at all


@pytest.fixture
def fifo(tmp_path):
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this system")
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "arm_drake.cli", *args], capture_output=True, text=True,
                          timeout=TIMEOUT)


@pytest.mark.parametrize("target", ["fifo", "dev_zero", "folder"])
def test_identify_data_refuses_what_is_not_a_regular_file(target, fifo, tmp_path):
    path = {"fifo": fifo, "dev_zero": "/dev/zero", "folder": tmp_path}[target]
    if target == "dev_zero" and not os.path.exists(path):
        pytest.skip("no /dev/zero")
    done = _cli("identify", "--data", str(path))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("arm-drake: error: --data: ")
    assert ("a folder" if target == "folder" else "not a regular file") in lines[0]


def test_a_fifo_configuration_is_refused_not_waited_for(fifo):
    done = _cli("simulate", "--config", str(fifo), "--json")
    assert done.returncode == 2 and "not a regular file" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_the_python_api_refuses_them_too(fifo, tmp_path):
    with pytest.raises(ad.ConfigError, match=r"^--data: .* is not a regular file .*; expected a CSV log"):
        read_log(fifo)
    with pytest.raises(ad.ConfigError, match=r"^x: .* is a folder; expected y"):
        read_regular_file(tmp_path, 10, "x", "y")
    big = tmp_path / "big.csv"
    big.write_bytes(b"0" * 11)
    with pytest.raises(ad.ConfigError, match=r"^x: .* is larger than 10 bytes; expected y"):
        read_regular_file(big, 10, "x", "y")
    assert read_regular_file(big, 11, "x", "y") == b"0" * 11


@pytest.mark.parametrize("text, message", [
    # a billion samples asked for: it used to hang
    ("{duration_s: 1.0, sample_period_s: 1.0e-9}", r"identification\.sample_period_s: gives 1e\+09 logged samples"),
    # a log no fit can use: condition number 3.5e20, then a LinAlgError traceback
    ("{base_frequency_hz: 1.0e9}", r"identification\.base_frequency_hz: its 5 harmonics reach 5e\+09 Hz"),
    ("{base_frequency_hz: 4.0, sample_period_s: 0.02}", r"identification\.base_frequency_hz: .* at most 2\.5 Hz"),
    # infinite velocities written with exit 0
    ("{measurement_noise_std_rad: 1.0e306}", r"identification\.measurement_noise_std_rad: .* at most 0\.1 rad"),
    ("{torque_noise_std_Nm: 1.0e300}", r"identification\.torque_noise_std_Nm: .* at most 100 N m"),
])
def test_the_identification_section_is_bounded_by_work_and_physics(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"identification: {text}")


def _log():
    import numpy as np

    t = np.arange(0.0, 2.0, 0.002)
    w = np.array([[1.0], [1.3], [1.7]])
    q = 0.3 * np.sin(w * t)
    return ad.ExcitationLog(t=t, q=q, qdot=0.3 * w * np.cos(w * t), u=2.0 + np.cos(2 * w * t))


@pytest.mark.parametrize("mutate, message", [
    (lambda g: setattr(g, "t", np.concatenate([g.t[:5], g.t[4:-1]])), r"^--data sample 5: time 0\.008 s after 0\.008 s"),
    (lambda g: setattr(g, "t", g.t[:-1]), r"^--data: q has shape \(3, 1000\); expected \(3, 999\)"),
    (lambda g: setattr(g, "u", np.zeros_like(g.u)), r"^--data: torque u1 does not change"),
    (lambda g: setattr(g, "t", 1000.0 * g.t), r"^--data: the logged velocities are 1e\+03 times the angles' rate"),
    (lambda g: g.u.__setitem__((1, 7), 1e300), r"^--data: a torque of 1e\+300 N m; expected torques of at most"),
])
def test_identify_checks_a_log_as_read_log_does(mutate, message):
    """``ad.identify`` took a duplicated time stamp, a time shorter than the angles, all-zero torques (a zero
    mass matrix with zero standard errors, exit 0), time in milliseconds, a torque of 1e300 (warnings, then a
    traceback) without a word; it now checks the log as the command line's reader does."""
    log = _log()
    mutate(log)
    with pytest.raises(ad.ConfigError, match=message):
        ad.identify(log, ad.default_scenario())


def test_identify_refuses_what_is_not_a_log():
    with pytest.raises(ad.ConfigError, match=r"^identify\(log\): expected an ExcitationLog"):
        ad.identify({"t": [0, 1]}, ad.default_scenario())


@pytest.mark.slow  # excite runs the arm (a short log)
def test_excite_and_identify_write_only_what_they_own(tmp_path):
    """``--write-scenario mine.yaml`` replaced the user's file, ``--data self.csv --write-scenario self.csv``
    overwrote the log with YAML, ``excite --out userdir`` replaced a user's excitation.csv, ``excite --out
    x.csv`` made a folder named x.csv. Each is refused in one line before any work; what they wrote they
    replace."""
    cfg = tmp_path / "s.yaml"
    cfg.write_text("identification: {duration_s: 6.0, candidates: 5}\n")
    user = tmp_path / "userdir"
    user.mkdir()
    (user / "excitation.csv").write_text("my own measurements\n")
    done = _cli("excite", "--config", str(cfg), "--out", str(user))
    assert done.returncode == 2 and "--out: " in done.stderr and "arm-drake did not write" in done.stderr
    assert (user / "excitation.csv").read_text() == "my own measurements\n"
    done = _cli("excite", "--config", str(cfg), "--out", str(tmp_path / "x.csv"))
    assert done.returncode == 2 and "names a file (.csv); expected a folder" in done.stderr
    assert not (tmp_path / "x.csv").exists()
    ours = tmp_path / "log"
    for _ in range(2):  # written, then replaced: it is ours
        done = _cli("excite", "--config", str(cfg), "--out", str(ours))
        assert done.returncode == 0, done.stderr
    log = ours / "excitation.csv"
    mine = tmp_path / "mine.yaml"
    mine.write_text("arm: {gravity: 9.81}\n")
    done = _cli("identify", "--config", str(cfg), "--data", str(log), "--write-scenario", str(mine))
    assert done.returncode == 2 and "--write-scenario: " in done.stderr and "arm-drake did not write" in done.stderr
    assert mine.read_text() == "arm: {gravity: 9.81}\n"
    before = log.read_bytes()
    done = _cli("identify", "--config", str(cfg), "--data", str(log), "--write-scenario", str(log))
    assert done.returncode == 2 and "is the log --data reads" in done.stderr and log.read_bytes() == before
    written = tmp_path / "identified.yaml"
    for _ in range(2):
        done = _cli("identify", "--config", str(cfg), "--data", str(log), "--write-scenario", str(written))
        assert done.returncode == 0, done.stderr
    assert ad.load_scenario(written).arm.link_masses  # the scenario it wrote reads
