"""Files that are not files: a device, a FIFO with no writer, a folder, one that grows without end. Every
reader is bounded and refuses at once, in one line naming the option, with exit status 2 from the command
line (they used to read /dev/zero at hundreds of MB/s, ignoring SIGTERM, and to block on a FIFO for ever)."""

import os
import subprocess
import sys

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
