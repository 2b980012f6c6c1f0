"""A command of the user's from a --plugin module outside the package: one module, one registration, and it runs
like the built-in ones (its help, its --out, its one-line errors)."""

import os
import subprocess
import sys
import textwrap

import pytest

PLUGIN = textwrap.dedent('''
    """A command of the user's: the scenario's gravity torque at its operating point."""
    from pathlib import Path

    import arm_drake as ad
    from arm_drake.cli.base import json_option, out_option, print_json, scenario, scenario_options

    WRITES = ("DIR/holding.json",)


    def arguments(p):
        scenario_options(p)
        out_option(p, WRITES)
        json_option(p)


    def run(args):
        s = scenario(args)
        g = ad.gravity_torque(s.arm, s.operating_point.q).tolist()
        if args.out:
            Path(args.out).mkdir(parents=True, exist_ok=True)
            (Path(args.out) / "holding.json").write_text(ad.to_json({"holding_torque_Nm": g}))
        print_json({"holding_torque_Nm": g})
        return 0


    ad.register_command(ad.Command(name="holding", help="the torque that holds the arm at its operating point",
                                   arguments=arguments, run=run, writes=WRITES))
''')


def _run(args, folder):
    env = {**os.environ, "PYTHONPATH": str(folder), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "arm_drake.cli", *args], capture_output=True, text=True, env=env,
                          cwd=folder, timeout=300)


def test_a_plugin_adds_a_command(tmp_path):
    import json

    import arm_drake as ad

    (tmp_path / "holding_cmd.py").write_text(PLUGIN)
    r = _run(["--plugin", "holding_cmd", "--help"], tmp_path)
    assert r.returncode == 0 and "holding" in r.stdout and "holds the arm" in " ".join(r.stdout.split())
    r = _run(["--plugin", "holding_cmd", "holding", "--help"], tmp_path)
    assert "DIR/holding.json" in r.stdout
    r = _run(["--plugin", "holding_cmd", "holding", "--set", "arm: {gravity: 1.62}", "--out", "o"], tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    s = ad.load_scenario(text="arm: {gravity: 1.62}")
    assert out["holding_torque_Nm"] == ad.gravity_torque(s.arm, s.operating_point.q).tolist()
    assert json.loads((tmp_path / "o" / "holding.json").read_text()) == out
    # a bad scenario is refused in one line before the plugin's command runs, as for every command
    r = _run(["--plugin", "holding_cmd", "holding", "--set", "arm: {gravty: 1}"], tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("arm-drake: error: arm.gravty")
    # without the plugin there is no such command
    r = _run(["holding"], tmp_path)
    assert r.returncode == 2 and "invalid choice: 'holding'" in r.stderr


def test_a_command_of_a_taken_name_is_refused_in_one_line():
    import arm_drake as ad

    with pytest.raises(ad.ConfigError, match=r"^command\.name: 'simulate' is a command already; expected a new name"):
        ad.register_command(ad.Command(name="simulate", help="", arguments=lambda p: None, run=lambda a: 0))
    with pytest.raises(ad.ConfigError, match=r"^command: expected a Command, got str"):
        ad.register_command("simulate")
    with pytest.raises(ad.ConfigError, match=r"^command: 'simulate' is built in; expected a command registered by you"):
        ad.unregister_command("simulate")
