"""A user's controller kind from the command line: a --plugin module and an installed entry point, each
defined outside the package (in a folder the test makes) and run in a fresh interpreter."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

PLUGIN = textwrap.dedent('''
    """A kind of the user's: the LQR gain halved."""
    from dataclasses import dataclass

    import arm_drake as ad


    @dataclass
    class HalfLqr:
        scale: float = 0.5

        def validate(self, path):
            ad.check_positive(self.scale, path + ".scale", "a scale")


    def design(model, spec):
        sf = ad.controller_kind("lqr").design(model, ad.Lqr())
        K = spec.scale * sf.K
        import numpy as np
        Acl = np.asarray(model.A) - np.asarray(model.B) @ K
        return ad.StateFeedbackDesign(K=K, G=ad.prescaler(Acl, model.B, model.C), poles=np.linalg.eigvals(Acl),
                                      placement="half an LQR gain (a user's kind)")


    KIND = ad.ControllerKind(name="NAME", schema=HalfLqr, design=design)
    REGISTER
''')


def _plugin(name, register):
    return PLUGIN.replace("NAME", name).replace("REGISTER", register)


def _run(args, folder):
    env = {**os.environ, "PYTHONPATH": str(folder), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "arm_drake.cli", *args], capture_output=True, text=True,
                          env=env, cwd=folder, timeout=300)


SIMULATE = ["simulate", "--json", "--set", "design: {controller: !HalfLqr {scale: 0.5}}"]


def test_a_plugin_module_adds_a_kind_to_every_command(tmp_path):
    (tmp_path / "half_lqr_kind.py").write_text(_plugin("half_lqr", "ad.register_controller_kind(KIND)"))
    r = _run(["--plugin", "half_lqr_kind", *SIMULATE], tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["placement"] == "half an LQR gain (a user's kind)" and len(out["pairs"]) == 9
    # without the plugin the tag is unknown, in one line
    r = _run(SIMULATE, tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "HalfLqr" in r.stderr
    # a module that is not there, in one line naming the option
    r = _run(["--plugin", "no_such_module", *SIMULATE], tmp_path)
    assert r.returncode == 2 and r.stderr.startswith("arm-drake: error: --plugin: cannot import 'no_such_module'")
    # a plugin may not take a built-in's name
    (tmp_path / "bad_kind.py").write_text(_plugin("lqr", "ad.register_controller_kind(KIND)"))
    r = _run(["--plugin", "bad_kind", *SIMULATE], tmp_path)
    assert r.returncode == 2 and "kind.name: the name 'lqr' is a built-in kind's" in r.stderr
    assert r.stderr.count("\n") == 1


@pytest.mark.slow
def test_an_installed_entry_point_adds_a_kind_without_an_option(tmp_path):
    (tmp_path / "half_lqr_entry.py").write_text(_plugin("half_lqr", ""))
    info = tmp_path / "half_lqr_entry-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: half-lqr-entry\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[arm_drake.plugins]\nhalf_lqr = half_lqr_entry:KIND\n")
    r = _run([*SIMULATE[:1], "--plant", "nonlinear", *SIMULATE[1:]], tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["diagram"] == "state_feedback_nonlinear"
    r = _run(["experiment", "disturbance", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "half_lqr" in [d["name"] for d in json.loads(r.stdout)["designs"]]


@pytest.mark.parametrize("value", ["half_lqr_entry:NOT_THERE", "half_lqr_entry:design"])
def test_a_broken_entry_point_is_one_line(tmp_path, value):
    (tmp_path / "half_lqr_entry.py").write_text(_plugin("half_lqr", ""))
    info = tmp_path / "broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[arm_drake.plugins]\nbroken = {value}\n")
    r = _run(SIMULATE, tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith("arm-drake: error: plugin 'broken'")


HOSTILE = textwrap.dedent('''
    """A user's kind whose design breaks the kind contract in the way MODE says."""
    from dataclasses import dataclass

    import numpy as np

    import arm_drake as ad

    print("hello from the plugin")  # at import: it must not reach stdout, which is --json's


    @dataclass
    class Hostile:
        scale: float = 1.0

        def validate(self, path):
            if MODE == "validate":
                raise ValueError("the plugin's own bug")


    def design(model, spec):
        sf = ad.controller_kind("pole_placement").design(model, ad.PolePlacement())
        if MODE == "shape":
            return ad.StateFeedbackDesign(K=sf.K, G=np.eye(2), poles=sf.poles)
        if MODE == "list_K":
            return ad.StateFeedbackDesign(K=None, G=sf.G, poles=sf.poles)
        if MODE == "nan":
            return ad.StateFeedbackDesign(K=sf.K, G=np.full((3, 3), np.nan), poles=sf.poles)
        if MODE == "poles":
            return ad.StateFeedbackDesign(K=sf.K, G=sf.G, poles="not poles")
        if MODE == "raises":
            raise ValueError("the plugin's own bug")
        if MODE == "multiline":
            raise ad.DesignError("first line\\nsecond line")
        return sf


    ad.register_controller_kind(ad.ControllerKind(name="hostile", schema=Hostile, design=design))
''')


@pytest.mark.parametrize("mode, message", [
    ("shape", r"hostile: its design's G has shape \(2, 2\); expected \(3, 3\)"),
    ("list_K", r"hostile: its design's K has shape \(\); expected \(3, 6\)"),
    ("nan", r"hostile: its design's G is not finite; expected finite gains"),
    ("poles", r"hostile: its design's poles are str; expected numbers"),
    ("raises", r"hostile: its design raised ValueError \(the plugin's own bug\)"),
    ("multiline", r"first line second line"),
    ("validate", r"design\.controller: its validate raised ValueError \(the plugin's own bug\)"),
])
def test_a_plugin_kind_that_breaks_the_contract_is_one_line_and_stdout_stays_json(tmp_path, mode, message):
    """A wrong-shaped G ended in Drake's "Mismatched vector sizes", K as None and a raising design in
    tracebacks, a NaN G in "Times must be at least 2.2e-16 apart", "not poles" was accepted, a DesignError
    with a newline printed two lines, and a print at import broke --json. Now the kind's result is checked
    against the contract at the boundary, in one line; what the plugin prints goes to stderr."""
    import re

    (tmp_path / "hostile_kind.py").write_text(HOSTILE.replace("MODE", repr(mode)))
    r = _run(["--plugin", "hostile_kind", "simulate", "--json", "--set", "design: {controller: !Hostile {}}"],
             tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stdout == ""
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("arm-drake")]
    assert len(errors) == 1 and re.search(message, errors[0]), r.stderr
    assert r.stderr.splitlines() == ["hello from the plugin", errors[0]]


def test_a_plugin_that_prints_at_import_keeps_json_on_stdout(tmp_path):
    (tmp_path / "hostile_kind.py").write_text(HOSTILE.replace("MODE", repr("fine")))
    r = _run(["--plugin", "hostile_kind", "simulate", "--json", "--set", "design: {controller: !Hostile {}}"],
             tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["pairs"] and "hello from the plugin" in r.stderr
